//! Adaptive subdivision: long edges and large faces follow their true curved images.
//!
//! The apparent mapping (contraction, light delay, boost) bends straight rest-frame edges into
//! curves — a straight line is seen as a hyperbola (Betts 1998 notes that only more polygons
//! cure this). Here every edge is split where the image of its midpoint — the rest-frame midpoint
//! pushed through the full mapping — lies farther than the tolerance from the chord between its
//! mapped endpoints, recursively (midpoint bisection, as kurbo flattens curves), and every face
//! whose image bulges — the image of its centroid farther than the tolerance from the centroid of
//! its mapped corners — gets interior points by recursive 4-splitting in barycentric space.
//!
//! ## The tolerance
//!
//! One tolerance with one meaning: the largest allowed distance, in pixels of the observer
//! camera, between the rendered straight edge or face and the true image of the surface
//! ([`Tolerance::Pixels`]). Distances are measured on the image plane where the points project
//! into the image or a guard band one image size around it (a pinhole camera's pixel density
//! grows away from the axis, so an angle converted with the central density would be too loose
//! in the corners); where a point is behind the camera or far outside the view, the angle on the
//! observer's sky is converted with the central density f = H/(2 tan(φ/2)) pixels per radian.
//! [`Tolerance::Angle`] measures angles everywhere, for camera-free use.
//!
//! ## Colour: the Doppler factor along edges
//!
//! Colours are computed at vertices and interpolated across faces, while the true colour follows
//! D, which can change by orders of magnitude across one large face of a fast object (a ground
//! plane seen ahead and beside a moving observer). With a Doppler tolerance δ
//! ([`SubdivisionOptions::doppler`]) an edge is also split while ln D at its midpoint differs by
//! more than δ from ln D at either end, and a face is 4-split while ln D at its centroid or
//! corners spreads by more than δ: across every output edge D changes by at most a factor e^δ,
//! and the colour, a smooth function of ln D, is interpolated between close values.
//!
//! ## Crack-free by construction
//!
//! Split decisions are made per edge, keyed by the rest positions of its two endpoints and taken
//! in one canonical direction, so both faces of an edge — and the two copies of an edge along a
//! crease, where vertices are duplicated for their normals — get exactly the same points. New
//! edge vertices are shared by faces that share the edge's vertex indices. Each face that gained
//! points is re-triangulated by a constrained Delaunay triangulation (spade) in its own plane,
//! with its boundary as constraints, so there are no T-junctions.
//!
//! ## Bounded work
//!
//! Recursion stops at `max_depth`; a mapped point at (or within 10⁻¹² of) the observer ends the
//! recursion for that edge or face; [`decide`] spends at most a given number of new points and
//! stops at once when they run out, and the caller ([`crate::frame`]) then loosens the tolerance
//! uniformly (×4 per attempt) until the frame fits its triangle budget, and reports the factor.

use crate::camera::Camera;
use glam::DVec3;
use std::collections::HashMap;

/// What an error of "1" means.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Tolerance {
    /// `px` pixels on the image plane of `camera` (angles behind the camera converted with the
    /// central pixel density).
    Pixels {
        /// Allowed deviation, pixels.
        px: f64,
        /// The observer camera.
        camera: Camera,
    },
    /// An angle on the observer's sky, radians.
    Angle {
        /// Allowed deviation, radians.
        radians: f64,
    },
}

impl Tolerance {
    /// The same tolerance `factor` times looser.
    pub fn scaled(self, factor: f64) -> Tolerance {
        match self {
            Tolerance::Pixels { px, camera } => Tolerance::Pixels {
                px: px * factor,
                camera,
            },
            Tolerance::Angle { radians } => Tolerance::Angle {
                radians: radians * factor,
            },
        }
    }

    /// Deviation of `m` from the segment `a`–`b` as seen from the origin, in units of the
    /// tolerance (≤ 1 is within tolerance). Zero when a point is at the observer.
    pub fn edge_error(&self, a: DVec3, b: DVec3, m: DVec3) -> f64 {
        if !(a.length() > 1e-12 && b.length() > 1e-12 && m.length() > 1e-12) {
            return 0.0;
        }
        if let Tolerance::Pixels { px, camera } = self {
            if let (Some(pa), Some(pb), Some(pm)) = (
                camera.project_near_view(a),
                camera.project_near_view(b),
                camera.project_near_view(m),
            ) {
                return point_segment_distance(pm, pa, pb) / px;
            }
        }
        let (an, bn, mn) = (a.normalize(), b.normalize(), m.normalize());
        // Angle from m̂ to the arc â–b̂: to the great circle when m̂ projects inside the arc,
        // else to the nearer end.
        let n = an.cross(bn);
        let angle = if n.length() > 1e-15 {
            let n = n.normalize();
            let inside = an.cross(mn).dot(n) >= 0.0 && mn.cross(bn).dot(n) >= 0.0;
            if inside {
                mn.dot(n).clamp(-1.0, 1.0).asin().abs()
            } else {
                an.angle_between(mn).min(bn.angle_between(mn))
            }
        } else {
            an.angle_between(mn)
        };
        self.angle_units(angle)
    }

    /// Deviation between two points as seen from the origin (the true image of a surface point
    /// and where the flat rendering puts it), in units of the tolerance.
    pub fn point_error(&self, rendered: DVec3, truth: DVec3) -> f64 {
        if !(rendered.length() > 1e-12 && truth.length() > 1e-12) {
            return 0.0;
        }
        if let Tolerance::Pixels { px, camera } = self {
            if let (Some(a), Some(b)) = (
                camera.project_near_view(rendered),
                camera.project_near_view(truth),
            ) {
                return a.distance(b) / px;
            }
        }
        self.angle_units(rendered.angle_between(truth))
    }

    fn angle_units(&self, angle: f64) -> f64 {
        match self {
            Tolerance::Pixels { px, camera } => angle * camera.focal_px() / px,
            Tolerance::Angle { radians } => angle / radians,
        }
    }
}

fn point_segment_distance(p: glam::DVec2, a: glam::DVec2, b: glam::DVec2) -> f64 {
    let ab = b - a;
    let l2 = ab.length_squared();
    let t = if l2 > 0.0 {
        ((p - a).dot(ab) / l2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    p.distance(a + ab * t)
}

/// Subdivision settings (the scene's `[accuracy]` table).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SubdivisionOptions {
    /// The tolerance.
    pub tolerance: Tolerance,
    /// Deepest bisection of an edge or 4-split of a face. Default value: 12.
    pub max_depth: u32,
    /// Triangles allowed per frame (all objects). Default value: 5 000 000.
    pub max_triangles: usize,
    /// Largest change of ln D allowed along an edge or across a face, or `None` to refine for
    /// geometry only. Default value: `Some(0.05)` (D within 5 % between neighbouring vertices).
    pub doppler: Option<f64>,
}

/// A rest-frame point and where it is seen.
pub trait Mapping {
    /// The apparent (observer-frame) position of a rest-frame point of the object.
    fn map(&self, rest: DVec3) -> DVec3;

    /// The apparent position and the Doppler factor there. Default: D = 1 everywhere (no
    /// Doppler criterion).
    fn map_doppler(&self, rest: DVec3) -> (DVec3, f64) {
        (self.map(rest), 1.0)
    }
}

/// Whether Doppler factors `d` (all of one edge or face) spread by more than `delta` in ln D.
fn doppler_spread(delta: Option<f64>, d: &[f64]) -> bool {
    let Some(delta) = delta else { return false };
    let (lo, hi) = d
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &x| {
            (lo.min(x), hi.max(x))
        });
    lo > 0.0 && hi.is_finite() && (hi / lo).ln() > delta
}

impl<F: Fn(DVec3) -> DVec3> Mapping for F {
    fn map(&self, rest: DVec3) -> DVec3 {
        self(rest)
    }
}

/// Canonical key of an edge: the bit patterns of its rest endpoints, smaller first.
type EdgeKey = ([u64; 3], [u64; 3]);

fn key(p: DVec3) -> [u64; 3] {
    (p + DVec3::ZERO).to_array().map(f64::to_bits)
}

fn edge_key(a: DVec3, b: DVec3) -> (EdgeKey, bool) {
    let (ka, kb) = (key(a), key(b));
    if ka <= kb {
        ((ka, kb), false)
    } else {
        ((kb, ka), true)
    }
}

/// Where one object's mesh needs points in one frame (or, for fixed topology, in any frame).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Decisions {
    /// Per edge: split parameters t in (0, 1), from the canonical first endpoint, sorted.
    pub edges: HashMap<EdgeKey, Vec<f64>>,
    /// Per face: interior barycentric points.
    pub interior: Vec<Vec<[f64; 3]>>,
}

impl Decisions {
    /// New points these decisions add (edge points counted once).
    pub fn new_points(&self) -> usize {
        self.edges.values().map(Vec::len).sum::<usize>()
            + self.interior.iter().map(Vec::len).sum::<usize>()
    }

    /// Triangles the refined mesh will have: per face, B + 2I − 2 for B boundary and I interior
    /// points.
    pub fn triangle_count(&self, rest: &[DVec3], triangles: &[[u32; 3]]) -> usize {
        triangles
            .iter()
            .enumerate()
            .map(|(f, t)| {
                let boundary: usize = (0..3)
                    .map(|k| {
                        let (a, b) = (rest[t[k] as usize], rest[t[(k + 1) % 3] as usize]);
                        1 + self.edges.get(&edge_key(a, b).0).map_or(0, Vec::len)
                    })
                    .sum();
                boundary + 2 * self.interior.get(f).map_or(0, Vec::len) - 2
            })
            .sum()
    }

    /// Adds every point of `other` (the union, for fixed topology).
    pub fn merge(&mut self, other: &Decisions) {
        for (k, ts) in &other.edges {
            let e = self.edges.entry(*k).or_default();
            e.extend_from_slice(ts);
            e.sort_by(f64::total_cmp);
            e.dedup();
        }
        if self.interior.len() < other.interior.len() {
            self.interior.resize(other.interior.len(), Vec::new());
        }
        for (f, pts) in other.interior.iter().enumerate() {
            let mine = &mut self.interior[f];
            for p in pts {
                if !mine.contains(p) {
                    mine.push(*p);
                }
            }
        }
    }
}

/// The point budget ran out before the decisions were complete.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct BudgetExceeded;

/// Decides where the mesh needs points: `rest` are rest-frame vertex positions (object frame
/// after scale and rotation), `seen` their apparent positions, `doppler` their Doppler factors
/// (`None`: no Doppler criterion), `map` the apparent mapping.
/// At most `budget` points are added (the count left is written back); when they run out the
/// work stops at once with [`BudgetExceeded`], so a pathological mapping costs bounded time.
pub fn decide(
    rest: &[DVec3],
    seen: &[DVec3],
    doppler: Option<&[f64]>,
    triangles: &[[u32; 3]],
    map: &impl Mapping,
    options: &SubdivisionOptions,
    budget: &mut usize,
) -> Result<Decisions, BudgetExceeded> {
    let tol = &options.tolerance;
    let delta = doppler.and(options.doppler);
    let d_of = |i: usize| doppler.map_or(1.0, |d| d[i]);
    let mut d = Decisions {
        edges: HashMap::new(),
        interior: vec![Vec::new(); triangles.len()],
    };
    for t in triangles {
        for k in 0..3 {
            let (i, j) = (t[k] as usize, t[(k + 1) % 3] as usize);
            let (key, flipped) = edge_key(rest[i], rest[j]);
            if d.edges.contains_key(&key) {
                continue;
            }
            let (a, b) = if flipped { (j, i) } else { (i, j) };
            let mut ts = Vec::new();
            let mut work = Work {
                budget,
                max_depth: options.max_depth,
                delta,
            };
            bisect(
                (rest[a], rest[b]),
                (seen[a], seen[b]),
                (d_of(a), d_of(b)),
                (0.0, 1.0),
                0,
                map,
                tol,
                &mut work,
                &mut ts,
            )?;
            d.edges.insert(key, ts);
        }
    }
    for (f, t) in triangles.iter().enumerate() {
        let r = t.map(|i| rest[i as usize]);
        let x = t.map(|i| seen[i as usize]);
        let dc = t.map(|i| d_of(i as usize));
        let mut pts = Vec::new();
        let corners = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
        let mut work = Work {
            budget,
            max_depth: options.max_depth,
            delta,
        };
        split_face(&r, corners, x, dc, 0, map, tol, &mut work, &mut pts)?;
        pts.sort_by(|a, b| {
            a.iter()
                .zip(b)
                .map(|(x, y)| x.total_cmp(y))
                .find(|o| o.is_ne())
                .unwrap_or(std::cmp::Ordering::Equal)
        });
        pts.dedup();
        d.interior[f] = pts;
    }
    Ok(d)
}

/// The recursion's limits (points left, depth) and the Doppler tolerance.
struct Work<'a> {
    budget: &'a mut usize,
    max_depth: u32,
    delta: Option<f64>,
}

impl Work<'_> {
    fn take(&mut self, points: usize) -> Result<(), BudgetExceeded> {
        if *self.budget < points {
            return Err(BudgetExceeded);
        }
        *self.budget -= points;
        Ok(())
    }
}

#[allow(clippy::too_many_arguments)]
fn bisect(
    (ra, rb): (DVec3, DVec3),
    (xa, xb): (DVec3, DVec3),
    (da, db): (f64, f64),
    (t0, t1): (f64, f64),
    depth: u32,
    map: &impl Mapping,
    tol: &Tolerance,
    work: &mut Work<'_>,
    out: &mut Vec<f64>,
) -> Result<(), BudgetExceeded> {
    if depth >= work.max_depth {
        return Ok(());
    }
    let tm = 0.5 * (t0 + t1);
    let (xm, dm) = map.map_doppler(ra.lerp(rb, tm));
    if !xm.is_finite()
        || (tol.edge_error(xa, xb, xm) <= 1.0 && !doppler_spread(work.delta, &[da, db, dm]))
    {
        return Ok(());
    }
    work.take(1)?;
    let r = (ra, rb);
    bisect(
        r,
        (xa, xm),
        (da, dm),
        (t0, tm),
        depth + 1,
        map,
        tol,
        work,
        out,
    )?;
    out.push(tm);
    bisect(
        r,
        (xm, xb),
        (dm, db),
        (tm, t1),
        depth + 1,
        map,
        tol,
        work,
        out,
    )
}

fn at(r: &[DVec3; 3], b: [f64; 3]) -> DVec3 {
    r[0] * b[0] + r[1] * b[1] + r[2] * b[2]
}

#[allow(clippy::too_many_arguments)]
fn split_face(
    r: &[DVec3; 3],
    corners: [[f64; 3]; 3],
    x: [DVec3; 3],
    d: [f64; 3],
    depth: u32,
    map: &impl Mapping,
    tol: &Tolerance,
    work: &mut Work<'_>,
    out: &mut Vec<[f64; 3]>,
) -> Result<(), BudgetExceeded> {
    if depth >= work.max_depth {
        return Ok(());
    }
    let centroid = [0, 1, 2].map(|k| (corners[0][k] + corners[1][k] + corners[2][k]) / 3.0);
    let (truth, dm) = map.map_doppler(at(r, centroid));
    let rendered = (x[0] + x[1] + x[2]) / 3.0;
    if !truth.is_finite()
        || (tol.point_error(rendered, truth) <= 1.0
            && !doppler_spread(work.delta, &[d[0], d[1], d[2], dm]))
    {
        return Ok(());
    }
    work.take(3)?;
    let mid = |i: usize, j: usize| [0, 1, 2].map(|k| 0.5 * (corners[i][k] + corners[j][k]));
    let m = [mid(0, 1), mid(1, 2), mid(2, 0)];
    let md = m.map(|b| map.map_doppler(at(r, b)));
    let xm = md.map(|p| p.0);
    let dmid = md.map(|p| p.1);
    if xm.iter().any(|p| !p.is_finite()) {
        return Ok(());
    }
    for b in m {
        if b.iter().all(|&c| c > 0.0) {
            out.push(b);
        }
    }
    let kids = [
        (
            [corners[0], m[0], m[2]],
            [x[0], xm[0], xm[2]],
            [d[0], dmid[0], dmid[2]],
        ),
        (
            [m[0], corners[1], m[1]],
            [xm[0], x[1], xm[1]],
            [dmid[0], d[1], dmid[1]],
        ),
        (
            [m[2], m[1], corners[2]],
            [xm[2], xm[1], x[2]],
            [dmid[2], dmid[1], d[2]],
        ),
        ([m[0], m[1], m[2]], [xm[0], xm[1], xm[2]], dmid),
    ];
    for (c, xs, ds) in kids {
        split_face(r, c, xs, ds, depth + 1, map, tol, work, out)?;
    }
    Ok(())
}

/// A vertex the refinement added: an interpolation of the corners of an original triangle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NewVertex {
    /// Original vertex indices it interpolates.
    pub corners: [u32; 3],
    /// Barycentric weights of the corners (sum 1).
    pub weights: [f64; 3],
}

/// The refined connectivity of one object.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Refined {
    /// Added vertices, indexed after the original ones.
    pub vertices: Vec<NewVertex>,
    /// All triangles (original and new vertex indices).
    pub triangles: Vec<[u32; 3]>,
}

/// How [`build`] checks the edges its triangulations create inside faces.
pub struct InteriorCheck<'a, M: Mapping> {
    /// The apparent mapping.
    pub map: &'a M,
    /// The tolerance.
    pub tolerance: Tolerance,
    /// Rounds of checking (each inserts the midpoints of the interior edges still out of
    /// tolerance and re-triangulates). Default value: 6.
    pub rounds: usize,
}

/// Builds the refined mesh for the given decisions. Faces without new points keep their
/// triangle; the others are re-triangulated by a constrained Delaunay triangulation of their
/// boundary and interior points in the face's own plane. With `check`, every edge such a
/// triangulation creates inside a face is tested like an original edge, and the midpoints of
/// those out of tolerance are added (interior edges belong to one face, so this adds no cracks).
pub fn build<M: Mapping>(
    rest: &[DVec3],
    triangles: &[[u32; 3]],
    decisions: &Decisions,
    check: Option<&InteriorCheck<'_, M>>,
) -> Refined {
    let n = rest.len() as u32;
    let mut out = Refined::default();
    let mut edge_vertices: HashMap<(u32, u32, u64), u32> = HashMap::new();
    for (f, t) in triangles.iter().enumerate() {
        // Boundary loop: corner, its edge's points in order, next corner, ...
        let mut boundary: Vec<(u32, [f64; 3])> = Vec::new();
        let mut gained = false;
        for k in 0..3 {
            let (i, j) = (t[k], t[(k + 1) % 3]);
            let mut corner = [0.0; 3];
            corner[k] = 1.0;
            boundary.push((i, corner));
            let (ek, flipped) = edge_key(rest[i as usize], rest[j as usize]);
            let Some(ts) = decisions.edges.get(&ek) else {
                continue;
            };
            gained |= !ts.is_empty();
            // Parameters run from the edge's canonical (geometric) first end, so every copy of
            // the edge — both faces, and both sides of a crease — computes bit-identical points.
            let (first, second) = if flipped { (j, i) } else { (i, j) };
            let ordered: Vec<f64> = if flipped {
                ts.iter().rev().copied().collect()
            } else {
                ts.clone()
            };
            for u in ordered {
                let id = *edge_vertices
                    .entry((first, second, u.to_bits()))
                    .or_insert_with(|| {
                        out.vertices.push(NewVertex {
                            corners: [first, second, second],
                            weights: [1.0 - u, u, 0.0],
                        });
                        n + out.vertices.len() as u32 - 1
                    });
                let s = if flipped { 1.0 - u } else { u };
                let mut b = [0.0; 3];
                b[k] = 1.0 - s;
                b[(k + 1) % 3] = s;
                boundary.push((id, b));
            }
        }
        let interior = decisions.interior.get(f).map_or(&[][..], |v| v.as_slice());
        if !gained && interior.is_empty() {
            out.triangles.push(*t);
            continue;
        }
        let mut points = boundary.clone();
        for b in interior {
            out.vertices.push(NewVertex {
                corners: *t,
                weights: *b,
            });
            points.push((n + out.vertices.len() as u32 - 1, *b));
        }
        let r = t.map(|i| rest[i as usize]);
        let mut rounds = check.map_or(0, |c| c.rounds);
        loop {
            let Some(tris) = triangulate_face(&r, &points, boundary.len()) else {
                // Degenerate face: a fan over the boundary keeps the mesh closed.
                for k in 1..boundary.len() - 1 {
                    out.triangles
                        .push([boundary[0].0, boundary[k].0, boundary[k + 1].0]);
                }
                break;
            };
            let added = match (check, rounds) {
                (Some(c), 1..) => interior_midpoints(&r, &points, &tris, c),
                _ => Vec::new(),
            };
            if added.is_empty() {
                out.triangles
                    .extend(tris.iter().map(|tri| tri.map(|k| points[k].0)));
                break;
            }
            for b in added {
                out.vertices.push(NewVertex {
                    corners: *t,
                    weights: b,
                });
                points.push((n + out.vertices.len() as u32 - 1, b));
            }
            rounds -= 1;
        }
    }
    out
}

/// Midpoints (barycentric) of the interior edges of a face's triangulation whose image deviates
/// from their chord by more than the tolerance.
fn interior_midpoints<M: Mapping>(
    r: &[DVec3; 3],
    points: &[(u32, [f64; 3])],
    tris: &[[usize; 3]],
    check: &InteriorCheck<'_, M>,
) -> Vec<[f64; 3]> {
    let seen: Vec<DVec3> = points
        .iter()
        .map(|(_, b)| check.map.map(at(r, *b)))
        .collect();
    let mut out: Vec<[f64; 3]> = Vec::new();
    let mut done = std::collections::HashSet::new();
    for tri in tris {
        for k in 0..3 {
            let (i, j) = (tri[k].min(tri[(k + 1) % 3]), tri[k].max(tri[(k + 1) % 3]));
            if !done.insert((i, j)) {
                continue;
            }
            let (bi, bj) = (points[i].1, points[j].1);
            // On the face's boundary when both ends lie on one side (a zero coordinate).
            if (0..3).any(|c| bi[c] == 0.0 && bj[c] == 0.0) {
                continue;
            }
            let m = [0, 1, 2].map(|c| 0.5 * (bi[c] + bj[c]));
            let xm = check.map.map(at(r, m));
            if xm.is_finite() && check.tolerance.edge_error(seen[i], seen[j], xm) > 1.0 {
                out.push(m);
            }
        }
    }
    out
}

/// CDT of a face's points in its own parameter space; the first `boundary` points form the
/// boundary loop (counter-clockwise). Returns triangles as indices into `points`, wound like the
/// face.
///
/// The parameter space is the reference triangle (0, 0), (1, 0), (0, 1) with coordinates
/// (b₁, b₂): split parameters are dyadic, so boundary points lie *exactly* on the reference
/// edges and spade's exact predicates see them as collinear — no sliver can form along an edge.
fn triangulate_face(
    r: &[DVec3; 3],
    points: &[(u32, [f64; 3])],
    boundary: usize,
) -> Option<Vec<[usize; 3]>> {
    use spade::{ConstrainedDelaunayTriangulation, Point2, Triangulation};
    if (r[1] - r[0]).cross(r[2] - r[0]).length() == 0.0 {
        return None;
    }
    let mut cdt = ConstrainedDelaunayTriangulation::<Point2<f64>>::new();
    let mut index_of = HashMap::new();
    let mut handles = Vec::with_capacity(points.len());
    for (k, (_, b)) in points.iter().enumerate() {
        let h = cdt.insert(Point2::new(b[1], b[2])).ok()?;
        if index_of.insert(h.index(), k).is_some() {
            return None; // two points at one place
        }
        handles.push(h);
    }
    for k in 0..boundary {
        let (a, b) = (handles[k], handles[(k + 1) % boundary]);
        if !cdt.can_add_constraint(a, b) {
            return None;
        }
        cdt.add_constraint(a, b);
    }
    let tris: Vec<[usize; 3]> = cdt
        .inner_faces()
        .map(|f| f.vertices().map(|h| index_of[&h.fix().index()]))
        .collect();
    (!tris.is_empty()).then_some(tris)
}

/// The largest deviation, in units of `tolerance`, of any edge of a refined mesh: the image of
/// the rest-frame midpoint against the chord of its mapped ends. The measure the benchmarks
/// report; `new` are the refinement's added vertices.
pub fn max_edge_error(
    rest: &[DVec3],
    triangles: &[[u32; 3]],
    new: &[NewVertex],
    map: &impl Mapping,
    tolerance: &Tolerance,
) -> f64 {
    let mut all: Vec<DVec3> = rest.to_vec();
    all.extend(new.iter().map(|v| {
        (0..3)
            .map(|k| rest[v.corners[k] as usize] * v.weights[k])
            .sum::<DVec3>()
    }));
    let seen: Vec<DVec3> = all.iter().map(|r| map.map(*r)).collect();
    let mut worst: f64 = 0.0;
    for t in triangles {
        for k in 0..3 {
            let (i, j) = (t[k] as usize, t[(k + 1) % 3] as usize);
            let m = map.map(0.5 * (all[i] + all[j]));
            if m.is_finite() {
                worst = worst.max(tolerance.edge_error(seen[i], seen[j], m));
            }
        }
    }
    worst
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn affine_mapping_never_splits() {
        let m = crate::mesh::Builtin::Cube.mesh(2).unwrap();
        let map = |p: DVec3| p * 2.0 + DVec3::new(0.0, 0.0, -10.0);
        let seen: Vec<DVec3> = m.positions.iter().map(|p| map(*p)).collect();
        let o = SubdivisionOptions {
            tolerance: Tolerance::Angle { radians: 1e-9 },
            max_depth: 12,
            max_triangles: 1000,
            doppler: None,
        };
        let d = decide(&m.positions, &seen, None, &m.triangles, &map, &o, &mut 1000).unwrap();
        // Angles of an affine image still bend under perspective only in depth, never on the
        // sky: no edge point deviates from its chord's great circle.
        assert_eq!(d.edges.values().map(Vec::len).sum::<usize>(), 0);
    }

    /// A flat segment far away whose D grows as e^(3x) along it.
    struct Ramp;

    impl Mapping for Ramp {
        fn map(&self, rest: DVec3) -> DVec3 {
            rest + DVec3::new(0.0, 0.0, -100.0)
        }
        fn map_doppler(&self, rest: DVec3) -> (DVec3, f64) {
            (self.map(rest), (3.0 * rest.x).exp())
        }
    }

    #[test]
    fn doppler_criterion_bounds_the_change_of_d_along_every_piece() {
        let rest = [DVec3::ZERO, DVec3::X, DVec3::new(0.0, 1e-3, 0.0)];
        let seen = rest.map(|r| Ramp.map(r));
        let doppler = rest.map(|r| Ramp.map_doppler(r).1);
        let o = SubdivisionOptions {
            tolerance: Tolerance::Angle { radians: 1.0 },
            max_depth: 12,
            max_triangles: 100_000,
            doppler: Some(0.03),
        };
        let d = decide(
            &rest,
            &seen,
            Some(&doppler),
            &[[0, 1, 2]],
            &Ramp,
            &o,
            &mut 100_000,
        )
        .unwrap();
        let ts = &d.edges[&edge_key(rest[0], rest[1]).0];
        // ln D changes by 3 along the edge: at least 3/0.03 = 100 pieces, a power of two.
        assert_eq!(ts.len() + 1, 128);
        let mut points = vec![0.0];
        points.extend(ts);
        points.push(1.0);
        for w in points.windows(2) {
            assert!(3.0 * (w[1] - w[0]) <= 0.03, "{w:?}");
        }
        // Without the criterion the flat edge is not split at all.
        let off = SubdivisionOptions { doppler: None, ..o };
        let d = decide(
            &rest,
            &seen,
            Some(&doppler),
            &[[0, 1, 2]],
            &Ramp,
            &off,
            &mut 100_000,
        )
        .unwrap();
        assert!(d.edges.values().all(Vec::is_empty));
    }
}
