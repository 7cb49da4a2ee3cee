//! Adaptive subdivision: closed meshes stay closed, the tolerance holds (checked with an
//! independent mapping and projection), convergence, efficiency against uniform refinement,
//! degenerate inputs.

use crate::common::*;
use glam::{DQuat, DVec2, DVec3};
use relexport::camera::Camera;
use relexport::kinematics::{Beta, Boost, Event};
use relexport::lightcone::retarded_offset_rest_frame;
use relexport::mesh::{Builtin, Mesh};
use relexport::subdivision::{
    build, decide, Decisions, InteriorCheck, MeshEdges, RestMesh, SubdivisionOptions, Tolerance,
};
use relexport::Plan;
use std::collections::HashMap;

/// Every edge, welded by exact position, is used by exactly two triangles.
fn assert_closed(positions: &[DVec3], triangles: &[[u32; 3]], what: &str) {
    let key = |i: u32| positions[i as usize].to_array().map(f64::to_bits);
    let mut uses: HashMap<([u64; 3], [u64; 3]), i32> = HashMap::new();
    for t in triangles {
        for k in 0..3 {
            let (a, b) = (key(t[k]), key(t[(k + 1) % 3]));
            if a == b {
                continue;
            }
            *uses.entry(if a < b { (a, b) } else { (b, a) }).or_default() += 1;
        }
    }
    let open: Vec<_> = uses.iter().filter(|(_, n)| **n != 2).collect();
    assert!(
        open.is_empty(),
        "{what}: {} edges not shared by two triangles",
        open.len()
    );
}

fn passing_scene(mesh: &str, extra: &str) -> String {
    format!(
        "[time]\nstart = 0.0\nend = 12.0\nframes = 4\n[observer]\nfov_deg = 90.0\nresolution = [640, 360]\n{extra}\n\
         [[object]]\nname = \"o\"\nmesh = \"{mesh}\"\nsegments = 8\nscale = 2.0\nposition = [-9.0, 0.5, -4.0]\nvelocity = [0.9, 0.0, 0.0]\n"
    )
}

#[test]
fn closed_meshes_stay_closed_in_every_frame() {
    let cases = [
        ("sphere", Builtin::Sphere.mesh(8).unwrap()),
        (
            "cube (crease-split)",
            Builtin::Cube.mesh(1).unwrap().with_crease_normals(45.0),
        ),
    ];
    for (name, mesh) in cases {
        for topology in ["adaptive", "fixed"] {
            let text = passing_scene(
                "builtin:cube",
                &format!("[accuracy]\ntopology = \"{topology}\""),
            );
            let p = plan_with(&text, vec![mesh.clone()]);
            let mut refined = 0;
            for k in 0..4 {
                let f = p.frame(k);
                let o = &f.objects[0];
                assert_closed(
                    &o.positions,
                    o.triangles(&p.objects[0]),
                    &format!("{name} {topology} frame {k}"),
                );
                assert!(o.positions.iter().all(|x| x.is_finite()));
                refined += f.subdivision.added_vertices;
            }
            assert!(refined > 0, "{name}: the passing object was refined");
        }
    }
    // An imported OBJ with non-convex faces, through the loader (crease normals applied).
    let dir = scratch("closed-obj");
    std::fs::copy(
        repo().join("examples/meshes/ship.obj"),
        dir.join("ship.obj"),
    )
    .unwrap();
    let scene = dir.join("s.toml");
    std::fs::write(
        &scene,
        passing_scene("ship.obj", "").replace("segments = 8\n", ""),
    )
    .unwrap();
    let loaded = relexport_exporters::export::load_scene(&scene).unwrap();
    for k in 0..4 {
        let f = loaded.plan.frame(k);
        let o = &f.objects[0];
        assert_closed(
            &o.positions,
            o.triangles(&loaded.plan.objects[0]),
            &format!("ship frame {k}"),
        );
    }
}

/// The tests' own pinhole projection (the README's formula); `None` unless the point lands in
/// the image (the tolerance is checked where the picture is).
fn project(camera: &Camera, p: DVec3) -> Option<DVec2> {
    let v = camera.rotation.inverse() * p;
    let w = -v.z;
    if w <= camera.near {
        return None;
    }
    let f = 1.0 / (camera.fov_y / 2.0).tan();
    let a = f64::from(camera.width) / f64::from(camera.height);
    let q = DVec2::new(
        f64::from(camera.width) / 2.0 * (1.0 + f * v.x / (a * w)),
        f64::from(camera.height) / 2.0 * (1.0 - f * v.y / w),
    );
    (q.x >= 0.0 && q.x <= f64::from(camera.width) && q.y >= 0.0 && q.y <= f64::from(camera.height))
        .then_some(q)
}

fn segment_distance(p: DVec2, a: DVec2, b: DVec2) -> f64 {
    let ab = b - a;
    let t = ((p - a).dot(ab) / ab.length_squared().max(1e-300)).clamp(0.0, 1.0);
    p.distance(a + ab * t)
}

/// The apparent mapping by the rest-frame route (observer at rest at the origin, observation at
/// t = 0), independent of the pipeline's closed form.
fn independent_map(position: DVec3, velocity: DVec3) -> impl Fn(DVec3) -> DVec3 {
    let boost = Boost::new(Beta::new(velocity).unwrap());
    move |r| {
        let e = retarded_offset_rest_frame(
            Event::new(0.0, DVec3::ZERO),
            Event::new(0.0, position),
            boost,
            r,
        );
        e.x
    }
}

/// Largest deviation (pixels) of any output edge's true midpoint image from its rendered chord.
fn max_edge_error(
    rest: &[DVec3],
    tris: &[[u32; 3]],
    new: &[relexport::subdivision::NewVertex],
    map: &dyn Fn(DVec3) -> DVec3,
    camera: &Camera,
) -> f64 {
    let mut all_rest: Vec<DVec3> = rest.to_vec();
    for v in new {
        all_rest.push(
            (0..3)
                .map(|k| rest[v.corners[k] as usize] * v.weights[k])
                .sum(),
        );
    }
    let seen: Vec<DVec3> = all_rest.iter().map(|r| map(*r)).collect();
    let mut worst: f64 = 0.0;
    for t in tris {
        for k in 0..3 {
            let (i, j) = (t[k] as usize, t[(k + 1) % 3] as usize);
            let truth = map(0.5 * (all_rest[i] + all_rest[j]));
            if let (Some(a), Some(b), Some(m)) = (
                project(camera, seen[i]),
                project(camera, seen[j]),
                project(camera, truth),
            ) {
                worst = worst.max(segment_distance(m, a, b));
            }
        }
    }
    worst
}

fn camera() -> Camera {
    Camera {
        rotation: DQuat::IDENTITY,
        fov_y: 90f64.to_radians(),
        width: 640,
        height: 360,
        near: 1e-3,
    }
}

/// Refines and measures: the refined mesh and its largest edge error (pixels).
fn refine_measured(
    mesh: &Mesh,
    map: &(dyn Fn(DVec3) -> DVec3 + Sync),
    tol_px: f64,
) -> (relexport::subdivision::Refined, f64) {
    let (refined, _) = refine(mesh, map, tol_px);
    let err = max_edge_error(
        &mesh.positions,
        &refined.triangles,
        &refined.vertices,
        map,
        &camera(),
    );
    (refined, err)
}

fn refine(
    mesh: &Mesh,
    map: &(dyn Fn(DVec3) -> DVec3 + Sync),
    tol_px: f64,
) -> (relexport::subdivision::Refined, Decisions) {
    let seen: Vec<DVec3> = mesh.positions.iter().map(|p| map(*p)).collect();
    let edges = MeshEdges::new(&mesh.positions, &mesh.triangles);
    let rest = RestMesh {
        positions: &mesh.positions,
        triangles: &mesh.triangles,
        edges: &edges,
    };
    let options = SubdivisionOptions {
        tolerance: Tolerance::Pixels {
            px: tol_px,
            camera: camera(),
        },
        max_depth: 16,
        max_triangles: 10_000_000,
        doppler: None,
    };
    let d = decide(rest, &seen, None, &map, &options, &mut 5_000_000).unwrap();
    let check = InteriorCheck {
        map: &map,
        tolerance: options.tolerance,
        rounds: 8,
    };
    (build(rest, &d, Some(&check)), d)
}

#[test]
fn tolerance_holds_on_every_output_edge() {
    // A cube and a sphere passing close at 0.9c, and a floor the observer flies over.
    let cases: Vec<(Mesh, DVec3, DVec3)> = vec![
        // Each is seen near the middle of the image: its light left when it was there.
        (
            scaled(Builtin::Cube.mesh(1).unwrap(), 2.0),
            DVec3::new(3.6, 0.0, -4.0),
            DVec3::new(0.9, 0.0, 0.0),
        ),
        (
            scaled(Builtin::Sphere.mesh(12).unwrap(), 2.0),
            DVec3::new(2.4, 0.5, -4.0),
            DVec3::new(0.6, 0.0, 0.0),
        ),
        (
            scaled(Builtin::Plane.mesh(2).unwrap(), 6.0),
            DVec3::new(6.3, -1.5, -7.0),
            DVec3::new(0.9, 0.0, 0.0),
        ),
    ];
    let mut added = 0;
    for (mesh, position, velocity) in cases {
        let map = independent_map(position, velocity);
        // Unrefined, the images are out of tolerance: the test has something to check.
        let unrefined = max_edge_error(&mesh.positions, &mesh.triangles, &[], &map, &camera());
        assert!(unrefined > 0.5, "{unrefined}");
        for tol in [2.0, 0.5] {
            let (refined, err) = refine_measured(&mesh, &map, tol);
            added += refined.vertices.len();
            assert!(
                err <= tol * 1.0001,
                "max error {err} px > tolerance {tol} px"
            );
        }
    }
    assert!(added > 100);
}

fn scaled(mut m: Mesh, s: f64) -> Mesh {
    m.transform_positions(|p| p * s);
    m
}

#[test]
fn convergence_follows_the_chord_error_law() {
    // For a smooth mapping the chord error of a segment of length h is ∝ κh², so halving the
    // tolerance shrinks segments by √2: about √2 more points per curve and about 2× more
    // triangles over a surface; the measured error stays under the tolerance and shrinks with it.
    let mesh = scaled(Builtin::Plane.mesh(1).unwrap(), 20.0);
    let map = independent_map(DVec3::new(0.0, -1.5, -12.0), DVec3::new(0.0, 0.0, 0.9));
    let mut sweep = Vec::new();
    for tol in [4.0, 2.0, 1.0, 0.5, 0.25] {
        let (refined, err) = refine_measured(&mesh, &map, tol);

        assert!(err <= tol * 1.0001);
        sweep.push((refined.triangles.len() as f64, err));
        println!(
            "tolerance {tol} px: {} triangles, max error {err:.4} px",
            refined.triangles.len()
        );
    }
    for w in sweep.windows(2) {
        assert!(w[1].0 >= w[0].0 && w[1].1 <= w[0].1, "monotone: {w:?}");
    }
    // Over a 16× smaller tolerance: error about 16× smaller, triangles about 16× more (2-D).
    let (first, last) = (sweep[0], sweep[sweep.len() - 1]);
    let (error_ratio, growth) = (first.1 / last.1, last.0 / first.0);
    assert!(
        (4.0..=64.0).contains(&error_ratio),
        "error ratio {error_ratio}"
    );
    assert!((4.0..=64.0).contains(&growth), "triangle growth {growth}");
}

#[test]
fn static_scene_is_never_subdivided() {
    let text = "[time]\nframes = 2\nend = 1.0\n[accuracy]\ntolerance_px = 0.01\n\
                [[object]]\nname = \"big\"\nmesh = \"builtin:plane\"\nscale = 100.0\nposition = [0.0, -2.0, -10.0]\n\
                [[object]]\nname = \"ball\"\nmesh = \"builtin:sphere\"\nposition = [0.0, 0.0, -5.0]\n";
    let p = plan(text);
    for k in 0..2 {
        assert_eq!(p.frame(k).subdivision.added_vertices, 0);
    }
}

/// Uniform refinement: every edge in m equal parts, every face a barycentric grid.
fn uniform(edges: &MeshEdges, m: usize) -> Decisions {
    Decisions::from_fn(
        edges,
        |_| (1..m).map(|i| i as f64 / m as f64).collect(),
        |_| {
            let mut interior = Vec::new();
            for i in 1..m {
                for j in 1..m - i {
                    let (u, v) = (i as f64 / m as f64, j as f64 / m as f64);
                    interior.push([1.0 - u - v, u, v]);
                }
            }
            interior
        },
    )
}

#[test]
fn adaptive_needs_far_fewer_triangles_than_uniform_at_the_same_error() {
    // A Terrell cube and a board tile passing close (the independent mapping) ...
    let cases: Vec<(&str, Mesh, DVec3, DVec3)> = vec![
        (
            "Terrell cube",
            scaled(Builtin::Cube.mesh(1).unwrap(), 2.0),
            DVec3::new(3.0, 0.0, -5.0),
            DVec3::new(0.6, 0.0, 0.0),
        ),
        (
            "board",
            scaled(Builtin::Plane.mesh(6).unwrap(), 6.0),
            DVec3::new(6.3, -1.5, -7.0),
            DVec3::new(0.9, 0.0, 0.0),
        ),
    ];
    for (name, mesh, position, velocity) in cases {
        let map = independent_map(position, velocity);
        let edges = MeshEdges::new(&mesh.positions, &mesh.triangles);
        let rest = RestMesh {
            positions: &mesh.positions,
            triangles: &mesh.triangles,
            edges: &edges,
        };
        let (adaptive, _) = refine(&mesh, &map, 0.5);
        let err = max_edge_error(
            &mesh.positions,
            &adaptive.triangles,
            &adaptive.vertices,
            &map,
            &camera(),
        );
        let mut m = 1;
        let uniform_tris = loop {
            let r = build::<fn(DVec3) -> DVec3>(rest, &uniform(&edges, m), None);
            let e = max_edge_error(&mesh.positions, &r.triangles, &r.vertices, &map, &camera());
            if e <= err || m >= 256 {
                break r.triangles.len();
            }
            m *= 2;
        };
        let factor = uniform_tris as f64 / adaptive.triangles.len() as f64;
        println!("{name}: adaptive {} triangles, uniform {uniform_tris} at max error {err:.3} px: {factor:.1}× fewer", adaptive.triangles.len());
        assert!(
            factor >= 4.0,
            "{name}: only {factor:.1}× fewer triangles than uniform"
        );
    }
    // ... and whole frames of Betts' city and board plates, every object through the pipeline's
    // own mapping: adaptive at the scene's tolerance against one uniform level for all objects.
    for (scene, k) in [("plate4_city.toml", 80), ("plate6_board.toml", 60)] {
        let loaded =
            relexport_exporters::export::load_scene(&repo().join("examples").join(scene)).unwrap();
        let plan = &loaded.plan;
        let camera = Camera::from_observer(&plan.scene.observer);
        let tau = plan.scene.time.observer_time(k);
        let options = plan.subdivision_options().unwrap();
        let moving: Vec<_> = plan
            .objects
            .iter()
            .filter(|o| !o.stages.static_relative)
            .collect();
        let maps: Vec<_> = moving.iter().map(|o| plan.mapper(o, tau)).collect();
        let mut adaptive_tris = 0;
        let mut err: f64 = 0.0;
        for (o, map) in moving.iter().zip(&maps) {
            let seen: Vec<DVec3> = o.rest_positions().iter().map(|r| map(*r)).collect();
            let d = decide(o.rest_mesh(), &seen, None, map, &options, &mut 10_000_000).unwrap();
            let check = InteriorCheck {
                map,
                tolerance: options.tolerance,
                rounds: 6,
            };
            let r = build(o.rest_mesh(), &d, Some(&check));
            adaptive_tris += r.triangles.len();
            err = err.max(max_edge_error(
                o.rest_positions(),
                &r.triangles,
                &r.vertices,
                map,
                &camera,
            ));
        }
        let mut m = 1;
        let (uniform_tris, reached) = loop {
            let mut tris = 0;
            let mut e: f64 = 0.0;
            for (o, map) in moving.iter().zip(&maps) {
                let r = build::<fn(DVec3) -> DVec3>(
                    o.rest_mesh(),
                    &uniform(o.rest_mesh().edges, m),
                    None,
                );
                tris += r.triangles.len();
                e = e.max(max_edge_error(
                    o.rest_positions(),
                    &r.triangles,
                    &r.vertices,
                    map,
                    &camera,
                ));
            }
            if e <= err || m >= 32 {
                break (tris, e <= err);
            }
            m *= 2;
        };
        let factor = uniform_tris as f64 / adaptive_tris as f64;
        println!(
            "{scene} frame {k}: adaptive {adaptive_tris} triangles at max error {err:.3} px; uniform {}{uniform_tris}: {}{factor:.1}× fewer",
            if reached { "" } else { "(not yet as accurate at 32 segments per edge) " },
            if reached { "" } else { "at least " }
        );
        if m == 1 {
            // The unrefined mesh is already within tolerance: nothing to compare.
            assert_eq!(
                adaptive_tris, uniform_tris,
                "{scene}: refined although nothing needed it"
            );
        } else {
            assert!(
                factor >= 5.0,
                "{scene}: only {factor:.1}× fewer triangles than uniform"
            );
        }
    }
}

#[test]
fn degenerate_inputs_give_finite_output_in_bounded_time() {
    let started = std::time::Instant::now();
    // A sliver, a triangle spanning 170° of sky around the observer, and a vertex at the observer.
    let a = 85f64.to_radians();
    let mesh = Mesh {
        positions: vec![
            DVec3::new(-1.0, 0.0, -5.0),
            DVec3::new(1.0, 0.0, -5.0),
            DVec3::new(0.0, 1e-7, -5.0),
            DVec3::new(-a.sin() * 10.0, 0.0, -a.cos() * 10.0),
            DVec3::new(a.sin() * 10.0, 0.0, -a.cos() * 10.0),
            DVec3::new(0.0, 8.0, -1.0),
            DVec3::ZERO,
            DVec3::new(0.5, 0.0, 0.0),
            DVec3::new(0.0, 0.5, 0.0),
        ],
        colors: None,
        normals: None,
        triangles: vec![[0, 1, 2], [3, 4, 5], [6, 7, 8]].into(),
        ..Mesh::default()
    };
    for velocity in [
        DVec3::ZERO,
        DVec3::new(0.0, 0.0, 0.99),
        DVec3::new(0.999, 0.0, 0.0),
    ] {
        let text = format!(
            "[time]\nframes = 1\n[[object]]\nname = \"o\"\nmesh = \"builtin:cube\"\nvelocity = {:?}\n",
            velocity.to_array()
        );
        let p: Plan = plan_with(&text, vec![mesh.clone()]);
        let f = p.frame(0);
        let o = &f.objects[0];
        assert!(o.positions.iter().all(|x| x.is_finite()));
        assert!(o.rgb_hdr.iter().all(|c| c.is_finite()));
        assert!(o.triangles(&p.objects[0]).len() < 2_000_000);
    }
    assert!(started.elapsed().as_secs() < 60);
}

#[test]
fn budget_coarsens_uniformly_and_says_so() {
    let text = "[time]\nframes = 1\n[observer]\nfov_deg = 90.0\n[accuracy]\ntolerance_px = 0.01\nmax_triangles = 600\n\
                [[object]]\nname = \"floor\"\nmesh = \"builtin:plane\"\nsegments = 4\nscale = 40.0\nposition = [0.0, -1.5, -30.0]\nvelocity = [0.0, 0.0, 0.9]\n";
    let p = plan(text);
    let f = p.frame(0);
    assert!(f.subdivision.coarsened > 1.0, "{:?}", f.subdivision);
    assert!(f.triangle_count(&p) <= 600);
    assert!(f.subdivision.added_vertices > 0);
}

#[test]
fn fixed_topology_gives_every_frame_the_same_connectivity() {
    let text = passing_scene("builtin:sphere", "[accuracy]\ntopology = \"fixed\"");
    let p = plan(&text);
    let frames: Vec<_> = (0..4).map(|k| p.frame(k)).collect();
    let counts: Vec<usize> = frames.iter().map(|f| f.vertex_count()).collect();
    assert!(counts.iter().all(|&c| c == counts[0]), "{counts:?}");
    assert!(counts[0] > p.objects[0].vertex_count(), "refined");
    let t0 = frames[0].objects[0].triangles(&p.objects[0]).to_vec();
    for f in &frames[1..] {
        assert_eq!(f.objects[0].triangles(&p.objects[0]), &t0[..]);
    }
    // Adaptive refines each frame on its own: the counts differ.
    let adaptive = plan(&passing_scene("builtin:sphere", ""));
    let counts: Vec<usize> = (0..4).map(|k| adaptive.frame(k).vertex_count()).collect();
    assert!(counts.iter().any(|&c| c != counts[0]), "{counts:?}");
}

#[test]
fn a_refined_frame_is_the_same_with_any_number_of_threads() {
    // Faces are re-triangulated in parallel and numbered afterwards in face order: the city's
    // heavily split ground and blocks come out bit-identical with 1, 2 and 3 threads.
    let loaded =
        relexport_exporters::export::load_scene(&repo().join("examples/plate4_city.toml")).unwrap();
    let frame = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| loaded.plan.frame(80))
    };
    let one = frame(1);
    assert!(
        one.subdivision.added_vertices > 10_000,
        "the frame is split"
    );
    for threads in [2, 3] {
        let other = frame(threads);
        for (a, b) in one.objects.iter().zip(&other.objects) {
            assert_eq!(a.triangles, b.triangles, "{threads} threads: triangles");
            assert_eq!(a.positions, b.positions, "{threads} threads: positions");
            assert_eq!(a.rgb_hdr, b.rgb_hdr, "{threads} threads: colours");
        }
    }
}
