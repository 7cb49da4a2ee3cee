//! Indexed triangle meshes in an object's rest frame: validation, builtin primitives, and the
//! triangulation of non-convex polygons.
//!
//! Meshes know nothing of motion. Vertex positions are f64 rest-frame coordinates; triangles are
//! counter-clockwise seen from outside (glTF winding). Vertices are shared between faces, so an
//! edge is identified by its two vertex indices and a closed surface has every edge in exactly two
//! triangles.
//!
//! Polygons with more than three corners are triangulated with a constrained Delaunay
//! triangulation (spade) in the polygon's own plane, found by Newell's method (M. E. Newell,
//! via Sutherland, Sproull & Schumacker 1974), so non-convex faces come out right — a fan
//! triangulation would not.

mod builtin;
mod morph;
mod texture;

pub use builtin::{Builtin, BuiltinError};
pub use morph::MorphTargets;
pub use texture::{Texture, TextureError, MAX_TEXTURE_SIDE, UV_SLACK};

use glam::{DVec2, DVec3};
use rayon::prelude::*;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

/// Items per parallel task in the mesh passes: below it a pass runs on the calling thread.
const PARALLEL_CHUNK: usize = 4096;

/// The crease angle (degrees) of the meshes relexport plans: faces meeting at more than this
/// are shaded flat, smoother joins are shaded smooth ([`Mesh::with_crease_normals`]).
pub const CREASE_DEG: f64 = 45.0;

/// The angle (radians) by which [`Mesh::with_crease_normals`] keeps its per-vertex shortcut
/// inside half the crease angle: far above the rounding of a dot product of unit vectors
/// (~1e-16), so the shortcut is taken only where every pair of faces passes the exact test.
pub const SMOOTH_MARGIN_RAD: f64 = 1e-6;

/// Index of a vertex in a [`Mesh`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct VertexId(pub u32);

/// An indexed triangle mesh in rest-frame coordinates.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Mesh {
    /// Vertex positions.
    pub positions: Vec<DVec3>,
    /// Optional per-vertex linear RGB colour (from the mesh file); same length as `positions`.
    pub colors: Option<Vec<DVec3>>,
    /// Optional per-vertex unit normals, rest frame; same length as `positions`. Without them,
    /// shading uses [`Mesh::smooth_normals`].
    pub normals: Option<Vec<DVec3>>,
    /// Triangles as vertex indices, counter-clockwise from outside; shared (a plan and its
    /// frames use the same triangles as the mesh they were made from).
    pub triangles: Arc<Vec<[u32; 3]>>,
    /// Optional per-vertex texture coordinates (glTF convention, [`Texture`]); same length as
    /// `positions`. A vertex on a texture seam is one vertex per side.
    pub uvs: Option<Vec<DVec2>>,
    /// The albedo texture over `uvs`; it replaces `colors`.
    pub texture: Option<Arc<Texture>>,
    /// An emissive texture over `uvs` (linear RGB; a white texel emits daylight of luminance
    /// 1, [`crate::shading::ColourPlan::texel_emission`]), added to what the surface reflects.
    pub emission_texture: Option<Arc<Texture>>,
    /// Shape animation: morph targets and their keyed weights ([`MorphTargets`]).
    pub morph: Option<Arc<MorphTargets>>,
}

/// Why a mesh was rejected by [`Mesh::validate`].
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MeshError {
    /// The mesh has no triangles (before or after dropping degenerate ones).
    #[error("mesh is empty: it has no (non-degenerate) triangles")]
    Empty,
    /// A vertex coordinate is NaN or infinite.
    #[error("vertex {index} has a non-finite coordinate {position:?}")]
    NonFiniteVertex {
        /// The vertex index.
        index: usize,
        /// Its position.
        position: [f64; 3],
    },
    /// A triangle refers to a vertex that does not exist.
    #[error("triangle {triangle} refers to vertex {vertex}, but the mesh has {count} vertices")]
    IndexOutOfRange {
        /// The triangle index.
        triangle: usize,
        /// The bad vertex index.
        vertex: u32,
        /// The number of vertices.
        count: usize,
    },
    /// The normal array has the wrong length or a non-finite entry.
    #[error("mesh has {normals} vertex normals for {positions} vertices, or a non-finite normal")]
    Normals {
        /// Number of normals.
        normals: usize,
        /// Number of positions.
        positions: usize,
    },
    /// The texture-coordinate array has the wrong length or a non-finite entry, or a texture
    /// comes without coordinates.
    #[error("mesh has {uvs} texture coordinates for {positions} vertices, or a non-finite one (a texture needs one per vertex)")]
    Uvs {
        /// Number of texture coordinates.
        uvs: usize,
        /// Number of positions.
        positions: usize,
    },
    /// A textured mesh has texture coordinates outside [0, 1] (tiling is not supported).
    #[error("vertex {index} has texture coordinates {uv:?} outside [0, 1]: relexport bakes each texel once, so textures cannot tile or repeat")]
    UvOutOfRange {
        /// The vertex index.
        index: usize,
        /// Its coordinates.
        uv: [f64; 2],
    },
    /// The morph targets or their weight keys do not fit the mesh.
    #[error("shape animation: {reason}")]
    Morph {
        /// What is wrong.
        reason: String,
    },
    /// The colour array length differs from the vertex count.
    #[error("mesh has {colors} vertex colours for {positions} vertices")]
    ColorCount {
        /// Number of colours.
        colors: usize,
        /// Number of positions.
        positions: usize,
    },
}

/// What [`Mesh::validate`] changed.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct MeshReport {
    /// Triangles dropped because they have zero area or repeat a vertex.
    pub dropped_degenerate: usize,
}

impl Mesh {
    /// Number of vertices.
    pub fn vertex_count(&self) -> usize {
        self.positions.len()
    }

    /// Number of triangles.
    pub fn triangle_count(&self) -> usize {
        self.triangles.len()
    }

    /// Checks the mesh and drops degenerate triangles (repeated vertex, or area so small that the
    /// triangle's normal is not defined in f64: |cross| ≤ 1e-24 · (longest edge)²).
    ///
    /// # Errors
    /// Non-finite vertices, out-of-range indices, a colour array of the wrong length, or no
    /// triangle left.
    pub fn validate(&mut self) -> Result<MeshReport, MeshError> {
        if let Some((index, p)) = self
            .positions
            .iter()
            .enumerate()
            .find(|(_, p)| !p.is_finite())
        {
            return Err(MeshError::NonFiniteVertex {
                index,
                position: p.to_array(),
            });
        }
        if let Some(c) = &self.colors {
            if c.len() != self.positions.len() {
                return Err(MeshError::ColorCount {
                    colors: c.len(),
                    positions: self.positions.len(),
                });
            }
        }
        if let Some(n) = &self.normals {
            if n.len() != self.positions.len() || n.iter().any(|v| !v.is_finite()) {
                return Err(MeshError::Normals {
                    normals: n.len(),
                    positions: self.positions.len(),
                });
            }
        }
        if let Some(uvs) = &self.uvs {
            if uvs.len() != self.positions.len() || uvs.iter().any(|v| !v.is_finite()) {
                return Err(MeshError::Uvs {
                    uvs: uvs.len(),
                    positions: self.positions.len(),
                });
            }
        }
        if self.texture.is_some() || self.emission_texture.is_some() {
            let Some(uvs) = &self.uvs else {
                return Err(MeshError::Uvs {
                    uvs: 0,
                    positions: self.positions.len(),
                });
            };
            let range = -UV_SLACK..=1.0 + UV_SLACK;
            if let Some((index, uv)) = uvs
                .iter()
                .enumerate()
                .find(|(_, uv)| !range.contains(&uv.x) || !range.contains(&uv.y))
            {
                return Err(MeshError::UvOutOfRange {
                    index,
                    uv: uv.to_array(),
                });
            }
        }
        if let Some(morph) = &self.morph {
            morph.validate(self.positions.len())?;
        }
        let count = self.positions.len();
        if let Some((triangle, &vertex)) = self
            .triangles
            .par_iter()
            .enumerate()
            .with_min_len(PARALLEL_CHUNK)
            .filter_map(|(i, t)| t.iter().find(|&&v| v as usize >= count).map(|v| (i, v)))
            .find_first(|_| true)
        {
            return Err(MeshError::IndexOutOfRange {
                triangle,
                vertex,
                count,
            });
        }
        let before = self.triangles.len();
        let positions = &self.positions;
        let degenerate: Vec<bool> = self
            .triangles
            .par_iter()
            .with_min_len(PARALLEL_CHUNK)
            .map(|t| is_degenerate(positions, t))
            .collect();
        if degenerate.par_iter().any(|d| *d) {
            let mut flags = degenerate.iter();
            Arc::make_mut(&mut self.triangles)
                .retain(|_| !*flags.next().expect("one flag per triangle"));
        }
        let report = MeshReport {
            dropped_degenerate: before - self.triangles.len(),
        };
        if self.triangles.is_empty() {
            return Err(MeshError::Empty);
        }
        Ok(report)
    }

    /// Per-vertex normals: the area-weighted mean of the incident faces' normals (unit; +Y for a
    /// vertex no face uses).
    pub fn smooth_normals(&self) -> Vec<DVec3> {
        let mut n = vec![DVec3::ZERO; self.positions.len()];
        for t in self.triangles.iter() {
            let [a, b, c] = t.map(|i| self.positions[i as usize]);
            let f = (b - a).cross(c - a);
            for &i in t {
                n[i as usize] += f;
            }
        }
        n.into_iter()
            .map(|v| v.try_normalize().unwrap_or(DVec3::Y))
            .collect()
    }

    /// Splits vertices along creases, where adjacent faces meet at more than `crease_deg`, and
    /// gives every vertex a normal: each corner's normal is the area-weighted mean of the faces
    /// round its vertex that are within the crease angle of its own face (summed in face order),
    /// and corners with equal (vertex, normal) share one vertex. Smooth surfaces stay welded; a
    /// cube gets flat faces. Colours follow their vertices. Existing normals are kept as they
    /// are.
    ///
    /// A vertex whose faces all lie within half the crease angle (less [`SMOOTH_MARGIN_RAD`]) of
    /// their mean has every pair of its faces within the crease angle, so each corner keeps every
    /// face and all its corners get the normalized sum of all its faces: that sum is computed
    /// once per vertex (in parallel) and only the other vertices are worked out corner by corner.
    /// Both routes sum the same faces in the same order, so the result is the same bit for bit.
    pub fn with_crease_normals(self, crease_deg: f64) -> Mesh {
        if self.normals.is_some() {
            return self;
        }
        let smooth = self.shared_normals(crease_deg);
        if smooth.iter().all(|n| !n.x.is_nan()) {
            return self.renumbered(smooth);
        }
        let face_normal: Vec<DVec3> = self
            .triangles
            .par_iter()
            .map(|t| self.face_normal(t))
            .collect();
        self.split_along_creases(&face_normal, &smooth, crease_deg)
    }

    /// Twice the area times the unit normal of triangle `t`.
    #[inline]
    fn face_normal(&self, t: &[u32; 3]) -> DVec3 {
        let [a, b, c] = t.map(|i| self.positions[i as usize]);
        (b - a).cross(c - a)
    }

    /// Per vertex, the normal all its corners share when its faces lie within half the crease
    /// angle of their mean, NaN elsewhere. The sums run over the faces in face order, as the
    /// corner-by-corner sums do.
    fn shared_normals(&self, crease_deg: f64) -> Vec<DVec3> {
        let not_smooth = DVec3::splat(f64::NAN);
        let half = crease_deg.to_radians() / 2.0 - SMOOTH_MARGIN_RAD;
        if half <= SMOOTH_MARGIN_RAD || crease_deg.to_radians() > std::f64::consts::PI {
            return vec![not_smooth; self.positions.len()];
        }
        let mut mean = vec![DVec3::ZERO; self.positions.len()];
        for t in self.triangles.iter() {
            let n = self.face_normal(t);
            for &v in t {
                mean[v as usize] += n;
            }
        }
        mean.par_iter_mut()
            .for_each(|m| *m = m.try_normalize().unwrap_or(not_smooth));
        // A vertex is not smooth when any of its faces leaves the cone: an order-free "or", so
        // the faces are checked in parallel.
        let cos_half = half.cos();
        let outside: Vec<AtomicBool> = (0..mean.len()).map(|_| AtomicBool::new(false)).collect();
        self.triangles
            .par_iter()
            .with_min_len(PARALLEL_CHUNK)
            .for_each(|t| {
                let n = self.face_normal(t);
                let length = n.length();
                for &v in t {
                    if !(length > 0.0 && n.dot(mean[v as usize]) >= cos_half * length) {
                        outside[v as usize].store(true, Ordering::Relaxed);
                    }
                }
            });
        mean.par_iter_mut()
            .zip(&outside)
            .filter(|(_, o)| o.load(Ordering::Relaxed))
            .for_each(|(m, _)| *m = not_smooth);
        mean
    }

    /// The mesh with one normal per vertex (`normals`), its vertices numbered in the order the
    /// corners first reach them (vertices no triangle uses are dropped): what
    /// [`Mesh::split_along_creases`] gives when no vertex is split.
    fn renumbered(self, normals: Vec<DVec3>) -> Mesh {
        let count = self.positions.len();
        if numbered_in_first_reach_order(&self.triangles, count) {
            return Mesh {
                normals: Some(normals),
                ..self
            };
        }
        let mut order = vec![u32::MAX; count];
        let mut next = 0u32;
        for t in self.triangles.iter() {
            for &v in t {
                let o = &mut order[v as usize];
                if *o == u32::MAX {
                    *o = next;
                    next += 1;
                }
            }
        }
        let mut origin = vec![0usize; next as usize];
        for (v, &o) in order.iter().enumerate() {
            if o != u32::MAX {
                origin[o as usize] = v;
            }
        }
        let gather =
            |values: &[DVec3]| -> Vec<DVec3> { origin.par_iter().map(|&v| values[v]).collect() };
        Mesh {
            positions: gather(&self.positions),
            colors: self.colors.as_deref().map(gather),
            normals: Some(gather(&normals)),
            triangles: Arc::new(
                self.triangles
                    .par_iter()
                    .map(|t| t.map(|v| order[v as usize]))
                    .collect(),
            ),
            uvs: self
                .uvs
                .as_deref()
                .map(|uvs| origin.par_iter().map(|&v| uvs[v]).collect()),
            texture: self.texture.clone(),
            emission_texture: self.emission_texture.clone(),
            morph: self.morph.as_ref().map(|m| Arc::new(m.gathered(&origin))),
        }
    }

    /// [`Mesh::with_crease_normals`] corner by corner, except at the vertices `smooth` gives a
    /// normal.
    fn split_along_creases(
        &self,
        face_normal: &[DVec3],
        smooth: &[DVec3],
        crease_deg: f64,
    ) -> Mesh {
        let count = self.positions.len();
        let cos_crease = crease_deg.to_radians().cos();
        // The faces round each vertex, in face order (compressed rows): counted into
        // `start[v + 2]`, summed, then placed by advancing `start[v + 1]` to where v's row ends.
        let mut start = vec![0u32; count + 2];
        for t in self.triangles.iter() {
            for &v in t {
                start[v as usize + 2] += 1;
            }
        }
        for v in 2..start.len() {
            start[v] += start[v - 1];
        }
        let mut faces = vec![0u32; self.triangles.len() * 3];
        for (f, t) in self.triangles.iter().enumerate() {
            for &v in t {
                let slot = &mut start[v as usize + 1];
                faces[*slot as usize] = f as u32;
                *slot += 1;
            }
        }
        let faces_of = |v: usize| &faces[start[v] as usize..start[v + 1] as usize];
        let corner_normal = |v: usize, own: DVec3| {
            faces_of(v)
                .iter()
                .map(|&g| face_normal[g as usize])
                .filter(|g| g.normalize_or_zero().dot(own) >= cos_crease)
                .sum::<DVec3>()
                .try_normalize()
                .unwrap_or(own)
        };
        let mut out = Mesh {
            positions: Vec::with_capacity(count),
            colors: self.colors.as_ref().map(|_| Vec::with_capacity(count)),
            normals: Some(Vec::with_capacity(count)),
            triangles: Arc::default(),
            uvs: self.uvs.as_ref().map(|_| Vec::with_capacity(count)),
            texture: self.texture.clone(),
            emission_texture: self.emission_texture.clone(),
            morph: None,
        };
        let mut triangles = Vec::with_capacity(self.triangles.len());
        let mut normals = Vec::with_capacity(count);
        // The original vertex of each new one.
        let mut origin: Vec<usize> = Vec::with_capacity(count);
        let mut add = |out: &mut Mesh, normals: &mut Vec<DVec3>, v: usize, n: DVec3| {
            origin.push(v);
            out.positions.push(self.positions[v]);
            if let (Some(c), Some(src)) = (&mut out.colors, &self.colors) {
                c.push(src[v]);
            }
            if let (Some(c), Some(src)) = (&mut out.uvs, &self.uvs) {
                c.push(src[v]);
            }
            normals.push(n);
            out.positions.len() as u32 - 1
        };
        // Per vertex, the new vertex of the first normal it got; further normals of the same
        // vertex (along creases) in a map.
        let mut first = vec![u32::MAX; count];
        let mut more: rustc_hash::FxHashMap<(u32, [u64; 3]), u32> = Default::default();
        for (f, t) in self.triangles.iter().enumerate() {
            let mut corner = [0; 3];
            for (slot, &v) in corner.iter_mut().zip(t) {
                let vi = v as usize;
                let is_smooth = !smooth[vi].x.is_nan();
                if is_smooth && first[vi] != u32::MAX {
                    *slot = first[vi];
                    continue;
                }
                let n = if is_smooth {
                    smooth[vi]
                } else {
                    corner_normal(vi, face_normal[f].normalize_or_zero())
                };
                *slot = if first[vi] == u32::MAX {
                    first[vi] = add(&mut out, &mut normals, vi, n);
                    first[vi]
                } else if normals[first[vi] as usize].to_array().map(f64::to_bits)
                    == n.to_array().map(f64::to_bits)
                {
                    first[vi]
                } else {
                    let bits = n.to_array().map(f64::to_bits);
                    match more.get(&(v, bits)) {
                        Some(&id) => id,
                        None => {
                            let id = add(&mut out, &mut normals, vi, n);
                            more.insert((v, bits), id);
                            id
                        }
                    }
                };
            }
            triangles.push(corner);
        }
        out.triangles = Arc::new(triangles);
        out.normals = Some(normals);
        out.morph = self.morph.as_ref().map(|m| Arc::new(m.gathered(&origin)));
        out
    }

    /// Applies `f` to every position.
    pub fn transform_positions(&mut self, f: impl Fn(DVec3) -> DVec3) {
        for p in &mut self.positions {
            *p = f(*p);
        }
    }
}

/// True when the corners of `triangles`, read in order, first reach the vertices in the order
/// 0, 1, 2, … and reach all `count` of them: renumbering by first reach changes nothing. That is
/// the case exactly when every corner is at most one more than the largest corner before it
/// (the first at most 0) and the largest is `count − 1`; checked in parallel chunks against the
/// running maximum of the chunks before.
fn numbered_in_first_reach_order(triangles: &[[u32; 3]], count: usize) -> bool {
    let corners = triangles.as_flattened();
    let chunk = 4 * PARALLEL_CHUNK;
    let chunk_max: Vec<i64> = corners
        .par_chunks(chunk)
        .map(|c| c.iter().map(|&v| i64::from(v)).max().unwrap_or(-1))
        .collect();
    let mut before = Vec::with_capacity(chunk_max.len());
    let mut running = -1i64;
    for &m in &chunk_max {
        before.push(running);
        running = running.max(m);
    }
    running + 1 == count as i64
        && corners.par_chunks(chunk).zip(before).all(|(c, mut max)| {
            c.iter().all(|&v| {
                let v = i64::from(v);
                let ok = v <= max + 1;
                max = max.max(v);
                ok
            })
        })
}

fn is_degenerate(positions: &[DVec3], t: &[u32; 3]) -> bool {
    if t[0] == t[1] || t[1] == t[2] || t[0] == t[2] {
        return true;
    }
    let [a, b, c] = t.map(|i| positions[i as usize]);
    let (e0, e1, e2) = (b - a, c - b, a - c);
    let longest = e0
        .length_squared()
        .max(e1.length_squared())
        .max(e2.length_squared());
    let cross = e0.cross(-e2).length();
    longest == 0.0 || cross.is_nan() || cross <= 1e-24 * longest
}

/// Newell's polygon normal (not normalised); robust for non-planar and non-convex polygons.
pub fn newell_normal(points: &[DVec3]) -> DVec3 {
    let mut n = DVec3::ZERO;
    for (i, a) in points.iter().enumerate() {
        let b = points[(i + 1) % points.len()];
        n += DVec3::new(
            (a.y - b.y) * (a.z + b.z),
            (a.z - b.z) * (a.x + b.x),
            (a.x - b.x) * (a.y + b.y),
        );
    }
    n
}

/// Triangulates a simple polygon (corners in order, counter-clockwise around its normal) with a
/// constrained Delaunay triangulation in its best-fit plane. Returns triangles as indices into
/// `points`, wound like the polygon, or `None` when the polygon is degenerate or self-intersecting.
pub fn triangulate_polygon(points: &[DVec3]) -> Option<Vec<[usize; 3]>> {
    use spade::{ConstrainedDelaunayTriangulation, Point2, Triangulation};
    let n = points.len();
    if n < 3 {
        return None;
    }
    if n == 3 {
        return Some(vec![[0, 1, 2]]);
    }
    let normal = newell_normal(points);
    if !normal.is_finite() || normal.length_squared() == 0.0 {
        return None;
    }
    let w = normal.normalize();
    let u = w.any_orthonormal_vector();
    let v = w.cross(u);
    let flat: Vec<Point2<f64>> = points
        .iter()
        .map(|p| Point2::new(p.dot(u), p.dot(v)))
        .collect();
    let mut cdt = ConstrainedDelaunayTriangulation::<Point2<f64>>::new();
    let mut handles = Vec::with_capacity(n);
    // Map from spade's vertex index back to the polygon corner (first corner wins on duplicates).
    let mut corner_of = vec![usize::MAX; n];
    for (i, p) in flat.iter().enumerate() {
        let h = cdt.insert(*p).ok()?;
        if corner_of[h.index()] == usize::MAX {
            corner_of[h.index()] = i;
        }
        handles.push(h);
    }
    for i in 0..n {
        let (a, b) = (handles[i], handles[(i + 1) % n]);
        if a == b {
            continue;
        }
        if !cdt.can_add_constraint(a, b) {
            return None;
        }
        cdt.add_constraint(a, b);
    }
    // Inside or outside, for every face at once: crossing a constraint (a polygon edge) flips
    // it, crossing any other edge keeps it; faces on the convex hull start from the outside.
    // One pass over the faces, so a polygon of n corners costs O(n log n) (spade's insertion).
    let mut inside: Vec<Option<bool>> = vec![None; cdt.num_all_faces()];
    let mut stack = Vec::new();
    for e in cdt.directed_edges() {
        if e.face().is_outer() {
            if let Some(f) = e.rev().face().as_inner() {
                let here = e.is_constraint_edge();
                if inside[f.fix().index()].is_none() {
                    inside[f.fix().index()] = Some(here);
                    stack.push((f, here));
                }
            }
        }
    }
    while let Some((f, here)) = stack.pop() {
        for e in f.adjacent_edges() {
            if let Some(g) = e.rev().face().as_inner() {
                if inside[g.fix().index()].is_none() {
                    let there = here != e.is_constraint_edge();
                    inside[g.fix().index()] = Some(there);
                    stack.push((g, there));
                }
            }
        }
    }
    let mut out = Vec::new();
    for face in cdt.inner_faces() {
        if inside[face.fix().index()] == Some(true) {
            let vs = face.vertices();
            // Spade's faces are counter-clockwise in (u, v); u × v = w keeps the polygon winding.
            out.push(vs.map(|h| corner_of[h.fix().index()]));
        }
    }
    if out.is_empty() {
        None
    } else {
        Some(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn crease_split_gives_a_cube_flat_faces_and_keeps_a_sphere_welded() {
        use super::Builtin;
        let cube = Builtin::Cube.mesh(1).unwrap().with_crease_normals(45.0);
        assert_eq!(cube.positions.len(), 24);
        let n = cube.normals.as_ref().unwrap();
        for t in cube.triangles.iter() {
            let [a, b, c] = t.map(|i| cube.positions[i as usize]);
            let f = (b - a).cross(c - a).normalize();
            for &i in t {
                assert!((n[i as usize] - f).length() < 1e-12);
            }
        }
        let sphere = Builtin::Sphere.mesh(32).unwrap();
        let count = sphere.positions.len();
        assert_eq!(sphere.with_crease_normals(45.0).positions.len(), count);
    }

    /// The definition: number vertices as the corners first reach them, see whether that is
    /// the identity on all `count` vertices.
    fn first_reach_is_identity(triangles: &[[u32; 3]], count: usize) -> bool {
        let mut seen = vec![false; count];
        let mut next = 0;
        for &v in triangles.as_flattened() {
            if !seen[v as usize] {
                if v != next {
                    return false;
                }
                seen[v as usize] = true;
                next += 1;
            }
        }
        next as usize == count
    }

    #[test]
    fn first_reach_order_check_agrees_with_its_definition() {
        let sphere = Builtin::Sphere.mesh(256).unwrap();
        let n = sphere.positions.len();
        assert!(numbered_in_first_reach_order(&sphere.triangles, n));
        assert!(first_reach_is_identity(&sphere.triangles, n));
        // Many chunks: a strip in order, then each kind of disorder.
        let strip: Vec<[u32; 3]> = (0..100_000u32).map(|i| [i, i + 1, i + 2]).collect();
        let mut cases = vec![(strip.clone(), 100_002), (strip.clone(), 100_003)];
        let mut late = strip.clone();
        late[70_000] = [70_000, 70_003, 70_002]; // reaches 70 003 before 70 002
        cases.push((late, 100_002));
        let mut reversed = strip.clone();
        reversed[0] = [1, 0, 2];
        cases.push((reversed, 100_002));
        let mut repeat = strip;
        repeat[99_999] = [5, 6, 7]; // 100 001 never reached
        cases.push((repeat, 100_002));
        // Small pseudo-random meshes, most of them out of order.
        let mut x = 12345u64;
        for _ in 0..500 {
            let count = 1 + (x % 9) as usize;
            let tris: Vec<[u32; 3]> = (0..1 + x % 7)
                .map(|_| {
                    [0; 3].map(|_| {
                        x = x
                            .wrapping_mul(6364136223846793005)
                            .wrapping_add(1442695040888963407);
                        ((x >> 33) % count as u64) as u32
                    })
                })
                .collect();
            cases.push((tris, count));
        }
        let mut agreed_true = 0;
        for (tris, count) in &cases {
            let expected = first_reach_is_identity(tris, *count);
            assert_eq!(
                numbered_in_first_reach_order(tris, *count),
                expected,
                "{tris:?}"
            );
            agreed_true += usize::from(expected);
        }
        assert!(
            agreed_true > 10 && agreed_true < cases.len() - 10,
            "{agreed_true}"
        );
    }

    /// The corner-by-corner definition of [`Mesh::with_crease_normals`], without its
    /// per-vertex shortcut.
    fn crease_normals_by_corner(m: &Mesh, crease_deg: f64) -> Mesh {
        let cos_crease = crease_deg.to_radians().cos();
        let face: Vec<DVec3> = m
            .triangles
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|i| m.positions[i as usize]);
                (b - a).cross(c - a)
            })
            .collect();
        let mut faces_of = vec![Vec::new(); m.positions.len()];
        for (f, t) in m.triangles.iter().enumerate() {
            t.iter().for_each(|&v| faces_of[v as usize].push(f));
        }
        let mut out = Mesh {
            normals: Some(Vec::new()),
            ..Mesh::default()
        };
        let mut seen: std::collections::HashMap<(u32, [u64; 3]), u32> = Default::default();
        for (f, t) in m.triangles.iter().enumerate() {
            let own = face[f].normalize_or_zero();
            let corner = t.map(|v| {
                let mut n = DVec3::ZERO;
                for &g in &faces_of[v as usize] {
                    if face[g].normalize_or_zero().dot(own) >= cos_crease {
                        n += face[g];
                    }
                }
                let n = n.try_normalize().unwrap_or(own);
                *seen
                    .entry((v, n.to_array().map(f64::to_bits)))
                    .or_insert_with(|| {
                        out.positions.push(m.positions[v as usize]);
                        if let Some(c) = &m.colors {
                            out.colors.get_or_insert_with(Vec::new).push(c[v as usize]);
                        }
                        out.normals.as_mut().unwrap().push(n);
                        out.positions.len() as u32 - 1
                    })
            });
            Arc::make_mut(&mut out.triangles).push(corner);
        }
        out
    }

    #[test]
    fn crease_normals_equal_their_corner_by_corner_definition_bit_for_bit() {
        use super::Builtin;
        // A sphere whose vertices are pushed in and out, so that face angles straddle every
        // crease angle tried.
        let mut bumpy = Builtin::Sphere.mesh(24).unwrap();
        for (i, p) in bumpy.positions.iter_mut().enumerate() {
            *p *= 1.0 + 0.15 * ((i as f64 * 2.399).sin());
        }
        // Smooth everywhere, but numbered otherwise than the corners first reach the vertices.
        let mut reversed = Builtin::Sphere.mesh(40).unwrap();
        Arc::make_mut(&mut reversed.triangles).reverse();
        let mut unused = Builtin::Sphere.mesh(40).unwrap();
        unused.positions.insert(0, DVec3::splat(5.0));
        Arc::make_mut(&mut unused.triangles)
            .iter_mut()
            .flatten()
            .for_each(|v| *v += 1);
        unused.colors = Some(
            (0..unused.positions.len())
                .map(|i| DVec3::splat(i as f64))
                .collect(),
        );
        // A zero-area face on a smooth sphere: its corners keep their own (zero) normal.
        let mut flat = Builtin::Sphere.mesh(40).unwrap();
        let t = flat.triangles[300];
        Arc::make_mut(&mut flat.triangles).push([t[0], t[0], t[1]]);
        for (name, mesh) in [
            ("sphere", Builtin::Sphere.mesh(40).unwrap()),
            ("cube", Builtin::Cube.mesh(3).unwrap()),
            ("cylinder", Builtin::Cylinder.mesh(17).unwrap()),
            ("bumpy", bumpy),
            ("zero-area face", flat),
            ("sphere, faces reversed", reversed),
            ("sphere, an unused vertex, colours", unused),
        ] {
            for crease in [0.0, 1e-7, 5.0, 20.0, 45.0, 89.0, 90.0, 135.0, 180.0, 250.0] {
                let fast = mesh.clone().with_crease_normals(crease);
                let slow = crease_normals_by_corner(&mesh, crease);
                assert!(fast.triangles == slow.triangles, "{name} at {crease}°");
                assert!(fast.positions == slow.positions, "{name} at {crease}°");
                assert!(fast.colors == slow.colors, "{name} at {crease}°");
                let bits = |m: &Mesh| -> Vec<[u64; 3]> {
                    let n = m.normals.as_ref().unwrap();
                    n.iter().map(|n| n.to_array().map(f64::to_bits)).collect()
                };
                assert!(bits(&fast) == bits(&slow), "{name} at {crease}°");
            }
        }
    }

    #[test]
    fn non_convex_polygon_is_covered_exactly() {
        // An L shape: area 3 (unit squares), non-convex at (1, 1).
        let pts: Vec<DVec3> = [
            (0.0, 0.0),
            (2.0, 0.0),
            (2.0, 1.0),
            (1.0, 1.0),
            (1.0, 2.0),
            (0.0, 2.0),
        ]
        .iter()
        .map(|&(x, y)| DVec3::new(x, y, 0.0))
        .collect();
        let tris = triangulate_polygon(&pts).unwrap();
        assert_eq!(tris.len(), 4);
        let area: f64 = tris
            .iter()
            .map(|t| {
                let n = (pts[t[1]] - pts[t[0]]).cross(pts[t[2]] - pts[t[0]]);
                assert!(n.z > 0.0, "winding kept");
                n.z / 2.0
            })
            .sum();
        assert!((area - 3.0).abs() < 1e-12);
    }

    #[test]
    fn degenerate_triangles_are_dropped_and_counted() {
        let mut m = Mesh {
            positions: vec![DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::X * 2.0],
            colors: None,
            normals: None,
            triangles: vec![[0, 1, 2], [0, 1, 3], [0, 0, 2]].into(),
            ..Mesh::default()
        };
        let r = m.validate().unwrap();
        assert_eq!(r.dropped_degenerate, 2);
        assert_eq!(*m.triangles, vec![[0, 1, 2]]);
    }
}
