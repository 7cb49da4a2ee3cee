//! The refined mesh from the decisions: new vertices shared along edges, each face that gained
//! points re-triangulated by a constrained Delaunay triangulation in its own plane, the interior
//! edges checked against the tolerance.

use super::decide::{at, Decisions, SKIP_BOUND};
use super::tolerance::Bounder;
use super::{Mapping, RestMesh, Tolerance};
use glam::DVec3;
use rayon::prelude::*;
use rustc_hash::{FxHashMap, FxHashSet};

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
pub(super) enum FacePoint {
    Corner(u32),
    Edge { key: (u32, u32), p: u32, last: u32 },
    Own(u32),
}

/// One face re-triangulated: its points, its own new vertices' weights (interior points, then
/// those the interior check added) and its triangles as indices into `points`.
pub(super) struct FaceRefinement {
    pub(super) points: Vec<FacePoint>,
    pub(super) vertices: Vec<[f64; 3]>,
    pub(super) triangles: Vec<[usize; 3]>,
}

/// Face `f` re-triangulated, or `None` when it gains no point.
pub(super) fn refine_face<M: Mapping>(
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
    // A face whose corners disagree about shadows has its shadow's edge checked inside too.
    let shadowed = check.and_then(|c| {
        let m = t.map(|v| c.map.shadow_mask(v as usize));
        (m[0] != m[1] || m[1] != m[2]).then_some(t)
    });
    let mut rounds = check.map_or(0, |c| c.rounds);
    let mut checked = InteriorChecked::default();
    let triangles = loop {
        let Some(tris) = triangulate_face(&r, &points, boundary) else {
            // Degenerate face: a fan over the boundary keeps the mesh closed.
            break (1..boundary - 1).map(|k| [0, k, k + 1]).collect();
        };
        let added = match (check, rounds) {
            (Some(c), 1..) => interior_midpoints(&r, shadowed, &points, &tris, c, &mut checked),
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
pub(super) struct InteriorChecked {
    pub(super) seen: Vec<DVec3>,
    /// The points' shadow masks, in a face whose corners disagree.
    pub(super) masks: Vec<u64>,
    pub(super) reach: Vec<f64>,
    pub(super) view: Vec<DVec3>,
    pub(super) within: FxHashSet<(usize, usize)>,
    pub(super) tested: FxHashSet<(usize, usize)>,
}

/// Midpoints (barycentric) of the interior edges of a face's triangulation whose image deviates
/// from their chord by more than the tolerance, in the order the triangles reach them. Where
/// the mapping bounds its bending, an edge whose bound lies well inside the tolerance is within
/// it without being mapped, as in [`decide_shared`]. In a face whose corners (original vertices
/// `shadowed`) disagree about shadows, an edge whose ends disagree is split while its image is
/// longer than the tolerance.
pub(super) fn interior_midpoints<M: Mapping, P>(
    r: &[DVec3; 3],
    shadowed: Option<[u32; 3]>,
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
        if let Some(face) = shadowed {
            // A corner keeps its own vertex's mask.
            let mask = match (0..3).find(|&k| b[k] == 1.0) {
                Some(k) => check.map.shadow_mask(face[k] as usize).unwrap_or(0),
                None => check.map.shadow_mask_at(face, *b),
            };
            known.masks.push(mask);
        }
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
            let shadow_edge = shadowed.is_some()
                && known.masks[i] != known.masks[j]
                && tol.point_error(known.seen[i], known.seen[j]) > 2.0;
            if let (Some(c), false) = (bending, shadow_edge) {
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
            if xm.is_finite()
                && (shadow_edge || tol.edge_error(known.seen[i], known.seen[j], xm) > 1.0)
            {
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
pub(super) fn triangulate_face<P>(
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
