//! A flying observer (`[observer] motion`): frames seen from the events of its world line, in
//! its instantaneous rest frame, checked against closed forms, the inertial observer and the
//! reference tracer.

use crate::common::*;
use glam::DVec3;

/// Proper acceleration of the test observer (c per scene time unit).
const ALPHA: f64 = 0.5;

/// Static specks far away in several directions, seen by an observer that starts from rest at
/// the origin and accelerates along +x at `ALPHA`.
fn star_field() -> (relexport::Plan, Vec<DVec3>) {
    let stars = [
        DVec3::new(0.0, 0.0, -1000.0),
        DVec3::new(700.0, 200.0, -700.0),
        DVec3::new(-600.0, -300.0, -500.0),
        DVec3::new(100.0, 900.0, 300.0),
        DVec3::new(-900.0, 50.0, 80.0),
    ];
    let mut text = format!(
        "[time]\nstart = 0.0\nend = 4.0\nframes = 5\n\
         [observer]\nmotion = {{ kind = \"accelerated\", acceleration = [{ALPHA}, 0.0, 0.0] }}\n\
         [accuracy]\nsubdivide = false\n"
    );
    for (i, s) in stars.iter().enumerate() {
        text += &format!(
            "[[object]]\nname = \"star {i}\"\nmesh = \"speck.obj\"\nposition = {:?}\n",
            s.to_array()
        );
    }
    let plan = plan_with(&text, stars.iter().map(|_| speck(1e-3)).collect());
    (plan, stars.to_vec())
}

#[test]
fn an_accelerating_observer_sees_static_stars_aberrated_with_its_instantaneous_rapidity() {
    let (plan, stars) = star_field();
    for k in 0..5 {
        let frame = plan.frame(k);
        let tau = frame.observer_time;
        // Hyperbolic motion from rest: rapidity ατ, world time sinh(ατ)/α, position
        // (cosh(ατ) − 1)/α.
        let (beta, gamma) = ((ALPHA * tau).tanh(), (ALPHA * tau).cosh());
        let x_o = DVec3::new(((ALPHA * tau).cosh() - 1.0) / ALPHA, 0.0, 0.0);
        assert!(rel(frame.observer_beta.vector().x, beta.max(1e-300)) < 1e-12 || k == 0);
        for (i, star) in stars.iter().enumerate() {
            // Light from a static source arrives from its position, whenever it left: the
            // world-frame direction u, aberrated into the observer frame.
            let u = (*star - x_o).normalize();
            let along = u.x;
            let seen = DVec3::new(
                (along + beta) / (1.0 + beta * along),
                u.y / (gamma * (1.0 + beta * along)),
                u.z / (gamma * (1.0 + beta * along)),
            );
            let got = frame.objects[i].positions[0];
            let angle = got.normalize().angle_between(seen.normalize());
            assert!(angle < 1e-9, "frame {k}, star {i}: {angle} rad off");
            // Moving towards the source raises its frequency: D = γ(1 + β·u).
            let d = gamma * (1.0 + beta * along);
            assert!(
                rel(frame.objects[i].doppler[0], d) < 1e-9,
                "frame {k}, star {i}: D {} vs {d}",
                frame.objects[i].doppler[0]
            );
        }
    }
}

#[test]
fn the_observer_clock_reads_each_frame_s_time_at_its_observation() {
    let (plan, _) = star_field();
    let dtau = 1.0;
    let mut previous: Option<f64> = None;
    for k in 0..5 {
        let tau = plan.frame(k).observer_time;
        assert!((tau - f64::from(k) * dtau).abs() < 1e-12);
        // Proper time along the hyperbola up to the observation: asinh(αt)/α.
        let e = plan.observation_event(tau);
        let proper = (ALPHA * e.t).asinh() / ALPHA;
        assert!(
            (proper - tau).abs() < 1e-12,
            "frame {k}: clock {proper}, frame {tau}"
        );
        if let Some(p) = previous {
            assert!((proper - p - dtau).abs() < 1e-12, "Δτ between frames");
        }
        previous = Some(proper);
        // The event is on the hyperbola: x = (√(1 + (αt)²) − 1)/α.
        let x = ((1.0 + (ALPHA * e.t).powi(2)).sqrt() - 1.0) / ALPHA;
        assert!((e.x.x - x).abs() < 1e-12 * (1.0 + x));
    }
}

/// The .glb bundle of every frame of `plan`.
fn bundle_of(plan: &relexport::Plan) -> Vec<u8> {
    use relexport_exporters::gltf_writer::{encode_into, BundleWriter, EncodedFrame};
    let mut bundle = BundleWriter::new();
    for k in 0..plan.scene.time.frames {
        let mut e = EncodedFrame::default();
        encode_into(plan, &plan.frame(k), &mut e).unwrap();
        bundle.push(e);
    }
    let mut bytes = Vec::new();
    bundle.write(plan, &mut bytes).unwrap();
    bytes
}

#[test]
fn a_bundle_names_the_flying_observer_s_velocity_at_each_frame() {
    let (plan, _) = star_field();
    let bytes = bundle_of(&plan);
    let doc = gltf::Gltf::from_slice(&bytes).unwrap();
    for k in 0..5u32 {
        let node = doc
            .nodes()
            .find(|n| n.name() == Some(&format!("frame_{k:05}")))
            .unwrap();
        let extras: serde_json::Value =
            serde_json::from_str(node.extras().as_ref().unwrap().get()).unwrap();
        let got: Vec<f64> = serde_json::from_value(extras["observer_beta"].clone()).unwrap();
        let tau = plan.frame(k).observer_time;
        // On the hyperbola the velocity at proper time τ is tanh(ατ).
        let expected = (ALPHA * tau).tanh();
        assert!(
            (got[0] - expected).abs() < 1e-12 && got[1] == 0.0 && got[2] == 0.0,
            "frame {k}: {got:?}, expected [{expected}, 0, 0]"
        );
    }
}

/// A moving sphere and a static block seen by an observer given as `observer`.
fn street(observer: &str) -> relexport::Plan {
    plan(&format!(
        "[time]\nstart = -2.0\nend = 6.0\nframes = 5\n[observer]\n{observer}\n\
         [accuracy]\ntolerance_px = 0.5\n\
         [[object]]\nname = \"ball\"\nmesh = \"builtin:sphere\"\nsegments = 24\n\
         position = [-6.0, 0.0, -12.0]\nvelocity = [0.7, 0.0, 0.2]\n\
         [[object]]\nname = \"block\"\nmesh = \"builtin:cube\"\nposition = [3.0, -1.0, -9.0]\n"
    ))
}

#[test]
fn a_keyframed_observer_on_an_inertial_path_is_the_inertial_observer() {
    let inertial = street("position = [1.0, 0.0, 2.0]\nvelocity = [0.6, 0.0, -0.3]");
    let keys: Vec<String> = (-4..=12)
        .map(|i| {
            let t = f64::from(i);
            format!("[{t}, {}, 0.0, {}]", 1.0 + 0.6 * t, 2.0 - 0.3 * t)
        })
        .collect();
    let keyframed = street(&format!(
        "motion = {{ kind = \"keyframes\", keys = [{}] }}",
        keys.join(", ")
    ));
    for k in 0..5 {
        let (a, b) = (inertial.frame(k), keyframed.frame(k));
        assert!((a.observer_beta.vector() - b.observer_beta.vector()).length() < 1e-12);
        for (oa, ob) in a.objects.iter().zip(&b.objects) {
            assert_eq!(
                oa.positions.len(),
                ob.positions.len(),
                "frame {k}: same refinement"
            );
            for (i, (p, q)) in oa.positions.iter().zip(ob.positions.iter()).enumerate() {
                assert!(
                    (*p - *q).length() <= 1e-9 * (1.0 + p.length()),
                    "frame {k}, vertex {i}: {p:?} vs {q:?}"
                );
                assert!(rel(ob.doppler[i], oa.doppler[i]) < 1e-9);
                assert!((ob.clock[i] - oa.clock[i]).abs() < 1e-9 * (1.0 + oa.clock[i].abs()));
            }
        }
    }
}

#[test]
fn the_tracer_follows_the_flying_observer() {
    use relexport::trace::{agreement, Geometry, Shading, TraceOptions, Tracer};
    // Braking from 0.8c to rest along the street: a = −0.4 against a start velocity of 0.8.
    let plan = street(
        "position = [-4.0, 0.0, 0.0]\n\
         motion = { kind = \"accelerated\", acceleration = [-0.4, 0.0, 0.0], start_velocity = [0.8, 0.0, 0.0] }",
    );
    let tracer = Tracer::new(
        &plan,
        &TraceOptions {
            samples: 1,
            size: Some([640, 360]),
            geometry: Geometry::Mesh,
            shading: Shading::Vertex,
        },
    )
    .unwrap();
    for k in [1, 3] {
        let traced = tracer.trace(k, &|| {});
        let raster = relexport_exporters::preview::render(
            &plan,
            None,
            k,
            &relexport_exporters::preview::PreviewOptions {
                size: Some([640, 360]),
                ..Default::default()
            },
        );
        let a = agreement(&traced, &raster);
        assert!(a.object_pixels > 500, "frame {k}: {a:?}");
        assert!(a.coverage_mismatch < 0.02, "frame {k}: {a:?}");
    }
    // The observer does slow down between those frames: the views differ.
    let (early, late) = (plan.frame(1), plan.frame(3));
    assert!(early.observer_beta.speed() > late.observer_beta.speed() + 0.1);
}

#[test]
fn bad_observer_motions_are_refused_with_the_line_and_what_is_wrong() {
    let refuse = |observer: &str| -> String {
        let text = format!("[time]\nframes = 2\n[observer]\n{observer}\n");
        match relexport::scene::parse(&text, "flight.toml") {
            Ok(_) => panic!("accepted: {observer}"),
            Err(e) => e.to_string(),
        }
    };
    let e = refuse(
        "motion = { kind = \"keyframes\", keys = [[0.0, 0.0, 0.0, 0.0], [1.0, 2.0, 0.0, 0.0]] }",
    );
    assert!(
        e.contains("flight.toml:4:")
            && e.contains("observer: motion.keys")
            && e.contains("not below c"),
        "{e}"
    );
    let e = refuse("velocity = [0.5, 0.0, 0.0]\nmotion = { kind = \"accelerated\", acceleration = [1.0, 0.0, 0.0] }");
    assert!(
        e.contains("observer: an accelerated world line takes motion.start_velocity"),
        "{e}"
    );
    let e = refuse("motion = { kind = \"accelerated\", acceleration = [1.0, 0.0, 0.0], start_velocity = [0.0, 0.5, 0.0] }");
    assert!(e.contains("observer: motion:"), "{e}");
    let e = refuse("motion = { kind = \"orbit\" }");
    assert!(
        e.contains("observer: motion kind \"orbit\" is not one of"),
        "{e}"
    );
}

#[test]
fn check_describes_a_flying_observer_by_its_speed_at_the_first_and_last_frame() {
    let o = relexport()
        .arg("check")
        .arg(repo().join("examples/braking_observer.toml"))
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{text}");
    // Braking from 0.9c at 0.3 c per unit of proper time: tanh(atanh(0.9) − 0.3 · 4.9) at the end.
    let last = ((0.9f64).atanh() - 0.3 * 4.9).tanh();
    assert!(
        text.contains(&format!(
            "(accelerated; position and β at world time 0; |β| 0.900000 at the first frame, {last:.6} at the last)"
        )),
        "{text}"
    );
}

/// The street seen by an inertial observer with the camera given by `camera`.
fn turning(camera: &str) -> relexport::Plan {
    street(&format!(
        "position = [0.0, 0.0, 2.0]\nvelocity = [0.0, 0.0, -0.5]\nfov_deg = 50.0\nresolution = [320, 180]\n{camera}"
    ))
}

fn coverage_iou(a: &relexport::raster::Image, b: &relexport::raster::Image) -> f64 {
    let (mut both, mut either) = (0u64, 0u64);
    for (x, y) in a.coverage.iter().zip(&b.coverage) {
        both += u64::from(*x != 0 && *y != 0 && x == y);
        either += u64::from(*x != 0 || *y != 0);
    }
    both as f64 / either.max(1) as f64
}

#[test]
fn a_turning_camera_sees_what_a_camera_fixed_at_the_slerped_orientation_sees() {
    // Key look directions: −z, then 24° to the left. Frame times −2, 0, 2, 4, 6.
    let left = |deg: f64| {
        let a = deg.to_radians();
        format!("{}, 0.0, {}", -a.sin(), -a.cos())
    };
    let plan = turning(&format!(
        "turns = [[0.0, 0.0, 0.0, -1.0, 0.0, 1.0, 0.0], [4.0, {}, 0.0, 1.0, 0.0]]",
        left(24.0)
    ));
    let preview = |plan: &relexport::Plan, k: u32| {
        relexport_exporters::preview::render(
            plan,
            None,
            k,
            &relexport_exporters::preview::PreviewOptions::default(),
        )
    };
    // Held before the first key (frame 0, τ = −2), at the keys (frames 1 and 3) and halfway
    // (frame 2: the slerp of a 24° turn about one axis is the 12° turn), held after (frame 4).
    for (k, deg) in [(0, 0.0), (1, 0.0), (2, 12.0), (3, 24.0), (4, 24.0)] {
        let fixed = turning(&format!("look = [{}]", left(deg)));
        let (a, b) = (preview(&plan, k), preview(&fixed, k));
        let iou = coverage_iou(&a, &b);
        assert!(a.covered() > 200, "frame {k}: the street is in view");
        assert!(
            iou > 0.995,
            "frame {k}: IoU {iou} against a camera fixed {deg}° left"
        );
        // The frame's glTF camera node carries the same orientation.
        let frame = plan.frame(k);
        let glb = relexport_exporters::gltf_writer::frame_glb(&plan, &frame).unwrap();
        let doc = gltf::Gltf::from_slice(&glb).unwrap();
        let node = doc.nodes().find(|n| n.name() == Some("observer")).unwrap();
        let q = node.transform().decomposed().1;
        let forward = glam::Quat::from_array(q) * glam::Vec3::NEG_Z;
        let expected = glam::Vec3::new(
            -(deg as f32).to_radians().sin(),
            0.0,
            -(deg as f32).to_radians().cos(),
        );
        assert!(
            (forward - expected).length() < 1e-5,
            "frame {k}: camera node looks {forward:?}"
        );
    }
    // A bundle's camera turns frame by frame: one step key per frame, from when the frame
    // shows, at that frame's orientation.
    let bytes = bundle_of(&plan);
    let file = scratch("turning-bundle").join("sequence.glb");
    std::fs::write(&file, &bytes).unwrap();
    assert_valid_gltf(&[file]);
    let doc = gltf::Gltf::from_slice(&bytes).unwrap();
    let blob = doc.blob.clone().unwrap();
    let channel = doc
        .animations()
        .flat_map(|a| a.channels())
        .find(|c| {
            c.target().node().name() == Some("observer")
                && c.target().property() == gltf::animation::Property::Rotation
        })
        .expect("the bundle's camera has a rotation channel");
    let reader = channel.reader(|_| Some(&blob));
    let times: Vec<f32> = reader.read_inputs().unwrap().collect();
    let Some(gltf::animation::util::ReadOutputs::Rotations(r)) = reader.read_outputs() else {
        panic!("rotations expected");
    };
    let rotations: Vec<[f32; 4]> = r.into_f32().collect();
    let fps = plan.scene.time.fps;
    assert_eq!(times.len(), 5);
    for (k, deg) in [(0, 0.0), (1, 0.0), (2, 12.0), (3, 24.0), (4, 24.0)] {
        let shown = if k == 0 { 0.0 } else { (k as f64 - 0.5) / fps };
        assert!(
            (f64::from(times[k]) - shown).abs() < 1e-6,
            "key {k}: {times:?}"
        );
        let forward = glam::Quat::from_array(rotations[k]) * glam::Vec3::NEG_Z;
        let a = (deg as f32).to_radians();
        assert!(
            (forward - glam::Vec3::new(-a.sin(), 0.0, -a.cos())).length() < 1e-5,
            "key {k}: looks {forward:?}"
        );
    }
    // The reference tracer turns the same way.
    use relexport::trace::{agreement, Geometry, Shading, TraceOptions, Tracer};
    let tracer = Tracer::new(
        &plan,
        &TraceOptions {
            samples: 1,
            size: Some([320, 180]),
            geometry: Geometry::Mesh,
            shading: Shading::Vertex,
        },
    )
    .unwrap();
    let a = agreement(&tracer.trace(2, &|| {}), &preview(&plan, 2));
    assert!(a.object_pixels > 200 && a.coverage_mismatch < 0.03, "{a:?}");
}

#[test]
fn bad_camera_turns_are_refused() {
    let refuse = |turns: &str| -> String {
        let text = format!("[observer]\nturns = {turns}\n");
        match relexport::scene::parse(&text, "turns.toml") {
            Ok(_) => panic!("accepted: {turns}"),
            Err(e) => e.to_string(),
        }
    };
    let e = refuse("[[1.0, 0.0, 0.0, -1.0, 0.0, 1.0, 0.0], [1.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0]]");
    assert!(
        e.contains("turns.toml:2:") && e.contains("observer.turns times must increase strictly"),
        "{e}"
    );
    let e = refuse("[[0.0, 0.0, 1.0, 0.0, 0.0, 2.0, 0.0]]");
    assert!(e.contains("must be non-zero and not parallel"), "{e}");
    let e = refuse("[[0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0]]");
    assert!(e.contains("observer.look must be a non-zero vector"), "{e}");
}
