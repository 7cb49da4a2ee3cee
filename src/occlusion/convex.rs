//! Which meshes lie on or below the plane of every facet, so that a ray leaving one of their
//! facets outward never meets them again ([`super::Body::leaves`]): a closed, connected mesh
//! convex at every edge bounds a convex body (Tietze–Nakajima: a compact connected locally
//! convex surface bounds a convex set), and the facets a shadow ray starts from.

use glam::DVec3;

/// Whether a triangle mesh bounds a convex body: closed (every edge used once in each
/// direction, so the triangles face one way; corners at the same place are one, as a mesh
/// split along texture seams or hard edges has them), connected, and convex at every edge (each
/// triangle's far corner of its neighbour across an edge on or below its plane, within
/// rounding). A compact connected surface that is locally convex bounds a convex body
/// (Tietze–Nakajima); at a vertex, the triangles round it must also turn less than a full turn
/// (their angles there sum to at most 2π). An inward-facing, open, split or dented mesh is not.
pub fn is_convex(positions: &[DVec3], triangles: &[[u32; 3]]) -> bool {
    if triangles.is_empty() {
        return false;
    }
    let extent = positions.iter().map(|p| p.length()).fold(0.0, f64::max);
    // Corners welded by place: each vertex's first vertex at the same point.
    let mut first: rustc_hash::FxHashMap<[u64; 3], u32> = rustc_hash::FxHashMap::default();
    let weld: Vec<u32> = positions
        .iter()
        .enumerate()
        .map(|(i, p)| {
            let key = p.to_array().map(|x| (x + 0.0).to_bits());
            *first.entry(key).or_insert(i as u32)
        })
        .collect();
    let triangles: Vec<[u32; 3]> = triangles
        .iter()
        .map(|t| t.map(|v| weld[v as usize]))
        .filter(|t| t[0] != t[1] && t[1] != t[2] && t[0] != t[2])
        .collect();
    if triangles.is_empty() {
        return false;
    }
    // Directed edges (a, b) as a·2³² + b with their triangle, sorted: each once, its reverse
    // found by binary search.
    let key = |a: u32, b: u32| (u64::from(a) << 32) | u64::from(b);
    let mut edges: Vec<(u64, u32)> = triangles
        .iter()
        .enumerate()
        .flat_map(|(i, t)| (0..3).map(move |k| (key(t[k], t[(k + 1) % 3]), i as u32)))
        .collect();
    edges.sort_unstable();
    if edges.windows(2).any(|w| w[0].0 == w[1].0) {
        return false;
    }
    let across = |a: u32, b: u32| -> Option<u32> {
        edges
            .binary_search_by_key(&key(b, a), |e| e.0)
            .ok()
            .map(|i| edges[i].1)
    };
    let mut root: Vec<u32> = (0..triangles.len() as u32).collect();
    fn find(root: &mut [u32], mut i: u32) -> u32 {
        while root[i as usize] != i {
            root[i as usize] = root[root[i as usize] as usize];
            i = root[i as usize];
        }
        i
    }
    let mut angles = vec![0.0f64; positions.len()];
    for (i, t) in triangles.iter().enumerate() {
        let p = t.map(|v| positions[v as usize]);
        let n = (p[1] - p[0]).cross(p[2] - p[0]);
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            let Some(j) = across(a, b) else {
                return false;
            };
            let other = triangles[j as usize];
            let far = other.into_iter().find(|v| *v != a && *v != b).unwrap_or(a);
            if n.dot(positions[far as usize] - p[0]) > 1e-9 * n.length() * extent {
                return false;
            }
            let (ri, rj) = (find(&mut root, i as u32), find(&mut root, j));
            root[ri as usize] = rj;
            let (u, w) = (p[(k + 1) % 3] - p[k], p[(k + 2) % 3] - p[k]);
            angles[t[k] as usize] += u.angle_between(w);
        }
    }
    let one = find(&mut root, 0);
    (0..triangles.len() as u32).all(|i| find(&mut root, i) == one)
        && angles
            .iter()
            .all(|a| !a.is_finite() || *a <= std::f64::consts::TAU * (1.0 + 1e-9))
}

/// The unit outward normal of triangle `t` of `positions` and a point of its plane (its first
/// corner), for [`super::Body::leaves`]; `None` for a degenerate triangle.
pub fn facet_of(positions: &[DVec3], t: [u32; 3]) -> Option<(DVec3, DVec3)> {
    let p = t.map(|v| positions[v as usize]);
    (p[1] - p[0])
        .cross(p[2] - p[0])
        .try_normalize()
        .map(|n| (n, p[0]))
}

/// Per vertex, the facet ([`facet_of`]) of the triangle round it whose normal is nearest the
/// vertex's unit `normal`: the plane a shadow ray from the vertex is most likely to leave.
pub fn vertex_facets(
    positions: &[DVec3],
    triangles: &[[u32; 3]],
    normals: &[DVec3],
) -> Vec<Option<(DVec3, DVec3)>> {
    let mut best: Vec<Option<(f64, DVec3)>> = vec![None; positions.len()];
    for t in triangles {
        let Some((n, _)) = facet_of(positions, *t) else {
            continue;
        };
        for &v in t {
            let cos = normals.get(v as usize).map_or(0.0, |m| m.dot(n));
            if best[v as usize].is_none_or(|(c, _)| cos > c) {
                best[v as usize] = Some((cos, n));
            }
        }
    }
    best.iter()
        .zip(positions)
        .map(|(b, p)| b.map(|(_, n)| (n, *p)))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::Builtin;

    fn builtin(shape: Builtin, segments: u32) -> crate::mesh::Mesh {
        // With texture coordinates where the builtin has them: split along the seam.
        if shape.has_uvs() {
            shape.textured_mesh(segments).unwrap()
        } else {
            shape.mesh(segments).unwrap()
        }
    }

    #[test]
    fn convex_meshes_are_told_from_the_others() {
        for (shape, segments) in [
            (Builtin::Sphere, 8),
            (Builtin::Sphere, 64),
            (Builtin::Cube, 1),
            (Builtin::Cube, 4),
            (Builtin::Cylinder, 24),
        ] {
            // What the builtins are taken to be without a test (`BodyInput::convex`), with and
            // without their texture seams.
            for m in [builtin(shape, segments), shape.mesh(segments).unwrap()] {
                assert!(
                    is_convex(&m.positions, &m.triangles),
                    "{shape:?} {segments}"
                );
            }
        }
        let cube = builtin(Builtin::Cube, 2);
        // Facing inwards: the same surface, its triangles the other way round.
        let inward: Vec<[u32; 3]> = cube.triangles.iter().map(|t| [t[0], t[2], t[1]]).collect();
        assert!(!is_convex(&cube.positions, &inward));
        // A dent: the centre of the +x face pushed inwards.
        let mut dented = cube.positions.clone();
        let centre = dented
            .iter()
            .position(|p| (*p - DVec3::X).length() < 1e-12)
            .expect("a vertex at the centre of +x");
        dented.iter_mut().for_each(|p| {
            if (*p - DVec3::X).length() < 1e-12 {
                *p = DVec3::new(0.5, 0.0, 0.0);
            }
        });
        assert!(dented[centre].x < 1.0);
        assert!(!is_convex(&dented, &cube.triangles));
        // Two cubes side by side in one mesh: each convex, together not.
        let n = cube.positions.len() as u32;
        let mut two = cube.positions.clone();
        two.extend(
            cube.positions
                .iter()
                .map(|p| *p + DVec3::new(3.0, 0.0, 0.0)),
        );
        let mut tris = cube.triangles.to_vec();
        tris.extend(cube.triangles.iter().map(|t| t.map(|v| v + n)));
        assert!(!is_convex(&two, &tris));
        // Open: a plane, or the cube with a triangle missing.
        let plane = builtin(Builtin::Plane, 2);
        assert!(!is_convex(&plane.positions, &plane.triangles));
        assert!(!is_convex(&cube.positions, &cube.triangles[1..]));
    }

    #[test]
    fn every_builtin_lies_on_or_below_each_of_its_facets_planes() {
        // What `BodyInput::convex` takes for granted for the builtins, point by point against
        // every facet (brute force, independent of `is_convex`).
        for (_, shape) in Builtin::ALL {
            for segments in [1, 3, 8, 24] {
                let Ok(m) = shape.mesh(segments) else {
                    continue;
                };
                let extent = m.positions.iter().map(|p| p.length()).fold(0.0, f64::max);
                for t in m.triangles.iter() {
                    let Some((n, point)) = facet_of(&m.positions, *t) else {
                        continue;
                    };
                    for p in m.positions.iter() {
                        assert!(
                            n.dot(*p - point) <= 1e-12 * extent,
                            "{shape:?} {segments}: a vertex above a facet's plane"
                        );
                    }
                }
            }
        }
    }
}
