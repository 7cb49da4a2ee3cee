//! Builtin primitives. Every builtin fits the cube [−1, 1]³ at scale 1: a sphere of radius 1, a
//! cube of side 2, a cylinder of radius 1 and height 2 along +Y, and a 2 × 2 plane in XZ facing
//! +Y. The closed ones (sphere, cube, cylinder) are watertight: vertices are welded, so every
//! edge belongs to exactly two triangles.

use super::Mesh;
use glam::{DVec2, DVec3};
use std::f64::consts::PI;
use std::sync::Arc;

/// The builtin shapes, named in scene files as `builtin:<name>`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Builtin {
    /// UV sphere, radius 1; `segments` around, `segments / 2` rings.
    Sphere,
    /// Cube of side 2; each face a `segments × segments` grid.
    Cube,
    /// Square of side 2 in the XZ plane facing +Y; a `segments × segments` grid.
    Plane,
    /// Closed cylinder, radius 1, height 2 along Y; `segments` around.
    Cylinder,
}

/// A builtin resolution out of range.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("builtin:{name} needs segments in {min}..={max}, got {got}")]
pub struct BuiltinError {
    /// The builtin's name.
    pub name: &'static str,
    /// Smallest allowed value.
    pub min: u32,
    /// Largest allowed value.
    pub max: u32,
    /// The value given.
    pub got: u32,
}

impl Builtin {
    /// All builtins with their scene-file names.
    pub const ALL: [(&'static str, Builtin); 4] = [
        ("sphere", Builtin::Sphere),
        ("cube", Builtin::Cube),
        ("plane", Builtin::Plane),
        ("cylinder", Builtin::Cylinder),
    ];

    /// Parses the part after `builtin:`.
    pub fn from_name(name: &str) -> Option<Builtin> {
        Self::ALL.iter().find(|(n, _)| *n == name).map(|(_, b)| *b)
    }

    /// The scene-file name.
    pub fn name(self) -> &'static str {
        Self::ALL.iter().find(|(_, b)| *b == self).unwrap().0
    }

    /// The resolution used when a scene does not give `segments`.
    pub fn default_segments(self) -> u32 {
        match self {
            Builtin::Sphere | Builtin::Cylinder => 32,
            Builtin::Cube | Builtin::Plane => 1,
        }
    }

    fn segment_range(self) -> (u32, u32) {
        match self {
            Builtin::Sphere | Builtin::Cylinder => (3, 4096),
            Builtin::Cube | Builtin::Plane => (1, 2048),
        }
    }

    /// Checks `segments` against the builtin's range without building anything.
    ///
    /// # Errors
    /// `segments` outside the range.
    pub fn mesh_check(self, segments: u32) -> Result<(), BuiltinError> {
        let (min, max) = self.segment_range();
        if (min..=max).contains(&segments) {
            Ok(())
        } else {
            Err(BuiltinError {
                name: self.name(),
                min,
                max,
                got: segments,
            })
        }
    }

    /// Builds the mesh.
    ///
    /// # Errors
    /// `segments` outside the builtin's range (3..=4096 around for sphere and cylinder,
    /// 1..=2048 per side for cube and plane).
    pub fn mesh(self, segments: u32) -> Result<Mesh, BuiltinError> {
        self.mesh_check(segments)?;
        let mut w = Welder::default();
        let n = segments as usize;
        match self {
            Builtin::Sphere => return Ok(sphere(n)),
            Builtin::Cube => cube(&mut w, n),
            Builtin::Plane => plane(&mut w, n),
            Builtin::Cylinder => cylinder(&mut w, n),
        }
        Ok(w.mesh)
    }
}

impl Builtin {
    /// Whether [`Builtin::textured_mesh`] can give this shape texture coordinates (all but the
    /// cylinder).
    pub fn has_uvs(self) -> bool {
        self != Builtin::Cylinder
    }

    /// The mesh with texture coordinates (glTF convention, [`super::Texture`]), for a texture
    /// over it:
    ///
    /// * sphere: the equirectangular map, u = φ/2π (φ the azimuth from +X towards −Z, the
    ///   sphere's own column order), v = θ/π (θ from the north pole +Y); the seam column is
    ///   doubled (u = 0 and u = 1) and each pole is one vertex per column, at the column's
    ///   middle;
    /// * plane: u = (x + 1)/2, v = (z + 1)/2 (the image seen from above, its top towards −Z);
    /// * cube: each face the whole image, u along the face's first axis and v against its
    ///   second (the axes after the face's own, cyclically), the faces' vertices apart.
    ///
    /// The same surface as [`Builtin::mesh`], with vertices doubled along the seams.
    ///
    /// # Errors
    /// `segments` out of range, as [`Builtin::mesh`].
    ///
    /// # Panics
    /// For the cylinder ([`Builtin::has_uvs`] is false); scene validation refuses a texture on
    /// one.
    pub fn textured_mesh(self, segments: u32) -> Result<Mesh, BuiltinError> {
        self.mesh_check(segments)?;
        let n = segments as usize;
        Ok(match self {
            Builtin::Sphere => textured_sphere(n),
            Builtin::Plane => {
                let mut m = self.mesh(segments)?;
                m.uvs = Some(
                    m.positions
                        .iter()
                        .map(|p| DVec2::new((p.x + 1.0) / 2.0, (p.z + 1.0) / 2.0))
                        .collect(),
                );
                m
            }
            Builtin::Cube => textured_cube(n),
            Builtin::Cylinder => panic!("builtin:cylinder has no texture coordinates"),
        })
    }
}

/// [`Builtin::textured_mesh`] of the sphere: grid points (ring i, column j ≤ S) with the seam
/// doubled, the poles one vertex per column.
fn textured_sphere(s: usize) -> Mesh {
    let rings = (s / 2).max(2);
    let point = |i: usize, j: usize| -> DVec3 {
        match i {
            0 => DVec3::Y,
            i if i == rings => -DVec3::Y,
            _ => {
                let theta = PI * i as f64 / rings as f64;
                let phi = 2.0 * PI * (j % s) as f64 / s as f64;
                DVec3::new(
                    theta.sin() * phi.cos(),
                    theta.cos(),
                    -theta.sin() * phi.sin(),
                )
            }
        }
    };
    let mut mesh = Mesh::default();
    let mut uvs = Vec::new();
    // Vertex of grid point (i, j) as corner of the quad in column `quad`.
    let row_start = |i: usize| -> usize {
        match i {
            0 => 0,
            i if i == rings => s + (rings - 1) * (s + 1),
            i => s + (i - 1) * (s + 1),
        }
    };
    for i in 0..=rings {
        let pole = i == 0 || i == rings;
        for j in 0..if pole { s } else { s + 1 } {
            let u = if pole {
                (j as f64 + 0.5) / s as f64
            } else {
                j as f64 / s as f64
            };
            mesh.positions.push(point(i, j) + DVec3::ZERO);
            uvs.push(DVec2::new(u, i as f64 / rings as f64));
        }
    }
    let id = |i: usize, j: usize, quad: usize| -> u32 {
        let pole = i == 0 || i == rings;
        (row_start(i) + if pole { quad } else { j }) as u32
    };
    for i in 0..rings {
        for j in 0..s {
            let corners = [(i, j), (i + 1, j), (i + 1, j + 1), (i, j + 1)];
            let q = corners.map(|(i, j)| point(i, j));
            let ids = corners.map(|(i, c)| id(i, c, j));
            let outward = (q[0] + q[1] + q[2] + q[3]) / 4.0;
            for t in [[0, 1, 2], [0, 2, 3]] {
                let v = t.map(|k| ids[k]);
                let p = t.map(|k| q[k]);
                if v[0] == v[1] || v[1] == v[2] || v[0] == v[2] {
                    continue;
                }
                let n = (p[1] - p[0]).cross(p[2] - p[0]);
                Arc::make_mut(&mut mesh.triangles).push(if n.dot(outward) >= 0.0 {
                    v
                } else {
                    [v[0], v[2], v[1]]
                });
            }
        }
    }
    mesh.uvs = Some(uvs);
    mesh
}

/// [`Builtin::textured_mesh`] of the cube: six faces, each welded on its own.
fn textured_cube(n: usize) -> Mesh {
    let mut mesh = Mesh::default();
    let mut uvs = Vec::new();
    for axis in 0..3 {
        for sign in [-1.0, 1.0] {
            let (u, v) = ((axis + 1) % 3, (axis + 2) % 3);
            let mut face = Welder::default();
            cube_face(&mut face, n, axis, sign);
            let offset = mesh.positions.len() as u32;
            uvs.extend(
                face.mesh
                    .positions
                    .iter()
                    .map(|p| DVec2::new((p[u] + 1.0) / 2.0, (1.0 - p[v]) / 2.0)),
            );
            mesh.positions.extend(face.mesh.positions);
            Arc::make_mut(&mut mesh.triangles)
                .extend(face.mesh.triangles.iter().map(|t| t.map(|k| k + offset)));
        }
    }
    mesh.uvs = Some(uvs);
    mesh
}

/// Collects triangles given by corner positions, welding bit-identical positions into one vertex
/// and orienting each triangle so its normal points along `outward(centroid)`.
#[derive(Default)]
struct Welder {
    mesh: Mesh,
    index: rustc_hash::FxHashMap<[u64; 3], u32>,
}

impl Welder {
    fn vertex(&mut self, p: DVec3) -> u32 {
        // +0.0 turns −0.0 into 0.0 so that both weld.
        let p = p + DVec3::ZERO;
        let key = p.to_array().map(f64::to_bits);
        let next = self.mesh.positions.len() as u32;
        *self.index.entry(key).or_insert_with(|| {
            self.mesh.positions.push(p);
            next
        })
    }

    fn triangle(&mut self, a: DVec3, b: DVec3, c: DVec3, outward: DVec3) {
        let ids = [self.vertex(a), self.vertex(b), self.vertex(c)];
        self.welded_triangle(ids, [a, b, c], outward);
    }

    /// A triangle of corners already welded to `ids`.
    fn welded_triangle(&mut self, ids: [u32; 3], [a, b, c]: [DVec3; 3], outward: DVec3) {
        if ids[0] == ids[1] || ids[1] == ids[2] || ids[0] == ids[2] {
            return;
        }
        let n = (b - a).cross(c - a);
        let triangles = Arc::make_mut(&mut self.mesh.triangles);
        if n.dot(outward) >= 0.0 {
            triangles.push(ids);
        } else {
            triangles.push([ids[0], ids[2], ids[1]]);
        }
    }

    /// Two triangles (q0, q1, q2) and (q0, q2, q3); each corner is welded once, in that order.
    fn quad(&mut self, q: [DVec3; 4], outward: DVec3) {
        let ids = q.map(|p| self.vertex(p));
        self.welded_quad(ids, q, outward);
    }

    /// [`Welder::quad`] of corners already welded to `ids`.
    fn welded_quad(&mut self, ids: [u32; 4], q: [DVec3; 4], outward: DVec3) {
        self.welded_triangle([ids[0], ids[1], ids[2]], [q[0], q[1], q[2]], outward);
        self.welded_triangle([ids[0], ids[2], ids[3]], [q[0], q[2], q[3]], outward);
    }
}

/// The UV sphere: the welding of its grid's quads (each split into (q0, q1, q2), (q0, q2, q3),
/// oriented outwards from the quad's centre), built row by row in parallel. Each grid point gets
/// its vertex the first time a quad reaches it, in quad order; the first and the last row are
/// one point each (the poles) and no two other grid points coincide, so the numbering is closed:
/// the north pole 0, ring r's column j 1 + (r − 1)·S + j, the south pole last
/// (`sphere_is_its_welded_quads` checks it against welding every corner by position).
fn sphere(segments: usize) -> Mesh {
    use rayon::prelude::*;
    let s = segments;
    let rings = (s / 2).max(2);
    // sin and cos of every ring's polar angle and every column's azimuth, once each.
    let theta: Vec<(f64, f64)> = (0..=rings)
        .map(|i| (PI * i as f64 / rings as f64).sin_cos())
        .collect();
    let phi: Vec<(f64, f64)> = (0..s)
        .map(|j| (2.0 * PI * j as f64 / s as f64).sin_cos())
        .collect();
    let point = |i: usize, j: usize| -> DVec3 {
        if i == 0 {
            return DVec3::Y;
        }
        if i == rings {
            return -DVec3::Y;
        }
        let ((sin_t, cos_t), (sin_p, cos_p)) = (theta[i], phi[j % s]);
        DVec3::new(sin_t * cos_p, cos_t, -sin_t * sin_p)
    };
    let south = (1 + (rings - 1) * s) as u32;
    let id = |i: usize, j: usize| -> u32 {
        match i {
            0 => 0,
            i if i == rings => south,
            i => (1 + (i - 1) * s + j % s) as u32,
        }
    };
    let mut positions = vec![DVec3::ZERO; south as usize + 1];
    positions[0] = DVec3::Y + DVec3::ZERO;
    positions[south as usize] = -DVec3::Y + DVec3::ZERO;
    positions[1..south as usize]
        .par_chunks_mut(s)
        .enumerate()
        .for_each(|(r, ring)| {
            for (j, p) in ring.iter_mut().enumerate() {
                // +0.0 turns −0.0 into 0.0, as the welder does.
                *p = point(r + 1, j) + DVec3::ZERO;
            }
        });
    // The pole rows keep one triangle of each quad (the other has two corners at the pole).
    let row_triangles = |i: usize| if i == 0 || i == rings - 1 { s } else { 2 * s };
    let mut starts = Vec::with_capacity(rings);
    let mut total = 0;
    for i in 0..rings {
        starts.push(total);
        total += row_triangles(i);
    }
    let mut triangles = vec![[0u32; 3]; total];
    let mut rows: Vec<&mut [[u32; 3]]> = Vec::with_capacity(rings);
    let mut rest = triangles.as_mut_slice();
    for i in 0..rings {
        let (row, tail) = rest.split_at_mut(row_triangles(i));
        rows.push(row);
        rest = tail;
    }
    rows.into_par_iter().enumerate().for_each(|(i, row)| {
        let mut out = row.iter_mut();
        for j in 0..s {
            let corners = [(i, j), (i + 1, j), (i + 1, j + 1), (i, j + 1)];
            let ids = corners.map(|(i, j)| id(i, j));
            // The grid points as built above (−0.0 made 0.0 there, which no sign test sees).
            let q = ids.map(|v| positions[v as usize]);
            let outward = (q[0] + q[1] + q[2] + q[3]) / 4.0;
            for (t, p) in [
                ([0, 1, 2], [q[0], q[1], q[2]]),
                ([0, 2, 3], [q[0], q[2], q[3]]),
            ] {
                let t = t.map(|k| ids[k]);
                if t[0] == t[1] || t[1] == t[2] || t[0] == t[2] {
                    continue;
                }
                let n = (p[1] - p[0]).cross(p[2] - p[0]);
                *out.next().expect("row size") = if n.dot(outward) >= 0.0 {
                    t
                } else {
                    [t[0], t[2], t[1]]
                };
            }
        }
        debug_assert!(out.next().is_none(), "row {i} filled");
    });
    Mesh {
        positions,
        triangles: Arc::new(triangles),
        ..Mesh::default()
    }
}

fn grid(n: usize, k: usize) -> f64 {
    -1.0 + 2.0 * k as f64 / n as f64
}

fn cube(w: &mut Welder, n: usize) {
    for axis in 0..3 {
        for sign in [-1.0, 1.0] {
            cube_face(w, n, axis, sign);
        }
    }
}

/// One face of the cube: fixed axis `axis` at `sign`, an `n × n` grid over the other two axes
/// (the ones after it, cyclically).
fn cube_face(w: &mut Welder, n: usize, axis: usize, sign: f64) {
    let (u, v) = ((axis + 1) % 3, (axis + 2) % 3);
    let mut outward = DVec3::ZERO;
    outward[axis] = sign;
    for i in 0..n {
        for j in 0..n {
            let corner = |di: usize, dj: usize| {
                let mut p = DVec3::ZERO;
                p[axis] = sign;
                p[u] = grid(n, i + di);
                p[v] = grid(n, j + dj);
                p
            };
            w.quad(
                [corner(0, 0), corner(1, 0), corner(1, 1), corner(0, 1)],
                outward,
            );
        }
    }
}

fn plane(w: &mut Welder, n: usize) {
    for i in 0..n {
        for j in 0..n {
            let corner = |di: usize, dj: usize| DVec3::new(grid(n, i + di), 0.0, grid(n, j + dj));
            w.quad(
                [corner(0, 0), corner(1, 0), corner(1, 1), corner(0, 1)],
                DVec3::Y,
            );
        }
    }
}

fn cylinder(w: &mut Welder, segments: usize) {
    let rim = |j: usize, y: f64| {
        let phi = 2.0 * PI * (j % segments) as f64 / segments as f64;
        DVec3::new(phi.cos(), y, -phi.sin())
    };
    for j in 0..segments {
        let q = [rim(j, -1.0), rim(j + 1, -1.0), rim(j + 1, 1.0), rim(j, 1.0)];
        let out = (q[0] + q[1]) * DVec3::new(1.0, 0.0, 1.0);
        w.quad(q, out);
        w.triangle(DVec3::Y, rim(j, 1.0), rim(j + 1, 1.0), DVec3::Y);
        w.triangle(-DVec3::Y, rim(j, -1.0), rim(j + 1, -1.0), -DVec3::Y);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::HashMap;

    fn edge_uses(m: &Mesh) -> HashMap<(u32, u32), (u32, u32)> {
        // (forward uses, backward uses) per undirected edge.
        let mut e: HashMap<(u32, u32), (u32, u32)> = HashMap::new();
        for t in m.triangles.iter() {
            for k in 0..3 {
                let (a, b) = (t[k], t[(k + 1) % 3]);
                let entry = e.entry((a.min(b), a.max(b))).or_default();
                if a < b {
                    entry.0 += 1
                } else {
                    entry.1 += 1
                }
            }
        }
        e
    }

    #[test]
    fn closed_builtins_are_watertight_and_consistently_wound() {
        for (b, s) in [
            (Builtin::Sphere, 3),
            (Builtin::Sphere, 32),
            (Builtin::Cube, 1),
            (Builtin::Cube, 5),
            (Builtin::Cylinder, 7),
        ] {
            let m = b.mesh(s).unwrap();
            for (edge, uses) in edge_uses(&m) {
                assert_eq!(uses, (1, 1), "{b:?}/{s}: edge {edge:?}");
            }
            // Euler characteristic of a sphere.
            let e = edge_uses(&m).len() as i64;
            assert_eq!(
                m.positions.len() as i64 - e + m.triangles.len() as i64,
                2,
                "{b:?}"
            );
        }
    }

    /// The sphere's quads with every corner welded through the hash map: what
    /// [`Builtin::mesh`] must equal.
    fn sphere_by_welding(segments: usize) -> Mesh {
        let rings = (segments / 2).max(2);
        let point = |i: usize, j: usize| -> DVec3 {
            let theta = PI * i as f64 / rings as f64;
            let phi = 2.0 * PI * (j % segments) as f64 / segments as f64;
            match i {
                0 => DVec3::Y,
                i if i == rings => -DVec3::Y,
                _ => DVec3::new(
                    theta.sin() * phi.cos(),
                    theta.cos(),
                    -theta.sin() * phi.sin(),
                ),
            }
        };
        let mut w = Welder::default();
        for i in 0..rings {
            for j in 0..segments {
                let q = [(i, j), (i + 1, j), (i + 1, j + 1), (i, j + 1)].map(|(i, j)| point(i, j));
                w.quad(q, (q[0] + q[1] + q[2] + q[3]) / 4.0);
            }
        }
        w.mesh
    }

    #[test]
    fn sphere_is_its_welded_quads() {
        for s in [3, 4, 5, 32, 101, 256] {
            let built = Builtin::Sphere.mesh(s).unwrap();
            let welded = sphere_by_welding(s as usize);
            assert_eq!(built.triangles, welded.triangles, "segments {s}");
            let bits = |m: &Mesh| -> Vec<[u64; 3]> {
                m.positions
                    .iter()
                    .map(|p| p.to_array().map(f64::to_bits))
                    .collect()
            };
            assert_eq!(bits(&built), bits(&welded), "segments {s}");
        }
    }

    /// The textured builtins are the untextured surfaces: the same triangles once vertices that
    /// share a position are merged, texture coordinates in [0, 1], and each triangle's
    /// coordinates a map of its own corners (no triangle wraps round the seam).
    #[test]
    fn textured_builtins_cover_the_same_surface() {
        for (b, s) in [
            (Builtin::Sphere, 3),
            (Builtin::Sphere, 16),
            (Builtin::Plane, 3),
            (Builtin::Cube, 2),
        ] {
            let plain = b.mesh(s).unwrap();
            let textured = b.textured_mesh(s).unwrap();
            let uvs = textured.uvs.as_ref().unwrap();
            assert_eq!(uvs.len(), textured.positions.len());
            assert!(uvs
                .iter()
                .all(|uv| (0.0..=1.0).contains(&uv.x) && (0.0..=1.0).contains(&uv.y)));
            let key = |p: DVec3| (p + DVec3::ZERO).to_array().map(f64::to_bits);
            let index: HashMap<[u64; 3], u32> = plain
                .positions
                .iter()
                .enumerate()
                .map(|(i, p)| (key(*p), i as u32))
                .collect();
            let merged: Vec<[u32; 3]> = textured
                .triangles
                .iter()
                .map(|t| t.map(|v| index[&key(textured.positions[v as usize])]))
                .collect();
            assert_eq!(merged, *plain.triangles, "{b:?}/{s}");
            for t in textured.triangles.iter() {
                let [a, c, d] = t.map(|v| uvs[v as usize]);
                // A triangle's texture span stays within one grid cell (wrapping would span ~1).
                let span = (a - c).abs().max(a - d).max((c - d).abs());
                assert!(
                    span.x.abs() <= 1.0 / (s as f64 / 2.0).max(1.0) + 1e-12,
                    "{b:?}/{s}: {t:?}"
                );
            }
        }
        // On the sphere, u follows the azimuth and v the polar angle.
        let m = Builtin::Sphere.textured_mesh(16).unwrap();
        for (p, uv) in m.positions.iter().zip(m.uvs.as_ref().unwrap()) {
            assert!((uv.y - p.y.clamp(-1.0, 1.0).acos() / PI).abs() < 1e-12);
            if p.y.abs() < 1.0 - 1e-9 {
                let phi = (-p.z).atan2(p.x).rem_euclid(2.0 * PI);
                let u = phi / (2.0 * PI);
                assert!(
                    (uv.x - u).abs() < 1e-12 || (uv.x - 1.0).abs() < 1e-12 && u < 1e-12,
                    "{p} {uv}"
                );
            }
        }
    }

    #[test]
    fn plane_faces_up() {
        let m = Builtin::Plane.mesh(3).unwrap();
        assert_eq!(m.triangles.len(), 18);
        for t in m.triangles.iter() {
            let [a, b, c] = t.map(|i| m.positions[i as usize]);
            assert!((b - a).cross(c - a).y > 0.0);
        }
    }
}
