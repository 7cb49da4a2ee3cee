//! The reference ray tracer (src/trace): against closed forms computed here independently, on
//! hard cases, and the mesh pipeline against it.

use crate::common::*;
use glam::{DVec2, DVec3};
use relexport::kinematics::{Beta, Boost, Event};
use relexport::trace::{agreement, Geometry, Shading, TraceOptions, Tracer};

fn options(samples: u32, geometry: Geometry) -> TraceOptions {
    TraceOptions {
        samples,
        size: None,
        geometry,
        shading: Shading::Smooth,
    }
}

#[test]
fn penrose_sphere_outline_is_the_aberrated_rest_frame_cone() {
    // A unit sphere at 0.9c crossing in front of an observer at rest, seen at t = 0.
    let text = r#"
name = "penrose"
[time]
start = 0.0
end = 0.0
frames = 1
[observer]
look = [-5.0, 0.5, -8.0]         # where the sphere is seen: light delay puts it far left
fov_deg = 40.0
resolution = [240, 240]
[[object]]
name = "sphere"
mesh = "builtin:sphere"
segments = 8
position = [4.0, 0.5, -8.0]
velocity = [0.9, 0.0, 0.0]
"#;
    let plan = plan(text);
    let tracer = Tracer::new(&plan, &options(1, Geometry::Analytic)).unwrap();
    let img = tracer.trace(0, &|| {});
    // Independently: in the sphere's rest frame the observation event is x0′ (full boost of
    // (0, −origin)); the sphere is seen within the cone of half-angle asin(R/|x0′|) around
    // −x0′. Boost the photons on the cone's edge, (1, −b), back into the observer frame.
    let beta = Beta::new(DVec3::new(0.9, 0.0, 0.0)).unwrap();
    let x0 = Boost::new(beta)
        .apply(Event::new(0.0, -DVec3::new(4.0, 0.5, -8.0)))
        .x;
    let axis = -x0.normalize();
    let half = (1.0 / x0.length()).asin();
    let e1 = axis.cross(DVec3::Y).normalize();
    let e2 = axis.cross(e1);
    let edge: Vec<DVec3> = (0..12)
        .map(|i| {
            let phi = f64::from(i) * std::f64::consts::TAU / 12.0;
            let b = axis * half.cos() + (e1 * phi.cos() + e2 * phi.sin()) * half.sin();
            let p = Boost::new(beta.reversed()).apply(Event::new(1.0, -b));
            -p.x.normalize()
        })
        .collect();
    // The edge is a circle on the sky (aberration is conformal): the plane through three of
    // its points holds the others, and its normal is the circle's centre.
    let centre = (edge[4] - edge[0]).cross(edge[8] - edge[0]).normalize();
    let centre = if centre.dot(edge[0]) < 0.0 {
        -centre
    } else {
        centre
    };
    let radius = centre.dot(edge[0]).acos();
    for b in &edge {
        assert!((centre.dot(*b).acos() - radius).abs() < 1e-12, "a circle");
    }
    // Every pixel well inside is covered, every pixel well outside is not.
    let pixel = 40f64.to_radians() / 240.0;
    let (mut inside, mut outside) = (0, 0);
    for y in 0..240 {
        for x in 0..240 {
            let d = tracer.direction(DVec2::new(x as f64 + 0.5, y as f64 + 0.5));
            let angle = centre.dot(d).clamp(-1.0, 1.0).acos();
            let covered = img.coverage[y * 240 + x] > 0.0;
            if angle < radius - 1.5 * pixel {
                assert!(covered, "pixel ({x}, {y}) inside the outline");
                inside += 1;
            } else if angle > radius + 1.5 * pixel {
                assert!(!covered, "pixel ({x}, {y}) outside the outline");
                outside += 1;
            }
        }
    }
    assert!(inside > 1000 && outside > 1000, "{inside} {outside}");
}

/// World-frame retarded time of a point x(t) = p + β t seen from the origin at time 0, by
/// bisection on c(0 − t) = |x(t)|: the apparent position.
fn apparent(p: DVec3, beta: DVec3) -> DVec3 {
    let f = |t: f64| -t - (p + beta * t).length();
    let (mut lo, mut hi) = (-1e3, 0.0);
    assert!(f(lo) > 0.0 && f(hi) < 0.0);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if f(mid) > 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    p + beta * lo
}

#[test]
fn terrell_cube_face_widths() {
    // examples/terrell_cube.toml at its middle frame: the cube at 0.6c is seen straight ahead.
    let scene = repo().join("examples/terrell_cube.toml");
    let loaded = relexport_exporters::export::load_scene(&scene).unwrap();
    let plan = &loaded.plan;
    let tracer = Tracer::new(plan, &options(1, Geometry::Mesh)).unwrap();
    let tau = plan.scene.time.observer_time(40);
    assert_eq!(tau, 0.0);
    // A fan of rays in the horizontal plane through the cube's centre height.
    let (mut front, mut trailing) = ((f64::MAX, f64::MIN), (f64::MAX, f64::MIN));
    for i in 0..20_000 {
        let a = -0.35 + 0.7 * f64::from(i) / 20_000.0;
        let n = DVec3::new(a.sin(), 0.0, -a.cos());
        let Some(hit) = tracer.ray(tau, n) else {
            continue;
        };
        let x = (n * hit.light_time).x;
        let grow = |r: &mut (f64, f64)| *r = (r.0.min(x), r.1.max(x));
        if hit.normal.z > 0.99 {
            grow(&mut front);
        } else if hit.normal.x < -0.99 {
            grow(&mut trailing);
        }
    }
    // Independently: the corners' world lines (contracted offsets ±0.8 along x, centre
    // (6 + 0.6 t, 0, −10)) solved for their retarded times by bisection.
    let beta = DVec3::new(0.6, 0.0, 0.0);
    let corner = |x: f64, z: f64| apparent(DVec3::new(6.0 + 0.8 * x, 0.0, -10.0 + z), beta);
    let (fl, fr, tb) = (corner(-1.0, 1.0), corner(1.0, 1.0), corner(-1.0, -1.0));
    // Apparent x where the fan meets each corner's image: the ray through it, at its distance.
    let front_width = fr.x - fl.x;
    let trailing_width = fl.x - tb.x;
    let step = 0.7 / 20_000.0 * 11.0; // one fan step at the far corner's distance
    assert!(
        ((front.1 - front.0) - front_width).abs() < 2.0 * step,
        "front face {front:?} vs {front_width}"
    );
    assert!(
        ((trailing.1 - trailing.0) - trailing_width).abs() < 2.0 * step,
        "trailing face {trailing:?} vs {trailing_width}"
    );
    // Terrell: near L/γ = 1.6 and β L = 1.2 (exact only for a distant observer).
    assert!((front_width / 1.6 - 1.0).abs() < 0.05, "{front_width}");
    assert!((trailing_width / 1.2 - 1.0).abs() < 0.1, "{trailing_width}");
}

fn head_on(speed: f64) -> String {
    format!(
        r#"
name = "head on"
[time]
start = 0.0
end = 0.0
frames = 1
[observer]
fov_deg = 30.0
resolution = [64, 64]
[[object]]
name = "sphere"
mesh = "builtin:sphere"
segments = 32
position = [0.0, 0.0, -5.0]
velocity = [0.0, 0.0, {speed}]
emission = {{ blackbody_k = 5000, radiance = 1.0 }}
"#
    )
}

#[test]
fn doppler_at_the_centre_of_an_approaching_sphere() {
    for speed in [0.6, 0.99, 1.0 - 1e-9] {
        let plan = plan(&head_on(speed));
        for geometry in [Geometry::Analytic, Geometry::Mesh] {
            let tracer = Tracer::new(&plan, &options(1, geometry)).unwrap();
            let hit = tracer.ray(0.0, DVec3::new(0.0, 0.0, -1.0)).unwrap();
            // Head-on: D = √((1 + β)/(1 − β)), with 1 − β of the f64 speed (exact).
            let one_minus = 1.0 - speed;
            let expected = ((1.0 + speed) / one_minus).sqrt();
            assert!(
                rel(hit.doppler, expected) < 1e-9,
                "β = {speed}: D = {} vs {expected}",
                hit.doppler
            );
            assert!(hit.color.is_finite());
        }
    }
}

#[test]
fn hard_cases_give_finite_colours() {
    let finite = |plan: &relexport::Plan, what: &str| {
        let tracer = Tracer::new(plan, &options(2, Geometry::Mesh)).unwrap();
        let img = tracer.trace(0, &|| {});
        assert!(
            img.color.iter().flatten().all(|c| c.is_finite()),
            "{what}: finite colours"
        );
        assert!(
            img.doppler.iter().all(|d| d.is_finite()),
            "{what}: finite D"
        );
        img
    };
    // β = 1 − 1e-9 head on (seen far away, emitted long ago).
    finite(&plan(&head_on(1.0 - 1e-9)), "β = 1 − 1e-9");
    // The observer inside a large moving sphere, at 0.7c and at 1 − 1e-9: every pixel sees its
    // inside, with D from ~1e-5 behind to ~4e4 ahead.
    let inside = r#"
name = "inside"
[time]
start = 0.0
end = 1.0
frames = 2
[observer]
fov_deg = 90.0
resolution = [32, 32]
[[object]]
name = "bubble"
mesh = "builtin:sphere"
segments = 24
scale = 50.0
position = [0.0, 0.0, 0.0]
velocity = [0.0, 0.7, 0.0]
"#;
    for speed in ["0.7", "0.999999999"] {
        let text = inside.replace("0.7", speed);
        let img = finite(&plan(&text), "observer inside");
        assert!(img.coverage.iter().all(|&c| c == 1.0), "β = {speed}");
    }
    // Rays through a cube's edge and down its face plane: the central ray meets the edge where
    // the faces x = 0 and y = 0 of a cube at rest meet.
    let edge = r#"
name = "edge"
[time]
start = 0.0
end = 0.0
frames = 1
[observer]
fov_deg = 10.0
resolution = [33, 33]
[[object]]
name = "cube"
mesh = "builtin:cube"
segments = 1
position = [1.0, 1.0, -5.0]
"#;
    let plan = plan(edge);
    finite(&plan, "grazing");
    let tracer = Tracer::new(&plan, &options(1, Geometry::Mesh)).unwrap();
    // The central ray runs down the line of the edge, in the planes of both side faces, and
    // meets the front face (z = −4) only at its corner: a hit there must be that corner, 4
    // away, with finite colour; a miss is as right. Either way the boundary is where it must
    // be: a hair inside, the front face 4 away; a hair outside, nothing.
    let ray = |offset: f64| tracer.ray(0.0, DVec3::new(offset, offset, -1.0).normalize());
    match ray(0.0) {
        Some(hit) => {
            assert!(hit.color.is_finite(), "{:?}", hit.color);
            assert!((hit.light_time - 4.0).abs() < 1e-9, "{}", hit.light_time);
            assert!(
                (hit.rest_point - DVec3::new(-1.0, -1.0, 1.0)).length() < 1e-9,
                "{:?}",
                hit.rest_point
            );
        }
        None => assert!(
            ray(-1e-12).is_none(),
            "a miss on the edge, but a hit just outside it"
        ),
    }
    let inside = ray(1e-6).expect("a ray just inside the edge hits the front face");
    assert!(inside.color.is_finite());
    assert!(
        (inside.light_time - 4.0).abs() < 1e-5,
        "{}",
        inside.light_time
    );
    assert!(
        (inside.rest_point.z - 1.0).abs() < 1e-9,
        "{:?}",
        inside.rest_point
    );
    assert!(ray(-1e-6).is_none(), "a ray just outside the edge misses");
}

#[test]
fn the_tracer_refuses_what_it_cannot_model() {
    let text = head_on(0.5).replace("[observer]", "[effects]\nlight_delay = false\n[observer]");
    let plan = plan(&text);
    let e = Tracer::new(&plan, &TraceOptions::default()).unwrap_err();
    assert!(e.to_string().contains("light_delay = false"), "{e}");
    let plan = self::plan(&head_on(0.5));
    assert!(Tracer::new(&plan, &options(0, Geometry::Mesh)).is_err());
}

#[test]
fn colour_at_a_vertex_is_the_colour_plan_of_that_vertex() {
    // The tracer shades points with the same model as the mesh pipeline's vertices (lights as
    // bases of the plan: no shadows).
    let loaded =
        relexport_exporters::export::load_scene(&repo().join("examples/plate6_board.toml"))
            .unwrap();
    let mut scene = loaded.plan.scene.clone();
    scene.effects.shadows = false;
    let plan = &relexport::Plan::try_new(scene, loaded.plan.meshes()).unwrap();
    for (i, obj) in plan.objects.iter().enumerate() {
        let points = plan.point_colour_plan(i);
        let normals = plan.rest_normals(i);
        for v in (0..obj.vertex_count()).step_by(7) {
            let albedo = match &plan.mesh(i).colors {
                Some(c) if plan.colours_per_vertex(i) => c[v],
                _ => relexport::shading::DEFAULT_ALBEDO,
            };
            for d in [0.5, 1.0, 1.7] {
                let a = obj.colour().observed(v, d);
                let b = points.observed_at(normals[v], albedo, d);
                assert!(
                    (a - b).length() <= 1e-12 * a.length().max(1e-12),
                    "{a} vs {b}"
                );
            }
        }
    }
}

#[test]
fn trace_command_writes_an_image_and_compares() {
    let dir = scratch("trace-cli");
    let png = dir.join("t.png");
    let o = relexport()
        .arg("trace")
        .arg(repo().join("examples/terrell_cube.toml"))
        .args([
            "--frame",
            "40",
            "--size",
            "96x54",
            "--compare",
            "--quiet",
            "-o",
        ])
        .arg(&png)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let img = image::open(&png).unwrap().to_rgb8();
    assert_eq!((img.width(), img.height()), (96, 54));
    assert!(img.pixels().any(|p| p.0.iter().any(|&c| c > 50)));
    assert!(String::from_utf8_lossy(&o.stdout).contains("coverage mismatch"));
    // A range into a folder.
    let seq = dir.join("seq");
    let o = relexport()
        .arg("trace")
        .arg(repo().join("examples/terrell_cube.toml"))
        .args([
            "--frames",
            "39..41",
            "--size",
            "48x27",
            "--samples",
            "1",
            "--quiet",
            "-o",
        ])
        .arg(&seq)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for k in 39..=41 {
        assert!(seq.join(format!("trace_{k:05}.png")).exists());
    }
    // Bad input: named, exit 1, nothing written.
    for (args, word) in [
        (vec!["--frame", "999"], "--frame 999"),
        (vec!["--samples", "0"], "--samples 0"),
    ] {
        let bad = dir.join("bad.png");
        let o = relexport()
            .arg("trace")
            .arg(repo().join("examples/terrell_cube.toml"))
            .args(&args)
            .arg("-o")
            .arg(&bad)
            .output()
            .unwrap();
        assert_eq!(o.status.code(), Some(1));
        assert!(String::from_utf8_lossy(&o.stderr).contains(word));
        assert!(!bad.exists());
    }
}

#[test]
fn agreement_is_zero_for_identical_images_and_counts_differences() {
    let plan = plan(&head_on(0.5));
    let tracer = Tracer::new(&plan, &options(1, Geometry::Mesh)).unwrap();
    let traced = tracer.trace(0, &|| {});
    let same = traced.to_image();
    let a = agreement(&traced, &same);
    assert_eq!(a.coverage_mismatch, 0.0);
    assert_eq!(a.luminance_error_p99, 0.0);
    assert!(a.compared_pixels > 100);
    // Uncover ten object pixels and brighten the rest by 10 %.
    let mut other = same.clone();
    let mut n = 0;
    for c in other.coverage.iter_mut() {
        if *c != 0 && n < 10 {
            *c = 0;
            n += 1;
        }
    }
    other.color.iter_mut().flatten().for_each(|c| *c *= 1.1);
    let a = agreement(&traced, &other);
    assert!((a.coverage_mismatch - 10.0 / a.object_pixels as f64).abs() < 1e-12);
    assert!((a.luminance_error_mean - 0.1).abs() < 1e-6, "{a:?}");
}

/// The mesh pipeline's preview against the tracer (one sample per pixel at the pixel centre,
/// as the rasterizer samples; rest-frame shading interpolated from the corners, as the mesh
/// pipeline does) for frame `k` of an example at subdivision tolerance `tol_px` and Doppler
/// tolerance `doppler`.
fn agreement_at(
    name: &str,
    k: u32,
    (tol_px, doppler): (f64, f64),
    size: [u32; 2],
) -> relexport::trace::Agreement {
    let loaded =
        relexport_exporters::export::load_scene(&repo().join("examples").join(name)).unwrap();
    let mut desc = loaded.plan.scene.clone();
    desc.accuracy.tolerance = relexport::scene::ToleranceSpec::Pixels(tol_px);
    desc.accuracy.doppler_tolerance = doppler;
    // Shadow edges fall between vertices; they are compared in `shadows_agree_with_the_tracer`.
    desc.effects.shadows = false;
    let plan = relexport::Plan::try_new(desc, loaded.plan.meshes()).unwrap();
    trace_and_preview(&plan, k, size)
}

#[test]
fn mesh_pipeline_agrees_with_the_tracer_on_every_bundled_scene() {
    // The clock scenes' hands are lit per vertex by the mesh pipeline and per pixel by the
    // tracer, so their edge pixels differ in colour by design: for them colour is compared
    // through the hand's shape (`tracer_and_mesh_pipeline_see_the_same_bent_clock_hand`) and
    // here only coverage; the rocket's colour without its hand is compared in
    // `mesh_pipeline_agrees_with_the_tracer_on_an_accelerating_rocket`.
    for (name, k, clock) in [
        ("plate2_two_ships.toml", 220, false),
        ("plate4_city.toml", 80, false),
        ("plate6_board.toml", 60, false),
        ("terrell_cube.toml", 40, false),
        ("penrose_sphere.toml", 30, false),
        ("lamp_row.toml", 80, false),
        ("rocket.toml", 40, true),
        ("clock_flyby.toml", 62, true),
        ("betts_rotating_clock.toml", 40, true),
    ] {
        // Fine: 0.1 px, D within 3 % along every edge.
        let a = agreement_at(name, k, (0.1, 0.03), [640, 360]);
        assert!(
            a.object_pixels > 500 && a.compared_pixels > 300,
            "{name}: {a:?}"
        );
        assert!(a.coverage_mismatch < 0.005, "{name}: coverage {a:?}");
        if !clock {
            assert!(a.luminance_error_p99 < 0.02, "{name}: colour {a:?}");
        }
    }
}

#[test]
fn disagreement_shrinks_with_the_tolerance() {
    const SCENE: (&str, u32) = ("plate4_city.toml", 80);
    let errors: Vec<f64> = [8.0, 4.0, 2.0, 1.0, 0.5]
        .iter()
        .map(|&tol| agreement_at(SCENE.0, SCENE.1, (tol, 0.05), [480, 270]).coverage_mismatch)
        .collect();
    for w in errors.windows(2) {
        // A trend, not a law per step: allow a pixel's worth of noise.
        assert!(w[1] <= w[0] * 1.05 + 1e-4, "{errors:?}");
    }
    assert!(errors[4] < errors[0] / 3.0, "{errors:?}");
}

#[test]
fn tracer_and_mesh_pipeline_see_the_same_bent_clock_hand() {
    // Betts' rotating clock: the hand's cells are lit by each point's own retarded clock; the
    // tracer evaluates that per pixel, the mesh pipeline per vertex.
    let loaded =
        relexport_exporters::export::load_scene(&repo().join("examples/betts_rotating_clock.toml"))
            .unwrap();
    let plan = &loaded.plan;
    let size = [480, 270];
    let tracer = Tracer::new(
        plan,
        &TraceOptions {
            samples: 1,
            size: Some(size),
            geometry: Geometry::Mesh,
            shading: Shading::Vertex,
        },
    )
    .unwrap();
    for k in [20, 40, 60] {
        let traced = tracer.trace(k, &|| {});
        let raster = relexport_exporters::preview::render(
            plan,
            None,
            k,
            &relexport_exporters::preview::PreviewOptions {
                size: Some(size),
                ..Default::default()
            },
        );
        // The hand is some 30 times brighter than the face.
        let lum = |c: [f32; 3]| 0.2126 * c[0] + 0.7152 * c[1] + 0.0722 * c[2];
        let at = 200 * 480 + 240;
        assert_eq!(
            traced.coverage[at], 1.0,
            "the reference pixel is on the face"
        );
        let face = lum(traced.color[at]);
        assert!(face > 0.0);
        let hand = |c: &[f32; 3]| lum(*c) > 5.0 * face;
        let (mut both, mut either) = (0, 0);
        for (a, b) in traced.color.iter().zip(&raster.color) {
            both += usize::from(hand(a) && hand(b));
            either += usize::from(hand(a) || hand(b));
        }
        let iou = both as f64 / either.max(1) as f64;
        assert!(
            either > 200,
            "frame {k}: the hand is in view ({either} pixels)"
        );
        assert!(iou > 0.8, "frame {k}: hand IoU {iou}");
    }
}

pub fn trace_and_preview(
    plan: &relexport::Plan,
    k: u32,
    size: [u32; 2],
) -> relexport::trace::Agreement {
    let tracer = Tracer::new(
        plan,
        &TraceOptions {
            samples: 1,
            size: Some(size),
            geometry: Geometry::Mesh,
            shading: Shading::Vertex,
        },
    )
    .unwrap();
    let traced = tracer.trace(k, &|| {});
    let raster = relexport_exporters::preview::render(
        plan,
        None,
        k,
        &relexport_exporters::preview::PreviewOptions {
            size: Some(size),
            ..Default::default()
        },
    );
    agreement(&traced, &raster)
}

#[test]
fn marching_a_keyframed_inertial_path_gives_the_exact_inertial_trace() {
    let inertial = r#"
name = "k"
[time]
start = 0.0
end = 4.0
frames = 3
[observer]
fov_deg = 50.0
resolution = [192, 108]
velocity = [0.0, 0.0, -0.4]
[[light]]
direction = [0.3, 1.0, 0.5]
[[object]]
name = "box"
mesh = "builtin:cube"
segments = 2
position = [1.0, 0.0, -8.0]
velocity = [0.5, 0.0, 0.1]
"#;
    let keys: Vec<String> = [-60.0, -20.0, 0.0, 10.0]
        .iter()
        .map(|t: &f64| format!("[{t}, {}, 0.0, {}]", 1.0 + 0.5 * t, -8.0 + 0.1 * t))
        .collect();
    let keyed = inertial
        .replace(
            "position = [1.0, 0.0, -8.0]\nvelocity = [0.5, 0.0, 0.1]\n",
            "",
        )
        .replace(
            "segments = 2\n",
            &format!(
                "segments = 2\nmotion = {{ kind = \"keyframes\", keys = [{}] }}\n",
                keys.join(", ")
            ),
        );
    let (a, b) = (plan(inertial), plan(&keyed));
    let opts = options(1, Geometry::Mesh);
    let (ta, tb) = (
        Tracer::new(&a, &opts).unwrap(),
        Tracer::new(&b, &opts).unwrap(),
    );
    for k in 0..3 {
        let (ia, ib) = (ta.trace(k, &|| {}), tb.trace(k, &|| {}));
        let covered = ia.coverage.iter().filter(|&&c| c > 0.0).count();
        assert!(covered > 100, "frame {k}: the box is in view");
        let differ = ia
            .coverage
            .iter()
            .zip(&ib.coverage)
            .filter(|(x, y)| x != y)
            .count();
        assert!(
            differ <= covered / 200,
            "frame {k}: {differ} pixels differ in coverage"
        );
        for (i, (ca, cb)) in ia.color.iter().zip(&ib.color).enumerate() {
            if ia.coverage[i] > 0.0 && ib.coverage[i] > 0.0 {
                for ch in 0..3 {
                    assert!(
                        (ca[ch] - cb[ch]).abs() <= 1e-4 * ca[ch].abs().max(1e-3),
                        "frame {k} pixel {i}: {ca:?} vs {cb:?}"
                    );
                }
            }
        }
    }
}

#[test]
fn mesh_pipeline_agrees_with_the_tracer_on_an_accelerating_rocket() {
    // examples/rocket.toml without its clock hand (whose edges the mesh resolves per vertex).
    let text = std::fs::read_to_string(repo().join("examples/rocket.toml")).unwrap();
    let text = &text[..text.find("[[object.pattern]]").unwrap()];
    let plan = plan(text);
    for k in [0, 40, 80] {
        let a = trace_and_preview(&plan, k, [320, 180]);
        assert!(a.object_pixels > 1000, "frame {k}: {a:?}");
        assert!(a.coverage_mismatch < 0.005, "frame {k}: {a:?}");
        assert!(a.luminance_error_p99 < 0.02, "frame {k}: {a:?}");
    }
}

#[test]
fn traced_images_do_not_depend_on_the_thread_count() {
    let loaded =
        relexport_exporters::export::load_scene(&repo().join("examples/plate6_board.toml"))
            .unwrap();
    let opts = TraceOptions {
        size: Some([160, 90]),
        ..TraceOptions::default()
    };
    let tracer = Tracer::new(&loaded.plan, &opts).unwrap();
    let one = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    let two = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .unwrap();
    let a = one.install(|| tracer.trace(60, &|| {}));
    let b = two.install(|| tracer.trace(60, &|| {}));
    assert_eq!(a, b);
}
