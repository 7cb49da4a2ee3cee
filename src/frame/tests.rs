//! Unit tests of the frame stage: the lane kernel against the scalar kernel, bounds, bending
//! bounds against exact errors, colours of added vertices, plan validation.

use super::kernel::{apparent_vertex, F32Out, InertialKernel, Relativity};
use super::refine::ApparentMapping;
use super::*;
use crate::scene::SceneDescription;
use crate::subdivision::SubdivisionOptions;
use crate::subdivision::{decide, Mapping};
use glam::DVec3;

/// Meshes keep smooth normals.
const SMOOTH: PlanOptions = PlanOptions { crease_deg: None };

/// A plan of one builtin object (doppler colour off, so only geometry decides).
fn one_object(
    mesh: &str,
    segments: u32,
    position: DVec3,
    velocity: DVec3,
    observer: DVec3,
) -> Plan {
    let text = format!(
        "[time]\nframes = 3\nend = 4.0\n[observer]\nvelocity = {:?}\nfov_deg = 70.0\n\
         [effects]\ndoppler = false\nsearchlight = false\n\
         [accuracy]\ntolerance_px = 0.25\n\
         [[object]]\nname = \"o\"\nmesh = \"builtin:{mesh}\"\nsegments = {segments}\nscale = 2.0\n\
         position = {:?}\nvelocity = {:?}\n",
        observer.to_array(),
        position.to_array(),
        velocity.to_array()
    );
    let desc = crate::scene::parse(&text, "test.toml").unwrap();
    let shape = crate::mesh::Builtin::from_name(mesh).unwrap();
    Plan::try_with(desc, vec![shape.mesh(segments).unwrap()], &SMOOTH).unwrap()
}

/// The lane kernel gives every original vertex exactly (bit for bit) what the scalar
/// [`apparent_vertex`] gives, for objects and observers at rest and moving, with and without
/// light delay, at vertices that coincide with the observer and at large distances.
#[test]
fn lane_kernel_is_the_scalar_kernel_bit_for_bit() {
    let cases = [
        (DVec3::new(0.9, 0.0, 0.1), DVec3::ZERO),
        (DVec3::new(-0.3, 0.5, -0.7), DVec3::new(0.2, -0.4, 0.1)),
        (DVec3::ZERO, DVec3::new(0.0, 0.0, -0.95)),
        (DVec3::new(0.0, 0.0, 0.999_999), DVec3::new(0.6, 0.0, 0.0)),
        (DVec3::ZERO, DVec3::ZERO),
    ];
    for (velocity, observer) in cases {
        let plan = one_object(
            "sphere",
            24,
            DVec3::new(-2.0, 1.0, -9.0),
            velocity,
            observer,
        );
        let obj = &plan.objects[0];
        for tau in [-3.0, 0.0, 2.5] {
            let o = plan.observer.at(tau);
            let base = InertialKernel::new(obj, &o, plan.scene.c).base;
            // The mesh, far and near points, and (without contraction) the observer's own
            // position: p = 0 there.
            let mut rest = obj.rest.clone();
            rest.extend([DVec3::new(3e7, -2e7, 1e6), DVec3::splat(1e-9)]);
            if velocity == DVec3::ZERO {
                rest.push(-base);
            }
            let n = rest.len();
            // The scene's c, and another: clock and light time are divided by it.
            // A c so small that clock and light time overflow f32: the first vertex where
            // one does is reported with its value.
            for (delay, c) in [
                (true, plan.scene.c),
                (false, plan.scene.c),
                (true, 3.0),
                (true, 1e-300),
            ] {
                let kernel = InertialKernel::new(obj, &o, c);
                let (mut pos, mut dop, mut clk, mut lt) = (
                    vec![DVec3::NAN; n],
                    vec![0.0; n],
                    vec![0.0; n],
                    vec![0.0; n],
                );
                let (mut p32, mut r32) = (vec![[f32::NAN; 3]; n], vec![[f32::NAN; 3]; n]);
                let f32_out = F32Out {
                    position: &mut p32,
                    relativity: &mut r32,
                };
                let rel = Relativity {
                    dop: &mut dop,
                    clk: &mut clk,
                    lt: &mut lt,
                };
                let (bounds, problem) =
                    kernel.fill(delay, &rest, &mut pos, Some(rel), Some(f32_out));
                let mut expected_problem = None;
                let mut expected = PositionBounds::default();
                let (dir, k) = obj.contraction_axis;
                for (i, &r) in rest.iter().enumerate() {
                    let (x, d, tc, l) = apparent_vertex(
                        base + (r - dir * (r.dot(dir) * k)),
                        -obj.beta.vector().dot(r),
                        o.event.t,
                        obj.beta,
                        obj.gamma,
                        &o,
                        delay,
                    );
                    expected = expected.with(x);
                    let got = [pos[i].x, pos[i].y, pos[i].z, dop[i], clk[i], lt[i]];
                    let want = [x.x, x.y, x.z, d, tc / c, l / c];
                    assert_eq!(
                        got.map(f64::to_bits),
                        want.map(f64::to_bits),
                        "vertex {i} of {n}, β {velocity}, observer {observer}, τ {tau}, \
                         delay {delay}, c {c}: {got:?} against {want:?}"
                    );
                    let got32: Vec<u32> = [p32[i], r32[i]]
                        .concat()
                        .iter()
                        .map(|x| x.to_bits())
                        .collect();
                    assert_eq!(got32, want.map(|x| (x as f32).to_bits()), "vertex {i}");
                    if expected_problem.is_none() {
                        expected_problem = want[3..]
                            .iter()
                            .find(|x| !(**x as f32).is_finite())
                            .map(|x| (i, *x));
                    }
                }
                assert_eq!(format!("{bounds:?}"), format!("{expected:?}"));
                assert_eq!(problem, expected_problem);
                assert_eq!(problem.is_some(), c < 1e-100, "c {c}");
            }
        }
    }
}

/// The same mapping without its bending bound: every edge and face is tested exactly.
struct Unbounded<'a>(ApparentMapping<'a>);

impl Mapping for Unbounded<'_> {
    fn map(&self, rest: DVec3) -> DVec3 {
        self.0.map(rest)
    }
    fn map_doppler(&self, rest: DVec3) -> (DVec3, f64) {
        self.0.map_doppler(rest)
    }
}

/// Builtin, segments, position, velocity, observer velocity.
type Case = (&'static str, u32, [f64; 3], [f64; 3], [f64; 3]);

const CASES: [Case; 4] = [
    ("cube", 3, [2.0, 0.0, -6.0], [0.9, 0.0, 0.0], [0.0; 3]),
    (
        "sphere",
        24,
        [-3.0, 1.0, -5.0],
        [0.6, 0.0, 0.7],
        [0.0, 0.0, -0.5],
    ),
    (
        "plane",
        8,
        [0.0, -1.5, -4.0],
        [0.0, 0.0, 0.99],
        [0.3, 0.0, 0.0],
    ),
    (
        "cylinder",
        16,
        [1.0, 0.0, -3.0],
        [-0.999, 0.0, 0.0],
        [0.0; 3],
    ),
];

fn case_plan((mesh, segments, position, velocity, observer): Case) -> (&'static str, Plan) {
    let plan = one_object(
        mesh,
        segments,
        DVec3::from(position),
        DVec3::from(velocity),
        DVec3::from(observer),
    );
    (mesh, plan)
}

#[test]
fn original_bounds_are_the_bounds_of_the_original_vertices() {
    // Moving (parallel solve) and static relative to the observer (cached), subdivided.
    for velocity in [DVec3::new(0.9, 0.0, 0.1), DVec3::ZERO] {
        let plan = one_object(
            "sphere",
            96,
            DVec3::new(-2.0, 0.5, -8.0),
            velocity,
            DVec3::ZERO,
        );
        let n = plan.objects[0].vertex_count();
        assert!(n > PARALLEL_CHUNK, "more than one parallel chunk");
        for k in 0..3 {
            let f = plan.frame(k);
            let o = &f.objects[0];
            let expected = o.positions[..n].iter().fold(
                (DVec3::INFINITY, DVec3::NEG_INFINITY),
                |(lo, hi), p| {
                    (
                        DVec3::new(lo.x.min(p.x), lo.y.min(p.y), lo.z.min(p.z)),
                        DVec3::new(hi.x.max(p.x), hi.y.max(p.y), hi.z.max(p.z)),
                    )
                },
            );
            assert_eq!((o.original_bounds.min, o.original_bounds.max), expected);
            assert!(o.original_bounds.finite);
        }
    }
}

#[test]
fn bending_bound_covers_every_edge_midpoint() {
    for case in CASES {
        let (mesh, plan) = case_plan(case);
        let obj = &plan.objects[0];
        for k in 0..3 {
            let tau = plan.scene.time.observer_time(k);
            let map = plan.apparent_mapping(obj, tau);
            let c = map.bending_scale().unwrap();
            let rest = obj.rest_positions();
            for t in obj.triangles() {
                for s in 0..3 {
                    let (a, b) = (rest[t[s] as usize], rest[t[(s + 1) % 3] as usize]);
                    let reach = 0.5 * (map.bending_reach(a) + map.bending_reach(b) - a.distance(b));
                    if reach <= 0.0 {
                        continue;
                    }
                    let bound = c / reach * a.distance_squared(b) / 8.0;
                    let chord = 0.5 * (map.map(a) + map.map(b));
                    let deviation = map.map(0.5 * (a + b)).distance(chord);
                    assert!(
                        deviation <= bound * (1.0 + 1e-9) + 1e-12,
                        "{mesh}: deviation {deviation} > bound {bound}"
                    );
                }
            }
        }
    }
}

/// Calls `f(case, frame, object, its seen vertices, the bounded mapping, the same mapping
/// without its bound, the options)` for three frames of every case.
fn with_bound_cases(
    mut f: impl FnMut(
        &str,
        u32,
        &ObjectPlan,
        &[DVec3],
        &ApparentMapping<'_>,
        &Unbounded<'_>,
        &SubdivisionOptions,
    ),
) {
    for case in CASES {
        let (mesh, plan) = case_plan(case);
        let obj = &plan.objects[0];
        let options = plan.subdivision_options().unwrap();
        for k in 0..3 {
            let tau = plan.scene.time.observer_time(k);
            let frame = plan.frame(k);
            let seen = &frame.objects[0].positions[..obj.vertex_count()];
            let bounded = plan.apparent_mapping(obj, tau);
            let exact = Unbounded(plan.apparent_mapping(obj, tau));
            f(mesh, k, obj, seen, &bounded, &exact, &options);
        }
    }
}

#[test]
fn decisions_with_the_bound_equal_the_exact_decisions() {
    let mut split = 0;
    with_bound_cases(|mesh, k, obj, seen, bounded, exact, options| {
        let a = decide(
            obj.rest_mesh(),
            seen,
            None,
            bounded,
            options,
            &mut (1 << 24),
        );
        let b = decide(obj.rest_mesh(), seen, None, exact, options, &mut (1 << 24));
        assert_eq!(a, b, "{mesh}, frame {k}");
        split += b.map_or(0, |d| d.new_points());
    });
    // The cases do need points: a bound that skipped them would fail above.
    assert!(split > 50, "{split}");
}

#[test]
fn interior_checks_with_the_bound_equal_the_exact_checks() {
    use crate::subdivision::{build, InteriorCheck};
    let mut added = 0;
    with_bound_cases(|mesh, k, obj, seen, bounded, exact, options| {
        let Ok(d) = decide(
            obj.rest_mesh(),
            seen,
            None,
            bounded,
            options,
            &mut (1 << 24),
        ) else {
            return;
        };
        let (tolerance, rounds) = (options.tolerance, 6);
        let with_bound = InteriorCheck {
            map: bounded,
            tolerance,
            rounds,
        };
        let without = InteriorCheck {
            map: exact,
            tolerance,
            rounds,
        };
        let a = build(obj.rest_mesh(), &d, Some(&with_bound));
        let b = build(obj.rest_mesh(), &d, Some(&without));
        assert_eq!(a, b, "{mesh}, frame {k}");
        added += a.vertices.len();
    });
    assert!(added > 50, "{added}");
}

#[test]
fn an_added_vertex_s_colour_is_its_corners_seen_separately_bit_for_bit() {
    // Lit, Doppler on, compressed shift and not; the bands model; D below, at and above 1
    // and outside the tables.
    for (colour, extra) in [
        ("", ""),
        ("[colour]\nshift_compress = 2.0\n", ""),
        ("[colour]\nmodel = \"bands\"\n", ""),
        ("", "bands = [0.1, 0.2, 0.4, 0.6, 0.9]\n"),
    ] {
        let text = format!(
            "[[light]]\ndirection = [0.3, 1.0, 0.5]\nspectrum = {{ blackbody_k = 5800 }}\n\
             [ambient]\nintensity = 0.2\n{colour}\
             [[object]]\nname = \"o\"\nmesh = \"builtin:sphere\"\nsegments = 12\n{extra}\
             velocity = [0.5, 0.0, 0.3]\n"
        );
        let desc = crate::scene::parse(&text, "test.toml").unwrap();
        let mesh = crate::mesh::Builtin::Sphere.mesh(12).unwrap();
        let plan = Plan::try_new(desc, vec![mesh]).unwrap();
        let c = plan.objects[0].colour();
        let n = plan.objects[0].vertex_count();
        let mut x = 0.618_033_988_7f64;
        let mut next = || {
            x = (x * 997.0 + 0.314_159).fract();
            x
        };
        for d in [0.05, 0.5, 0.999_999, 1.0, 1.7, 40.0, 1e9] {
            for _ in 0..20 {
                let corners = [0, 1, 2].map(|_| (next() * n as f64) as usize % n);
                let (a, b) = (next(), next());
                let weights = [1.0 - a, a * (1.0 - b), a * b];
                let separate = (0..3).fold(DVec3::ZERO, |sum, k| {
                    sum + c.observed(corners[k], d) * weights[k]
                });
                let mixed = c.observed_mix(corners, weights, d);
                assert_eq!(
                    mixed.to_array().map(f64::to_bits),
                    separate.to_array().map(f64::to_bits),
                    "{colour}{extra} D = {d}: {mixed:?} against {separate:?}"
                );
            }
        }
    }
}

fn parsed(body: &str) -> SceneDescription {
    crate::scene::parse(body, "test.toml").unwrap()
}

#[test]
fn try_new_refuses_a_wrong_mesh_count() {
    let desc = parsed("[[object]]\nname = \"a\"\nmesh = \"builtin:cube\"\n");
    let e = Plan::try_new(desc, Vec::new()).unwrap_err();
    assert_eq!(
        e,
        PlanError::MeshCount {
            objects: 1,
            meshes: 0
        }
    );
    assert_eq!(e.object(), None);
}

#[test]
fn try_new_names_the_object_whose_mesh_is_invalid() {
    let desc = parsed(
        "[[object]]\nname = \"a\"\nmesh = \"builtin:cube\"\n\
         [[object]]\nname = \"b\"\nmesh = \"builtin:cube\"\n",
    );
    let cube = crate::mesh::Builtin::Cube.mesh(1).unwrap();
    let mut bad = cube.clone();
    bad.positions[3].y = f64::NAN;
    let e = Plan::try_new(desc, vec![cube, bad]).unwrap_err();
    assert_eq!(e.object(), Some((1, "b")));
    assert!(matches!(
        e,
        PlanError::Mesh {
            error: crate::mesh::MeshError::NonFiniteVertex { index: 3, .. },
            ..
        }
    ));
    assert!(e.to_string().starts_with("object \"b\": vertex 3"), "{e}");
    assert!(e.detail().starts_with("vertex 3"), "{}", e.detail());
}

#[test]
fn try_new_refuses_a_body_longer_than_its_rindler_distance() {
    // Proper acceleration 0.5 (c = 1): the horizon lies 2 behind the origin; a cube of side
    // 2 scaled by 3 reaches 3 behind it.
    let desc = parsed(
        "[[object]]\nname = \"train\"\nmesh = \"builtin:cube\"\nscale = 3.0\n\
         motion = { kind = \"accelerated\", acceleration = [0.0, 0.0, -0.5] }\n",
    );
    let cube = crate::mesh::Builtin::Cube.mesh(1).unwrap();
    match Plan::try_new(desc.clone(), vec![cube.clone()]).unwrap_err() {
        PlanError::BeyondHorizon { depth, horizon, .. } => {
            assert!((depth - 3.0).abs() < 1e-12, "{depth}");
            assert!((horizon - 2.0).abs() < 1e-12, "{horizon}");
        }
        other => panic!("{other}"),
    }
    let mut short = desc;
    short.objects[0].scale = DVec3::splat(0.5);
    assert!(Plan::try_new(short, vec![cube]).is_ok());
}

#[test]
fn try_new_reports_dropped_triangles_and_creases_by_default() {
    let desc = parsed("[[object]]\nname = \"a\"\nmesh = \"builtin:cube\"\n");
    let mut cube = crate::mesh::Builtin::Cube.mesh(1).unwrap();
    Arc::make_mut(&mut cube.triangles).push([0, 0, 1]);
    let plan = Plan::try_new(desc.clone(), vec![cube.clone()]).unwrap();
    assert_eq!(plan.mesh_reports()[0].dropped_degenerate, 1);
    // Flat faces: 6 faces × 4 corners.
    assert_eq!(plan.mesh(0).vertex_count(), 24);
    let smooth = Plan::try_with(desc, vec![cube], &SMOOTH).unwrap();
    assert_eq!(smooth.mesh(0).vertex_count(), 8);
    assert!(smooth.mesh(0).normals.is_none());
}
