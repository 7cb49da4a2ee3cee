//! The edge table ([`MeshEdges`]): a mesh's undirected edges keyed by the rest positions of their
//! ends and numbered once per plan, each face's sides as edge numbers; and compact rows of
//! per-edge or per-face items.

use glam::DVec3;
use rayon::prelude::*;
use rustc_hash::FxHashMap;

/// Edges or faces decided per parallel task.
pub(super) const CHUNK: usize = 8192;

/// Σ|edge|²/9 = ⅓ Σ |rᵢ − c|² of a face with squared edge lengths `e2`, c its centroid.
pub(super) fn face_spread(e2: [f64; 3]) -> f64 {
    (e2[0] + e2[1] + e2[2]) / 9.0
}

/// The bit pattern of a rest position (−0.0 read as 0.0): edges are keyed by these, so that the
/// copies of an edge along a crease, whose vertices are duplicated for their normals, are one.
pub(super) fn key(p: DVec3) -> [u64; 3] {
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
    pub(super) ends: Vec<[u32; 2]>,
    /// Per face, side k (corner k to corner k + 1): edge number · 2, plus 1 where the side runs
    /// against the edge's canonical direction.
    pub(super) sides: Vec<[u32; 3]>,
    /// The longest edge's squared rest length.
    pub(super) longest_sq: f64,
    /// The largest ⅓ Σ |rᵢ − c|² of a face (c its centroid), rest frame.
    pub(super) widest_spread: f64,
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
pub(super) struct Rows<T> {
    pub(super) start: Vec<u32>,
    pub(super) items: Vec<T>,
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
    pub(super) fn get(&self, r: usize) -> &[T] {
        if self.start.is_empty() {
            return &[];
        }
        &self.items[self.start[r] as usize..self.start[r + 1] as usize]
    }

    /// `rows` rows from sparse (row, count) runs in increasing row order and their items.
    pub(super) fn from_sparse(rows: usize, runs: &[(u32, u32)], items: Vec<T>) -> Rows<T> {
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

    pub(super) fn from_fn(rows: usize, mut row: impl FnMut(usize) -> Vec<T>) -> Rows<T> {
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
