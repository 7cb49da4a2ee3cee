//! Where the mesh needs points: per-edge midpoint bisection and per-face 4-splits against the
//! tolerance (and the Doppler criterion), decided in parallel under one shared point budget.

use super::edges::{face_spread, MeshEdges, Rows, CHUNK};
use super::tolerance::Bounder;
use super::tolerance::PreparedTolerance;
use super::{doppler_spread, Mapping, RestMesh, SubdivisionOptions};
use glam::DVec3;
use rayon::prelude::*;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

/// Where one object's mesh needs points in one frame (or, for fixed topology, in any frame).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Decisions {
    /// Per edge ([`MeshEdges`] numbering): split parameters t in (0, 1) from the canonical first
    /// end, sorted.
    pub(super) edges: Rows<f64>,
    /// Per face: interior barycentric points.
    pub(super) interior: Rows<[f64; 3]>,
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

/// A bound (in tolerance units) at or below which the exact test is skipped: it cannot fail.
/// Below 1 by a margin far larger than the rounding of either computation.
pub(super) const SKIP_BOUND: f64 = 0.9;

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
    // Shadow masks: 0 everywhere without shadows, so that no edge's ends disagree.
    let shadows = !rest.is_empty() && map.shadow_mask(0).is_some();
    let m_of = |i: usize| map.shadow_mask(i).unwrap_or(0);
    let uniform_masks = !shadows || (1..rest.len()).all(|i| m_of(i) == m_of(0));
    // Where the mapping bounds its bending and only geometry decides, edges and faces whose
    // bound lies well inside the tolerance need no mapped point: per vertex once, the bending
    // reach ρ and the apparent position in view coordinates.
    let bending = map.bending_scale().filter(|_| work.delta.is_none());
    let bounder = Bounder::new(&options.tolerance);
    if let (Some(c), true) = (bending, uniform_masks) {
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
        let masks = (m_of(a), m_of(b));
        if let (Some(c), true) = (bending, masks.0 == masks.1) {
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
        let ends = [a, b].map(|v| v as u32);
        bisect(
            (ra, rb),
            (seen[a], seen[b]),
            (d_of(a), d_of(b)),
            (ends, masks),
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

/// Whether one bound for the whole mesh shows every edge and face within tolerance: with
/// ρ ≥ min ρᵢ − L over the mesh (L its longest edge) and the largest edge and face of the
/// mesh, the deviation is at most δ everywhere; every chord point lies in the hull of its
/// corners, so its view depth is at least the least vertex depth and its distance at most the
/// greatest (and at least the least less L).
pub(super) fn whole_mesh_within(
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
pub(super) type SparseRows<T> = (Vec<(u32, u32)>, Vec<T>);

/// Runs `decide(row, items)` for every row in parallel chunks and gathers the rows that gained
/// items, in row order. A few rows can hold most of the work (the faces nearest the observer
/// split deepest), so a mesh of few rows is still cut into several chunks per thread; the result
/// does not depend on the chunks.
pub(super) fn decide_rows<T: Send + Copy>(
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
pub(super) struct Work<'a> {
    pub(super) budget: &'a AtomicUsize,
    pub(super) exhausted: &'a AtomicBool,
    pub(super) max_depth: u32,
    pub(super) delta: Option<f64>,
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

/// Bisects the part (t0, t1) of the edge from rest point `ra` (original vertex `ends[0]`) to
/// `rb` (`ends[1]`), whose ends are seen at `xa`, `xb` with Doppler factors `da`, `db` and
/// shadow masks `ma`, `mb`, pushing the split parameters in order.
#[allow(clippy::too_many_arguments)]
pub(super) fn bisect(
    (ra, rb): (DVec3, DVec3),
    (xa, xb): (DVec3, DVec3),
    (da, db): (f64, f64),
    (ends, (ma, mb)): ([u32; 2], (u64, u64)),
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
    // The rendered edge of the shadow, where the light interpolated between a lit and a dark
    // end is half way, lies within half the segment of the true one.
    let shadow_edge = ma != mb && tol.point_error(xa, xb) > 2.0;
    if !xm.is_finite()
        || (!shadow_edge
            && tol.edge_error(xa, xb, xm) <= 1.0
            && !doppler_spread(work.delta, &[da, db, dm]))
    {
        return Ok(());
    }
    work.take(1)?;
    let mm = if ma == mb {
        ma
    } else {
        let [a, b] = ends;
        map.shadow_mask_at([a, b, b], [1.0 - tm, tm, 0.0])
    };
    let r = (ra, rb);
    bisect(
        r,
        (xa, xm),
        (da, dm),
        (ends, (ma, mm)),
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
        (ends, (mm, mb)),
        (tm, t1),
        depth + 1,
        map,
        tol,
        work,
        out,
    )
}

pub(super) fn at(r: &[DVec3; 3], b: [f64; 3]) -> DVec3 {
    r[0] * b[0] + r[1] * b[1] + r[2] * b[2]
}

/// 4-splits the part of the face with rest corners `r` at barycentric `corners`, seen at `x`
/// with Doppler factors `d`, pushing the interior points it adds. (A shadow's edge inside a face
/// is refined by [`super::build`]'s interior check, between the points its two crossed edges
/// gained.)
#[allow(clippy::too_many_arguments)]
pub(super) fn split_face(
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
