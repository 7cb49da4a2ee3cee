//! Unit tests of subdivision: affine mappings never split, the edge table, the bending bound
//! against exact errors, the Doppler criterion.

use super::decide::*;
use super::edges::*;
use super::tolerance::*;
use super::*;
use crate::camera::Camera;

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
        let mut number: std::collections::HashMap<([u64; 3], [u64; 3]), u32> = Default::default();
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
