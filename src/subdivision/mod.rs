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
//! ## Skipping what cannot fail
//!
//! Edges are numbered once per plan ([`MeshEdges`]); per frame the criteria run per edge and per
//! face in parallel. Where the mapping bounds its bending as ‖D²f(r)‖ ≤ C/ρ(r) with ρ
//! 1-Lipschitz ([`Mapping::bending_scale`]), Taylor's theorem bounds the deviation of an edge's
//! midpoint image from its chord by K|b − a|²/8 and of a face's centroid image by
//! ½K Σ|edge|²/9, K = C / min ρ; [`Tolerance::deviation_bound`] turns that into pixels or
//! radians. An edge or face whose bound is below 0.9 of the tolerance is not mapped, and when one
//! bound for the whole mesh (its longest edge and face, least depth and reach) holds, the pass
//! ends after one sweep over the vertices. The bound only skips tests that would pass, so the
//! decisions are exactly those of the full test.
//!
//! ## Bounded work
//!
//! Recursion stops at `max_depth`; a mapped point at (or within 10⁻¹² of) the observer ends the
//! recursion for that edge or face; [`decide`] spends at most a given number of new points and
//! stops at once when they run out, and the caller ([`crate::frame`]) then loosens the tolerance
//! uniformly (×4 per attempt) until the frame fits its triangle budget, and reports the factor.

use crate::camera::{Camera, Projector};
use glam::DVec3;
use rayon::prelude::*;
use rustc_hash::{FxHashMap, FxHashSet};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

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
        self.prepared().edge_error(a, b, m)
    }

    /// Deviation between two points as seen from the origin (the true image of a surface point
    /// and where the flat rendering puts it), in units of the tolerance.
    pub fn point_error(&self, rendered: DVec3, truth: DVec3) -> f64 {
        self.prepared().point_error(rendered, truth)
    }

    /// The tolerance with the camera's constants computed once, for many measurements.
    pub fn prepared(&self) -> PreparedTolerance {
        match *self {
            Tolerance::Pixels { px, camera } => PreparedTolerance {
                pixels: Some((camera.projector(), px, camera.focal_px())),
                radians: 0.0,
            },
            Tolerance::Angle { radians } => PreparedTolerance {
                pixels: None,
                radians,
            },
        }
    }

    /// An upper bound, in units of the tolerance, on [`Tolerance::edge_error`] and
    /// [`Tolerance::point_error`] when the true image lies within `deviation` (apparent length)
    /// of `chord`, the point of the rendered edge or face it is compared with (for an edge, a
    /// point of the segment between its mapped ends); `None` when no finite bound holds.
    ///
    /// On the sky the deviation subtends at most δ/(|x| − δ) radians. On the image plane the
    /// projection's derivative at a point x with view depth w is at most f|x|/w² pixels per
    /// length (f the focal length in pixels), so over the ball of radius δ about the chord point
    /// the image moves at most δ f (|x| + δ)/(w − δ)² pixels; where the chord point is behind
    /// the camera only the angular measure can apply.
    pub fn deviation_bound(&self, chord: DVec3, deviation: f64) -> Option<f64> {
        let b = Bounder::new(self);
        b.bound(b.view(chord), deviation)
    }
}

/// A [`Tolerance`] with the camera's constants computed once ([`Tolerance::prepared`]); it
/// measures exactly as the tolerance does.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PreparedTolerance {
    /// The projection, the tolerance in pixels and the focal length in pixels.
    pixels: Option<(Projector, f64, f64)>,
    /// The angular tolerance (without pixels).
    radians: f64,
}

impl PreparedTolerance {
    /// [`Tolerance::edge_error`].
    pub fn edge_error(&self, a: DVec3, b: DVec3, m: DVec3) -> f64 {
        if !(a.length() > 1e-12 && b.length() > 1e-12 && m.length() > 1e-12) {
            return 0.0;
        }
        if let Some((camera, px, _)) = &self.pixels {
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

    /// [`Tolerance::point_error`].
    pub fn point_error(&self, rendered: DVec3, truth: DVec3) -> f64 {
        if !(rendered.length() > 1e-12 && truth.length() > 1e-12) {
            return 0.0;
        }
        if let Some((camera, px, _)) = &self.pixels {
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
        match self.pixels {
            Some((_, px, focal)) => angle * focal / px,
            None => angle / self.radians,
        }
    }
}

/// [`Tolerance::deviation_bound`] with its constants computed once, on points already in view
/// coordinates (camera axes for [`Tolerance::Pixels`]; the observer's for [`Tolerance::Angle`]).
struct Bounder {
    inverse: glam::DQuat,
    /// Tolerance units per radian.
    per_radian: f64,
    /// Tolerance units per pixel; `None` for angles.
    per_pixel: Option<(f64, f64)>,
    near: f64,
}

impl Bounder {
    fn new(tolerance: &Tolerance) -> Bounder {
        match *tolerance {
            Tolerance::Angle { radians } => Bounder {
                inverse: glam::DQuat::IDENTITY,
                per_radian: 1.0 / radians,
                per_pixel: None,
                near: 0.0,
            },
            Tolerance::Pixels { px, camera } => Bounder {
                inverse: camera.rotation.inverse(),
                per_radian: camera.focal_px() / px,
                per_pixel: Some((camera.focal_px(), 1.0 / px)),
                near: camera.near,
            },
        }
    }

    fn view(&self, x: DVec3) -> DVec3 {
        if self.per_pixel.is_some() {
            self.inverse * x
        } else {
            x
        }
    }

    /// [`Bounder::bound`] for every chord point of a region whose points have view depth at
    /// least `depth` and distance from the observer between `near` and `far`.
    fn bound_region(&self, depth: f64, near: f64, far: f64, deviation: f64) -> Option<f64> {
        let Some((focal, per_pixel)) = self.per_pixel else {
            return (deviation >= 0.0 && near - deviation > 1e-12)
                .then(|| deviation / (near - deviation) * self.per_radian);
        };
        // In front of the camera every point is at least its depth away.
        if !(deviation >= 0.0 && depth - deviation > self.near.max(1e-12)) {
            return None;
        }
        let angle_units = deviation / (depth - deviation) * self.per_radian;
        let on_image = deviation * focal * (far + deviation) / (depth - deviation).powi(2);
        Some((on_image * per_pixel).max(angle_units))
    }

    fn bound(&self, chord: DVec3, deviation: f64) -> Option<f64> {
        let distance = chord.length();
        if !(deviation >= 0.0 && distance - deviation > 1e-12) {
            return None;
        }
        let angle_units = deviation / (distance - deviation) * self.per_radian;
        let Some((focal, per_pixel)) = self.per_pixel else {
            return Some(angle_units);
        };
        let depth = -chord.z;
        if depth <= self.near {
            return Some(angle_units);
        }
        if depth - deviation <= self.near {
            return None;
        }
        let on_image = deviation * focal * (distance + deviation) / (depth - deviation).powi(2);
        Some((on_image * per_pixel).max(angle_units))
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

    /// A bound on the bending of the mapping of the form ‖D²f(r)‖ ≤ C / ρ(r) (the operator norm
    /// of its second derivative, apparent length per rest length squared), with ρ
    /// ([`Mapping::bending_reach`]) 1-Lipschitz in r: returns C, or `None` when no such bound is
    /// known. Default: `None`.
    ///
    /// Over a convex hull of points rᵢ, ρ ≥ ρ(rᵢ) − |r − rᵢ|, so ‖D²f‖ ≤ K = C / min ρ there, and
    /// the image of any point p = Σ λᵢ rᵢ lies within ½ K Σ λᵢ |rᵢ − p|² of Σ λᵢ f(rᵢ)
    /// (Taylor's theorem with remainder about p, the linear terms cancelling): [`decide`] can
    /// tell without mapping p that an edge or face is within tolerance.
    fn bending_scale(&self) -> Option<f64> {
        None
    }

    /// ρ(r) of [`Mapping::bending_scale`]; called only when that gives a bound. Default: ∞.
    fn bending_reach(&self, rest: DVec3) -> f64 {
        let _ = rest;
        f64::INFINITY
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

/// The bit pattern of a rest position (−0.0 read as 0.0): edges are keyed by these, so that the
/// copies of an edge along a crease, whose vertices are duplicated for their normals, are one.
fn key(p: DVec3) -> [u64; 3] {
    (p + DVec3::ZERO).to_array().map(f64::to_bits)
}

/// The undirected edges of a triangle mesh, keyed by the rest positions of their end points and
/// numbered once per mesh (not per frame), with each face's three sides as edge numbers.
///
/// An edge's canonical direction runs from the end whose position has the smaller bit pattern;
/// split parameters are measured from that end, so both faces of an edge, and both copies of an
/// edge along a crease, see bit-identical points.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct MeshEdges {
    /// Per edge: a representative pair of vertex indices, canonical first end first.
    ends: Vec<[u32; 2]>,
    /// Per face, side k (corner k to corner k + 1): edge number · 2, plus 1 where the side runs
    /// against the edge's canonical direction.
    sides: Vec<[u32; 3]>,
    /// The longest edge's squared rest length.
    longest_sq: f64,
    /// The largest ⅓ Σ |rᵢ − c|² of a face (c its centroid), rest frame.
    widest_spread: f64,
}

impl MeshEdges {
    /// Numbers the edges of `triangles` over vertex positions `rest`: equal positions are one
    /// end, and an edge is numbered when a face first reaches it (once per plan; frames never
    /// look an edge up).
    ///
    /// # Panics
    /// If the mesh has 2³¹ edges or more, or a triangle indexes past `rest` (a caller bug:
    /// meshes are validated before they are planned).
    pub fn new(rest: &[DVec3], triangles: &[[u32; 3]]) -> MeshEdges {
        // One number per distinct position (first reached first).
        let keys: Vec<[u64; 3]> = rest.iter().map(|p| key(*p)).collect();
        let mut place: FxHashMap<[u64; 3], u32> = FxHashMap::default();
        place.reserve(rest.len());
        let position: Vec<u32> = keys
            .iter()
            .map(|k| {
                let next = place.len() as u32;
                *place.entry(*k).or_insert(next)
            })
            .collect();
        drop(place);
        // Edges are numbered in the order faces first reach them (so that deciding them in
        // order walks the vertex arrays as the faces do). Each edge is listed under its lower
        // position, in a row with room for every face side that starts there; a row searched
        // past `ROW_SEARCH` entries (a vertex shared by very many faces) goes on in a hash map.
        const ROW_SEARCH: u32 = 32;
        let distinct = position.iter().map(|&p| p as usize + 1).max().unwrap_or(0);
        let side_ends = |t: &[u32; 3], k: usize| {
            let (i, j) = (t[k], t[(k + 1) % 3]);
            let (pi, pj) = (position[i as usize], position[j as usize]);
            (i, j, pi.min(pj), pi.max(pj))
        };
        let mut start = vec![0usize; distinct + 1];
        for t in triangles {
            for k in 0..3 {
                start[side_ends(t, k).2 as usize + 1] += 1;
            }
        }
        for p in 0..distinct {
            start[p + 1] += start[p];
        }
        let mut filled = vec![0u32; distinct];
        let mut rows = vec![(0u32, 0u32); start[distinct]];
        let mut overflow: FxHashMap<u64, u32> = FxHashMap::default();
        let mut ends = Vec::new();
        let mut sides = vec![[0u32; 3]; triangles.len()];
        for (t, face) in triangles.iter().zip(&mut sides) {
            for (k, side) in face.iter_mut().enumerate() {
                let (i, j, lo, hi) = side_ends(t, k);
                let flipped = keys[i as usize] > keys[j as usize];
                let row = &mut rows[start[lo as usize]..start[lo as usize + 1]];
                let used = filled[lo as usize];
                let searched = used.min(ROW_SEARCH) as usize;
                let found = row[..searched]
                    .iter()
                    .find(|(other, _)| *other == hi)
                    .map(|&(_, e)| e)
                    .or_else(|| {
                        let key = (u64::from(lo) << 32) | u64::from(hi);
                        (used > ROW_SEARCH)
                            .then(|| overflow.get(&key).copied())
                            .flatten()
                    });
                let e = match found {
                    Some(e) => e,
                    None => {
                        let e = u32::try_from(ends.len())
                            .ok()
                            .filter(|e| *e < 1 << 31)
                            .expect("fewer than 2³¹ edges");
                        ends.push(if flipped { [j, i] } else { [i, j] });
                        if used < ROW_SEARCH {
                            row[used as usize] = (hi, e);
                        } else {
                            overflow.insert((u64::from(lo) << 32) | u64::from(hi), e);
                        }
                        filled[lo as usize] = used + 1;
                        e
                    }
                };
                *side = 2 * e + u32::from(flipped);
            }
        }
        let (longest_sq, widest_spread) = triangles
            .par_iter()
            .with_min_len(CHUNK)
            .map(|t| {
                let r = t.map(|i| rest[i as usize]);
                let e2 = [
                    r[0].distance_squared(r[1]),
                    r[1].distance_squared(r[2]),
                    r[2].distance_squared(r[0]),
                ];
                (e2[0].max(e2[1]).max(e2[2]), face_spread(e2))
            })
            .reduce(|| (0.0, 0.0), |a, b| (a.0.max(b.0), a.1.max(b.1)));
        MeshEdges {
            ends,
            sides,
            longest_sq,
            widest_spread,
        }
    }

    /// Number of edges.
    pub fn len(&self) -> usize {
        self.ends.len()
    }

    /// Whether the mesh has no edge.
    pub fn is_empty(&self) -> bool {
        self.ends.is_empty()
    }

    /// Number of faces.
    pub fn face_count(&self) -> usize {
        self.sides.len()
    }

    /// Edge `e`'s representative vertex indices, canonical first end first.
    pub fn ends(&self, e: usize) -> [u32; 2] {
        self.ends[e]
    }

    /// Face `f`'s side `k` (corner k to corner k + 1): its edge number, and whether the side
    /// runs against the edge's canonical direction.
    pub fn side(&self, f: usize, k: usize) -> (usize, bool) {
        let s = self.sides[f][k];
        ((s / 2) as usize, s % 2 == 1)
    }
}

/// A triangle mesh as subdivision sees it: rest positions, triangles and their edge table
/// ([`MeshEdges::new`] of the same positions and triangles).
#[derive(Debug, Clone, Copy)]
pub struct RestMesh<'a> {
    /// Rest-frame vertex positions.
    pub positions: &'a [DVec3],
    /// Triangles.
    pub triangles: &'a [[u32; 3]],
    /// Their edges.
    pub edges: &'a MeshEdges,
}

/// Compressed rows: row r's items are `items[start[r]..start[r + 1]]`; no rows at all (empty
/// `start`) means every row is empty.
#[derive(Debug, Clone, PartialEq)]
struct Rows<T> {
    start: Vec<u32>,
    items: Vec<T>,
}

impl<T> Default for Rows<T> {
    fn default() -> Self {
        Rows {
            start: Vec::new(),
            items: Vec::new(),
        }
    }
}

impl<T: Copy> Rows<T> {
    fn get(&self, r: usize) -> &[T] {
        if self.start.is_empty() {
            return &[];
        }
        &self.items[self.start[r] as usize..self.start[r + 1] as usize]
    }

    /// `rows` rows from sparse (row, count) runs in increasing row order and their items.
    fn from_sparse(rows: usize, runs: &[(u32, u32)], items: Vec<T>) -> Rows<T> {
        if items.is_empty() {
            return Rows::default();
        }
        let mut start = vec![0u32; rows + 1];
        for &(r, n) in runs {
            start[r as usize + 1] = n;
        }
        for r in 0..rows {
            start[r + 1] += start[r];
        }
        Rows { start, items }
    }

    fn from_fn(rows: usize, mut row: impl FnMut(usize) -> Vec<T>) -> Rows<T> {
        let mut runs = Vec::new();
        let mut items = Vec::new();
        for r in 0..rows {
            let v = row(r);
            if !v.is_empty() {
                runs.push((r as u32, v.len() as u32));
                items.extend(v);
            }
        }
        Rows::from_sparse(rows, &runs, items)
    }
}

/// Where one object's mesh needs points in one frame (or, for fixed topology, in any frame).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Decisions {
    /// Per edge ([`MeshEdges`] numbering): split parameters t in (0, 1) from the canonical first
    /// end, sorted.
    edges: Rows<f64>,
    /// Per face: interior barycentric points.
    interior: Rows<[f64; 3]>,
}

impl Decisions {
    /// Decisions given per edge (in [`MeshEdges`] numbering: split parameters from the canonical
    /// first end, sorted) and per face (interior barycentric points).
    pub fn from_fn(
        edges: &MeshEdges,
        edge_points: impl FnMut(usize) -> Vec<f64>,
        face_points: impl FnMut(usize) -> Vec<[f64; 3]>,
    ) -> Decisions {
        Decisions {
            edges: Rows::from_fn(edges.len(), edge_points),
            interior: Rows::from_fn(edges.face_count(), face_points),
        }
    }

    /// Split parameters of edge `e`, from its canonical first end, sorted.
    pub fn edge_points(&self, e: usize) -> &[f64] {
        self.edges.get(e)
    }

    /// Interior barycentric points of face `f`.
    pub fn face_points(&self, f: usize) -> &[[f64; 3]] {
        self.interior.get(f)
    }

    /// New points these decisions add (edge points counted once).
    pub fn new_points(&self) -> usize {
        self.edges.items.len() + self.interior.items.len()
    }

    /// Triangles the refined mesh will have: per face, B + 2I − 2 for B boundary and I interior
    /// points.
    pub fn triangle_count(&self, edges: &MeshEdges) -> usize {
        if self.new_points() == 0 {
            return edges.face_count();
        }
        (0..edges.face_count())
            .map(|f| {
                let boundary: usize = (0..3)
                    .map(|k| 1 + self.edge_points(edges.side(f, k).0).len())
                    .sum();
                boundary + 2 * self.face_points(f).len() - 2
            })
            .sum()
    }

    /// Adds every point of `other` (the union, for fixed topology); both are of the mesh
    /// `edges`.
    pub fn merge(&mut self, other: &Decisions, edges: &MeshEdges) {
        if other.new_points() == 0 {
            return;
        }
        let (mine, theirs) = (&*self, other);
        let merged = Decisions::from_fn(
            edges,
            |e| {
                let mut v = mine.edge_points(e).to_vec();
                v.extend_from_slice(theirs.edge_points(e));
                v.sort_by(f64::total_cmp);
                v.dedup();
                v
            },
            |f| {
                let mut v = mine.face_points(f).to_vec();
                for p in theirs.face_points(f) {
                    if !v.contains(p) {
                        v.push(*p);
                    }
                }
                v
            },
        );
        *self = merged;
    }
}

/// The point budget ran out before the decisions were complete.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct BudgetExceeded;

/// Edges or faces decided per parallel task.
const CHUNK: usize = 8192;

/// A bound (in tolerance units) at or below which the exact test is skipped: it cannot fail.
/// Below 1 by a margin far larger than the rounding of either computation.
const SKIP_BOUND: f64 = 0.9;

/// Decides where the mesh needs points: `seen` are the apparent positions of `mesh`'s vertices,
/// `doppler` their Doppler factors (`None`: no Doppler criterion), `map` the apparent mapping.
/// At most `budget` points are added (the count left is written back); when they run out the
/// work stops at once with [`BudgetExceeded`], so a pathological mapping costs bounded time.
///
/// Edges, then faces, are decided in parallel; each decision depends only on its own edge or
/// face, so the result does not depend on the thread count, and the budget runs out exactly when
/// the points needed exceed it. Where the mapping bounds its bending
/// ([`Mapping::bending_scale`]) and no Doppler criterion applies, an edge or face whose bound on
/// the deviation is well inside the tolerance is not mapped at all. With `max_depth = 0` nothing
/// is evaluated.
pub fn decide<M: Mapping + Sync>(
    mesh: RestMesh<'_>,
    seen: &[DVec3],
    doppler: Option<&[f64]>,
    map: &M,
    options: &SubdivisionOptions,
    budget: &mut usize,
) -> Result<Decisions, BudgetExceeded> {
    let left = AtomicUsize::new(*budget);
    let d = decide_shared(mesh, seen, doppler, map, options, &left)?;
    *budget = left.into_inner();
    Ok(d)
}

/// [`decide`] with a budget shared by several calls running at once (objects decided in
/// parallel): all of them succeed exactly when their points together fit it.
pub fn decide_shared<M: Mapping + Sync>(
    mesh: RestMesh<'_>,
    seen: &[DVec3],
    doppler: Option<&[f64]>,
    map: &M,
    options: &SubdivisionOptions,
    budget: &AtomicUsize,
) -> Result<Decisions, BudgetExceeded> {
    if options.max_depth == 0 {
        return Ok(Decisions::default());
    }
    let out_of_points = AtomicBool::new(false);
    let work = Work {
        budget,
        exhausted: &out_of_points,
        max_depth: options.max_depth,
        delta: doppler.and(options.doppler),
    };
    let tol = &options.tolerance.prepared();
    let rest = mesh.positions;
    let d_of = |i: usize| doppler.map_or(1.0, |d| d[i]);
    // Where the mapping bounds its bending and only geometry decides, edges and faces whose
    // bound lies well inside the tolerance need no mapped point: per vertex once, the bending
    // reach ρ and the apparent position in view coordinates.
    let bending = map.bending_scale().filter(|_| work.delta.is_none());
    let bounder = Bounder::new(&options.tolerance);
    if let Some(c) = bending {
        if whole_mesh_within(mesh, seen, map, c, &bounder) {
            return Ok(Decisions::default());
        }
    }
    let (reach, view): (Vec<f64>, Vec<DVec3>) = match bending {
        Some(_) => rest
            .par_iter()
            .zip(seen)
            .with_min_len(CHUNK)
            .map(|(r, x)| (map.bending_reach(*r), bounder.view(*x)))
            .unzip(),
        None => (Vec::new(), Vec::new()),
    };
    let edges = decide_rows(mesh.edges.len(), &work, |e, ts| {
        let [a, b] = mesh.edges.ends(e).map(|v| v as usize);
        let (ra, rb) = (rest[a], rest[b]);
        if let Some(c) = bending {
            // ρ ≥ (ρ_a + ρ_b − |b − a|)/2 along the edge; chord error at the midpoint of a C²
            // curve: |f(m) − (f(a) + f(b))/2| ≤ K|b − a|²/8.
            let l2 = ra.distance_squared(rb);
            let nearest = 0.5 * (reach[a] + reach[b] - l2.sqrt());
            let bound = (nearest > 0.0)
                .then(|| bounder.bound(0.5 * (view[a] + view[b]), c / nearest * l2 / 8.0))
                .flatten();
            if bound.is_some_and(|u| u <= SKIP_BOUND) {
                return Ok(());
            }
        }
        bisect(
            (ra, rb),
            (seen[a], seen[b]),
            (d_of(a), d_of(b)),
            (0.0, 1.0),
            0,
            map,
            tol,
            &work,
            ts,
        )
    })?;
    let interior = decide_rows(mesh.triangles.len(), &work, |f, pts| {
        let t = mesh.triangles[f];
        let r = t.map(|i| rest[i as usize]);
        let x = t.map(|i| seen[i as usize]);
        if let Some(c) = bending {
            // Every point of the face lies within its longest edge of each corner, so
            // ρ ≥ min ρᵢ − (longest edge); interpolation error at the centroid
            // ≤ ½ K Σ ⅓|rᵢ − c|² = ½ K Σ|edge|²/9.
            let [i, j, k] = t.map(|v| v as usize);
            let e2 = [
                r[0].distance_squared(r[1]),
                r[1].distance_squared(r[2]),
                r[2].distance_squared(r[0]),
            ];
            let longest = e2[0].max(e2[1]).max(e2[2]).sqrt();
            let nearest = reach[i].min(reach[j]).min(reach[k]) - longest;
            let bound = (nearest > 0.0)
                .then(|| {
                    let chord = (view[i] + view[j] + view[k]) / 3.0;
                    bounder.bound(chord, 0.5 * c / nearest * face_spread(e2))
                })
                .flatten();
            if bound.is_some_and(|u| u <= SKIP_BOUND) {
                return Ok(());
            }
        }
        let dc = t.map(|i| d_of(i as usize));
        let corners = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
        split_face(&r, corners, x, dc, 0, map, tol, &work, pts)?;
        pts.sort_by(|a, b| {
            a.iter()
                .zip(b.iter())
                .map(|(x, y)| x.total_cmp(y))
                .find(|o| o.is_ne())
                .unwrap_or(std::cmp::Ordering::Equal)
        });
        pts.dedup();
        Ok(())
    })?;
    Ok(Decisions { edges, interior })
}

/// Σ|edge|²/9 = ⅓ Σ |rᵢ − c|² of a face with squared edge lengths `e2`, c its centroid.
fn face_spread(e2: [f64; 3]) -> f64 {
    (e2[0] + e2[1] + e2[2]) / 9.0
}

/// Whether one bound for the whole mesh shows every edge and face within tolerance: with
/// ρ ≥ min ρᵢ − L over the mesh (L its longest edge) and the largest edge and face of the
/// mesh, the deviation is at most δ everywhere; every chord point lies in the hull of its
/// corners, so its view depth is at least the least vertex depth and its distance at most the
/// greatest (and at least the least less L).
fn whole_mesh_within(
    mesh: RestMesh<'_>,
    seen: &[DVec3],
    map: &(impl Mapping + Sync),
    scale: f64,
    bounder: &Bounder,
) -> bool {
    let (longest_sq, spread) = (mesh.edges.longest_sq, mesh.edges.widest_spread);
    if mesh.positions.is_empty() || !longest_sq.is_finite() {
        return false;
    }
    let far = [
        f64::INFINITY,
        f64::INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    ];
    let [reach, depth, near, distance] = mesh
        .positions
        .par_iter()
        .zip(seen)
        .with_min_len(CHUNK)
        .map(|(r, x)| {
            let v = bounder.view(*x);
            let d = v.length();
            [map.bending_reach(*r), -v.z, d, d]
        })
        .reduce(
            || far,
            |a, b| {
                [
                    a[0].min(b[0]),
                    a[1].min(b[1]),
                    a[2].min(b[2]),
                    a[3].max(b[3]),
                ]
            },
        );
    let longest = longest_sq.sqrt();
    let nearest = reach - longest;
    if nearest.is_nan() || nearest <= 0.0 {
        return false;
    }
    let k = scale / nearest;
    let deviation = (k * longest_sq / 8.0).max(0.5 * k * spread);
    bounder
        .bound_region(depth, near - longest, distance, deviation)
        .is_some_and(|u| u <= SKIP_BOUND)
}

/// Rows that gained items, as (row, count) runs in row order, and their items.
type SparseRows<T> = (Vec<(u32, u32)>, Vec<T>);

/// Runs `decide(row, items)` for every row in parallel chunks and gathers the rows that gained
/// items, in row order. A few rows can hold most of the work (the faces nearest the observer
/// split deepest), so a mesh of few rows is still cut into several chunks per thread; the result
/// does not depend on the chunks.
fn decide_rows<T: Send + Copy>(
    rows: usize,
    work: &Work<'_>,
    decide: impl Fn(usize, &mut Vec<T>) -> Result<(), BudgetExceeded> + Sync,
) -> Result<Rows<T>, BudgetExceeded> {
    let size = (rows / (16 * rayon::current_num_threads())).clamp(16, CHUNK);
    let chunk = |c: usize| -> Result<SparseRows<T>, BudgetExceeded> {
        let mut runs = Vec::new();
        let mut items = Vec::new();
        let mut row_items = Vec::new();
        for r in c * size..rows.min((c + 1) * size) {
            if work.exhausted.load(Ordering::Relaxed) {
                return Err(BudgetExceeded);
            }
            row_items.clear();
            decide(r, &mut row_items)?;
            if !row_items.is_empty() {
                runs.push((r as u32, row_items.len() as u32));
                items.extend_from_slice(&row_items);
            }
        }
        Ok((runs, items))
    };
    let chunks = rows.div_ceil(size);
    let parts: Vec<SparseRows<T>> = if chunks <= 1 {
        (0..chunks).map(chunk).collect::<Result<_, _>>()?
    } else {
        (0..chunks)
            .into_par_iter()
            .map(chunk)
            .collect::<Result<_, _>>()?
    };
    let (mut runs, mut items) = (Vec::new(), Vec::new());
    for (r, i) in parts {
        runs.extend(r);
        items.extend(i);
    }
    Ok(Rows::from_sparse(rows, &runs, items))
}

/// The recursion's limits (points left, shared by every task; depth) and the Doppler tolerance.
struct Work<'a> {
    budget: &'a AtomicUsize,
    exhausted: &'a AtomicBool,
    max_depth: u32,
    delta: Option<f64>,
}

impl Work<'_> {
    /// Takes `points` from the budget; every task's takes succeed exactly when their sum fits.
    fn take(&self, points: usize) -> Result<(), BudgetExceeded> {
        self.budget
            .fetch_update(Ordering::Relaxed, Ordering::Relaxed, |b| {
                b.checked_sub(points)
            })
            .map(|_| ())
            .map_err(|_| {
                self.exhausted.store(true, Ordering::Relaxed);
                BudgetExceeded
            })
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
    tol: &PreparedTolerance,
    work: &Work<'_>,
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
    tol: &PreparedTolerance,
    work: &Work<'_>,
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
///
/// New vertices on an edge are shared by the faces that share the edge's vertex indices; they
/// are numbered in the order faces first reach them. The faces are re-triangulated in parallel
/// and numbered afterwards in face order, so the result does not depend on the thread count.
pub fn build<M: Mapping + Sync>(
    mesh: RestMesh<'_>,
    decisions: &Decisions,
    check: Option<&InteriorCheck<'_, M>>,
) -> Refined {
    let triangles = mesh.triangles;
    let n = mesh.positions.len() as u32;
    let faces: Vec<Option<FaceRefinement>> = (0..triangles.len())
        .into_par_iter()
        .with_min_len(4)
        .map(|f| refine_face(mesh, decisions, check, f))
        .collect();
    let mut out = Refined {
        vertices: Vec::with_capacity(decisions.new_points()),
        triangles: Vec::with_capacity(decisions.triangle_count(mesh.edges)),
    };
    // Per (first, second) vertex pair of a split edge: the number of its first new vertex, and
    // whether its points were numbered against the canonical direction.
    let mut edge_vertices: FxHashMap<(u32, u32), (u32, bool)> = FxHashMap::default();
    let mut ids: Vec<u32> = Vec::new();
    for (f, (t, face)) in triangles.iter().zip(faces).enumerate() {
        let Some(face) = face else {
            out.triangles.push(*t);
            continue;
        };
        // The edges' points first (numbered by the first face to reach them), then the face's
        // own points, as the face lists them.
        for k in 0..3 {
            let (e, flipped) = mesh.edges.side(f, k);
            let ts = decisions.edge_points(e);
            if ts.is_empty() {
                continue;
            }
            let (i, j) = (t[k], t[(k + 1) % 3]);
            let (first, second) = if flipped { (j, i) } else { (i, j) };
            edge_vertices.entry((first, second)).or_insert_with(|| {
                let base = n + out.vertices.len() as u32;
                let mut push = |u: f64| {
                    out.vertices.push(NewVertex {
                        corners: [first, second, second],
                        weights: [1.0 - u, u, 0.0],
                    })
                };
                if flipped {
                    ts.iter().rev().for_each(|&u| push(u));
                } else {
                    ts.iter().for_each(|&u| push(u));
                }
                (base, flipped)
            });
        }
        let local = n + out.vertices.len() as u32;
        out.vertices
            .extend(face.vertices.iter().map(|&weights| NewVertex {
                corners: *t,
                weights,
            }));
        ids.clear();
        ids.extend(face.points.iter().map(|p| match *p {
            FacePoint::Corner(k) => t[k as usize],
            FacePoint::Edge { key, p, last } => {
                let (base, reversed) = edge_vertices[&key];
                base + if reversed { last - p } else { p }
            }
            FacePoint::Own(k) => local + k,
        }));
        out.triangles
            .extend(face.triangles.iter().map(|tri| tri.map(|k| ids[k])));
    }
    out
}

/// A point of a re-triangulated face, before the refinement numbers it: corner k of the face,
/// point p (of the `last + 1` points, in the decisions' order) of the split edge `key`, or the
/// face's own k-th new point.
#[derive(Debug, Clone, Copy)]
enum FacePoint {
    Corner(u32),
    Edge { key: (u32, u32), p: u32, last: u32 },
    Own(u32),
}

/// One face re-triangulated: its points, its own new vertices' weights (interior points, then
/// those the interior check added) and its triangles as indices into `points`.
struct FaceRefinement {
    points: Vec<FacePoint>,
    vertices: Vec<[f64; 3]>,
    triangles: Vec<[usize; 3]>,
}

/// Face `f` re-triangulated, or `None` when it gains no point.
fn refine_face<M: Mapping>(
    mesh: RestMesh<'_>,
    decisions: &Decisions,
    check: Option<&InteriorCheck<'_, M>>,
    f: usize,
) -> Option<FaceRefinement> {
    let t = mesh.triangles[f];
    let interior = decisions.face_points(f);
    let gained = (0..3).any(|k| !decisions.edge_points(mesh.edges.side(f, k).0).is_empty());
    if !gained && interior.is_empty() {
        return None;
    }
    // Boundary loop: corner, its edge's points in order, next corner, ...
    let mut points: Vec<(FacePoint, [f64; 3])> = Vec::new();
    for k in 0..3 {
        let (i, j) = (t[k], t[(k + 1) % 3]);
        let mut corner = [0.0; 3];
        corner[k] = 1.0;
        points.push((FacePoint::Corner(k as u32), corner));
        let (e, flipped) = mesh.edges.side(f, k);
        let ts = decisions.edge_points(e);
        if ts.is_empty() {
            continue;
        }
        // Parameters run from the edge's canonical (geometric) first end, so every copy of the
        // edge — both faces, and both sides of a crease — computes bit-identical points.
        let key = if flipped { (j, i) } else { (i, j) };
        let last = ts.len() as u32 - 1;
        let mut along = |p: usize| {
            let u = ts[p];
            let s = if flipped { 1.0 - u } else { u };
            let mut b = [0.0; 3];
            b[k] = 1.0 - s;
            b[(k + 1) % 3] = s;
            points.push((
                FacePoint::Edge {
                    key,
                    p: p as u32,
                    last,
                },
                b,
            ));
        };
        if flipped {
            (0..ts.len()).rev().for_each(&mut along);
        } else {
            (0..ts.len()).for_each(&mut along);
        }
    }
    let boundary = points.len();
    let mut vertices: Vec<[f64; 3]> = Vec::new();
    for b in interior {
        points.push((FacePoint::Own(vertices.len() as u32), *b));
        vertices.push(*b);
    }
    let r = t.map(|i| mesh.positions[i as usize]);
    let mut rounds = check.map_or(0, |c| c.rounds);
    let mut checked = InteriorChecked::default();
    let triangles = loop {
        let Some(tris) = triangulate_face(&r, &points, boundary) else {
            // Degenerate face: a fan over the boundary keeps the mesh closed.
            break (1..boundary - 1).map(|k| [0, k, k + 1]).collect();
        };
        let added = match (check, rounds) {
            (Some(c), 1..) => interior_midpoints(&r, &points, &tris, c, &mut checked),
            _ => Vec::new(),
        };
        if added.is_empty() {
            break tris;
        }
        for b in added {
            points.push((FacePoint::Own(vertices.len() as u32), b));
            vertices.push(b);
        }
        rounds -= 1;
    };
    Some(FaceRefinement {
        points: points.into_iter().map(|(p, _)| p).collect(),
        vertices,
        triangles,
    })
}

/// What the interior check of one face already knows, kept between its rounds: the images of
/// its points so far (and, where the mapping bounds its bending, their bending reach and view
/// coordinates), and the edges found within tolerance (an edge keeps its two points, so it stays
/// within tolerance in every later triangulation that has it).
#[derive(Default)]
struct InteriorChecked {
    seen: Vec<DVec3>,
    reach: Vec<f64>,
    view: Vec<DVec3>,
    within: FxHashSet<(usize, usize)>,
    tested: FxHashSet<(usize, usize)>,
}

/// Midpoints (barycentric) of the interior edges of a face's triangulation whose image deviates
/// from their chord by more than the tolerance, in the order the triangles reach them. Where
/// the mapping bounds its bending, an edge whose bound lies well inside the tolerance is within
/// it without being mapped, as in [`decide_shared`].
fn interior_midpoints<M: Mapping, P>(
    r: &[DVec3; 3],
    points: &[(P, [f64; 3])],
    tris: &[[usize; 3]],
    check: &InteriorCheck<'_, M>,
    known: &mut InteriorChecked,
) -> Vec<[f64; 3]> {
    let bending = check.map.bending_scale();
    let bounder = Bounder::new(&check.tolerance);
    let new = &points[known.seen.len()..];
    for (_, b) in new {
        let rest = at(r, *b);
        let x = check.map.map(rest);
        known.seen.push(x);
        if bending.is_some() {
            known.reach.push(check.map.bending_reach(rest));
            known.view.push(bounder.view(x));
        }
    }
    let tol = check.tolerance.prepared();
    known.tested.clear();
    // A triangulation of a disc has at most 3T/2 + 2 edges: room for all, no rehash.
    let edges = 3 * tris.len() / 2 + 2;
    known.tested.reserve(edges);
    known
        .within
        .reserve(edges.saturating_sub(known.within.len()));
    let mut out: Vec<[f64; 3]> = Vec::new();
    for tri in tris {
        for k in 0..3 {
            let (i, j) = (tri[k].min(tri[(k + 1) % 3]), tri[k].max(tri[(k + 1) % 3]));
            if known.within.contains(&(i, j)) || !known.tested.insert((i, j)) {
                continue;
            }
            let (bi, bj) = (points[i].1, points[j].1);
            // On the face's boundary when both ends lie on one side (a zero coordinate).
            if (0..3).any(|c| bi[c] == 0.0 && bj[c] == 0.0) {
                continue;
            }
            if let Some(c) = bending {
                // The bound of decide_shared: chord error ≤ K|b − a|²/8 with ρ ≥ (ρ_a + ρ_b −
                // |b − a|)/2 along the edge.
                let l2 = at(r, bi).distance_squared(at(r, bj));
                let nearest = 0.5 * (known.reach[i] + known.reach[j] - l2.sqrt());
                let bound = (nearest > 0.0)
                    .then(|| {
                        let chord = 0.5 * (known.view[i] + known.view[j]);
                        bounder.bound(chord, c / nearest * l2 / 8.0)
                    })
                    .flatten();
                if bound.is_some_and(|u| u <= SKIP_BOUND) {
                    known.within.insert((i, j));
                    continue;
                }
            }
            let m = [0, 1, 2].map(|c| 0.5 * (bi[c] + bj[c]));
            let xm = check.map.map(at(r, m));
            if xm.is_finite() && tol.edge_error(known.seen[i], known.seen[j], xm) > 1.0 {
                out.push(m);
            } else {
                known.within.insert((i, j));
            }
        }
    }
    out
}

/// CDT of a face's points in its own parameter space; the first `boundary` points form the
/// boundary loop (counter-clockwise). Returns triangles as indices into `points`, wound like the
/// face.
///
/// The parameter space is the triangle (0, 0), (2, 0), (1, 7/4) — nearly equilateral — at
/// (2b₁ + b₂, 7/4 · b₂): split parameters are dyadic and the map's coefficients too, so boundary
/// points lie *exactly* on its edges and spade's exact predicates see them as collinear (no
/// sliver can form along an edge). In the right-angled reference triangle a regular refinement
/// puts four points on one circle in every grid square, a tie the Delaunay test can only settle
/// by exact arithmetic and then settles arbitrarily; in the near-equilateral one such ties are
/// rare and the triangles are better shaped.
fn triangulate_face<P>(
    r: &[DVec3; 3],
    points: &[(P, [f64; 3])],
    boundary: usize,
) -> Option<Vec<[usize; 3]>> {
    use spade::{ConstrainedDelaunayTriangulation, Point2, Triangulation};
    if (r[1] - r[0]).cross(r[2] - r[0]).length() == 0.0 {
        return None;
    }
    let mut cdt = ConstrainedDelaunayTriangulation::<Point2<f64>>::new();
    let mut handles = Vec::with_capacity(points.len());
    for (k, (_, b)) in points.iter().enumerate() {
        // Vertices are numbered in insertion order; a point at the place of an earlier one
        // returns the earlier one's handle.
        let h = cdt
            .insert(Point2::new(2.0 * b[1] + b[2], 1.75 * b[2]))
            .ok()?;
        if h.index() != k {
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
        .map(|f| f.vertices().map(|h| h.fix().index()))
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
    let tolerance = tolerance.prepared();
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
        let edges = MeshEdges::new(&m.positions, &m.triangles);
        let mesh = RestMesh {
            positions: &m.positions,
            triangles: &m.triangles,
            edges: &edges,
        };
        let d = decide(mesh, &seen, None, &map, &o, &mut 1000).unwrap();
        // Angles of an affine image still bend under perspective only in depth, never on the
        // sky: no edge point deviates from its chord's great circle.
        assert_eq!(d.new_points(), 0);
    }

    #[test]
    fn edges_are_numbered_once_across_faces_and_creases() {
        // Two triangles sharing the diagonal of a square, the second with its own copies of the
        // diagonal's vertices (a crease): 5 distinct edges, the diagonal shared.
        let rest = [
            DVec3::ZERO,
            DVec3::X,
            DVec3::new(1.0, 1.0, 0.0),
            DVec3::ZERO,
            DVec3::new(1.0, 1.0, 0.0),
            DVec3::Y,
        ];
        let tris = [[0, 1, 2], [3, 4, 5]];
        let edges = MeshEdges::new(&rest, &tris);
        assert_eq!(edges.len(), 5);
        let (a, fa) = edges.side(0, 2); // 2 → 0
        let (b, fb) = edges.side(1, 0); // 3 → 4
        assert_eq!(a, b);
        assert_ne!(
            fa, fb,
            "the two faces run the diagonal in opposite directions"
        );
        // The canonical first end is the one with the smaller bit pattern: the origin.
        assert_eq!(rest[edges.ends(a)[0] as usize], DVec3::ZERO);
    }

    #[test]
    fn edges_are_numbered_as_a_hash_map_of_position_pairs_numbers_them() {
        // The definition: equal positions are one end; an edge gets the next number when a face
        // first reaches it. The sphere's poles have more edges than a row is searched for.
        let mut creased = crate::mesh::Builtin::Cube.mesh(3).unwrap();
        creased = creased.with_crease_normals(45.0);
        let mut shuffled = crate::mesh::Builtin::Sphere.mesh(80).unwrap();
        std::sync::Arc::make_mut(&mut shuffled.triangles).reverse();
        for mesh in [
            crate::mesh::Builtin::Sphere.mesh(80).unwrap(),
            creased,
            shuffled,
        ] {
            let (rest, tris) = (&mesh.positions, &mesh.triangles);
            let edges = MeshEdges::new(rest, tris);
            let mut number: std::collections::HashMap<([u64; 3], [u64; 3]), u32> =
                Default::default();
            for (f, t) in tris.iter().enumerate() {
                for k in 0..3 {
                    let (i, j) = (t[k] as usize, t[(k + 1) % 3] as usize);
                    let (a, b) = (key(rest[i]), key(rest[j]));
                    let next = number.len() as u32;
                    let e = *number.entry((a.min(b), a.max(b))).or_insert(next);
                    if e == next {
                        let first = if a > b { [j, i] } else { [i, j] };
                        assert_eq!(edges.ends(e as usize), first.map(|v| v as u32));
                    }
                    let (got, flipped) = edges.side(f, k);
                    assert_eq!((got, flipped), (e as usize, a > b), "face {f} side {k}");
                }
            }
            assert_eq!(edges.len(), number.len());
        }
    }

    #[test]
    fn deviation_bound_covers_the_exact_error() {
        let camera = Camera {
            rotation: glam::DQuat::IDENTITY,
            fov_y: 1.2,
            width: 640,
            height: 480,
            near: 1e-3,
        };
        let tol = Tolerance::Pixels { px: 0.5, camera };
        let (a, b) = (DVec3::new(-1.0, 0.3, -4.0), DVec3::new(2.0, -0.5, -6.0));
        let chord = 0.5 * (a + b);
        for (k, dir) in [DVec3::X, DVec3::Y, DVec3::Z, DVec3::ONE.normalize()]
            .iter()
            .enumerate()
        {
            let dev = 1e-3 * (k + 1) as f64;
            let m = chord + *dir * dev;
            let bound = tol.deviation_bound(chord, dev).unwrap();
            assert!(tol.edge_error(a, b, m) <= bound, "{dir}");
            assert!(tol.point_error(chord, m) <= bound, "{dir}");
        }
        // Behind the camera only the angle counts; at the observer nothing is bounded.
        let behind = DVec3::new(0.0, 0.0, 5.0);
        let bound = tol.deviation_bound(behind, 1e-3).unwrap();
        assert!(tol.point_error(behind, behind + DVec3::X * 1e-3) <= bound);
        assert_eq!(tol.deviation_bound(DVec3::new(0.0, 0.0, -1e-3), 1e-2), None);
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
        let tris = [[0, 1, 2]];
        let edges = MeshEdges::new(&rest, &tris);
        let mesh = RestMesh {
            positions: &rest,
            triangles: &tris,
            edges: &edges,
        };
        let o = SubdivisionOptions {
            tolerance: Tolerance::Angle { radians: 1.0 },
            max_depth: 12,
            max_triangles: 100_000,
            doppler: Some(0.03),
        };
        let d = decide(mesh, &seen, Some(&doppler), &Ramp, &o, &mut 100_000).unwrap();
        let (e, _) = edges.side(0, 0);
        let ts = d.edge_points(e);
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
        let d = decide(mesh, &seen, Some(&doppler), &Ramp, &off, &mut 100_000).unwrap();
        assert_eq!(d.new_points(), 0);
    }
}
