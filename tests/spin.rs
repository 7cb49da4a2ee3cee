//! Bodies that turn (`spin`): every vertex where its own retarded time puts it (solved here by
//! bisection on the circle, an independent route), D from its full velocity against the closed
//! forms of a spinning sphere (limb √((1+β)/(1−β)), the point facing the observer 1/γ), a rim
//! clock running slow against the hub, a wheel rolling without slipping whose contact point is
//! seen at rest (D = 1), an approaching body seen turning D times faster, the mesh pipeline
//! against the reference tracer, and what is refused at load.

use crate::common::*;
use glam::DVec3;
use relexport::mesh::Builtin;

/// Rodrigues' rotation of `v` by `angle` about the unit `axis` (written here, not taken from
/// the code under test).
fn rotate(v: DVec3, axis: DVec3, angle: f64) -> DVec3 {
    let (s, c) = angle.sin_cos();
    v * c + axis.cross(v) * s + axis * axis.dot(v) * (1.0 - c)
}

/// Every vertex of two frames of one object at the same position, D and clock (to 1e-9).
fn assert_same_vertices(a: &relexport::frame::ObjectFrame, b: &relexport::frame::ObjectFrame) {
    for v in 0..a.positions.len() {
        assert!(
            (a.positions[v] - b.positions[v]).length() < 1e-9,
            "vertex {v}"
        );
        assert!(rel(a.doppler[v], b.doppler[v]) < 1e-9, "vertex {v}");
        assert!((a.clock[v] - b.clock[v]).abs() < 1e-9, "vertex {v}");
    }
}

/// The root of a decreasing `g` in (lo, hi), which must bracket it, by 200 bisections.
fn bisect(g: impl Fn(f64) -> f64, (mut lo, mut hi): (f64, f64)) -> f64 {
    assert!(g(lo) > 0.0 && g(hi) < 0.0, "no root in ({lo}, {hi})");
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if g(mid) > 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// A sphere of radius 1 spinning about +Y with rim speed `beta` at rest at (0, 0, −L), seen from
/// the origin at time `t_o` (one frame), emitting (no lights).
fn far_spinning_sphere(beta: f64, far: f64, t_o: f64, segments: u32) -> relexport::Plan {
    let period = std::f64::consts::TAU / beta;
    plan(&format!(
        "[time]\nstart = {t_o}\nend = {t_o}\nframes = 1\n[observer]\nfov_deg = 0.01\n\
         [accuracy]\nsubdivide = false\n\
         [[object]]\nname = \"ball\"\nmesh = \"builtin:sphere\"\nsegments = {segments}\n\
         position = [0.0, 0.0, {}]\nemission = {{ blackbody_k = 5000 }}\n\
         spin = {{ axis = [0.0, 1.0, 0.0], period = {period} }}\n",
        -far
    ))
}

#[test]
fn every_vertex_of_a_spinning_sphere_is_where_its_own_retarded_time_puts_it() {
    let (beta, far, t_o) = (0.6, 20.0, 37.5);
    let plan = far_spinning_sphere(beta, far, t_o, 48);
    let frame = plan.frame(0);
    let f = &frame.objects[0];
    let rest = plan.objects[0].rest_positions();
    let centre = DVec3::new(0.0, 0.0, -far);
    let omega = beta;
    for (v, r) in rest.iter().enumerate() {
        // g(t) = (t_o − t) − |centre + R(ω t) r| decreases; bisect on [t_o − far − 2, t_o].
        let g = |t: f64| (t_o - t) - (centre + rotate(*r, DVec3::Y, omega * t)).length();
        let t_e = bisect(g, (t_o - far - 2.0, t_o));
        let expected = centre + rotate(*r, DVec3::Y, omega * t_e);
        let got = f.positions[v];
        assert!(
            (got - expected).length() < 1e-9,
            "vertex {v}: {got:?}, bisection says {expected:?}"
        );
        // The light travel time is the distance; the point's own clock is t_e √(1 − v²).
        let speed = omega * DVec3::new(r.x, 0.0, r.z).length();
        assert!((f.light_time[v] - got.length()).abs() < 1e-9);
        let clock = t_e * ((1.0 - speed) * (1.0 + speed)).sqrt();
        assert!(
            (f.clock[v] - clock).abs() < 1e-9,
            "vertex {v}: clock {} against {clock}",
            f.clock[v]
        );
    }
}

#[test]
fn a_spinning_sphere_seen_from_afar_has_the_closed_form_doppler_factors() {
    // Seen from far off in its equatorial plane: the approaching limb D = √((1+β)/(1−β)), the
    // receding one √((1−β)/(1+β)), the point facing the observer 1/γ (transverse Doppler); and
    // every vertex D = 1/(γ_p (1 + β_p·n̂)) with β_p = ω ŷ × (p − centre) from where it is seen.
    let (beta, far) = (0.6, 1e6);
    let plan = far_spinning_sphere(beta, far, far, 256);
    let frame = plan.frame(0);
    let f = &frame.objects[0];
    let centre = DVec3::new(0.0, 0.0, -far);
    let (mut high, mut low, mut facing) = (0.0f64, f64::INFINITY, (f64::INFINITY, 0.0));
    for (v, p) in f.positions.iter().enumerate() {
        let velocity = (DVec3::Y * beta).cross(*p - centre);
        let gamma = 1.0 / (1.0 - velocity.length_squared()).sqrt();
        let d = 1.0 / (gamma * (1.0 + velocity.dot(p.normalize())));
        assert!(
            rel(f.doppler[v], d) < 1e-9,
            "vertex {v}: D {} against {d}",
            f.doppler[v]
        );
        if (p.y).abs() < 1e-9 {
            high = high.max(f.doppler[v]);
            low = low.min(f.doppler[v]);
            let off = (*p - centre - DVec3::Z).length();
            if off < facing.0 {
                facing = (off, f.doppler[v]);
            }
        }
    }
    let limb = ((1.0 + beta) / (1.0 - beta)).sqrt();
    // The equator's vertices lie 2π/256 apart: the nearest to a limb within cos(π/256).
    assert!(
        high <= limb * (1.0 + 1e-9) && high > limb * 0.999,
        "{high} against {limb}"
    );
    assert!(
        low >= 1.0 / limb * (1.0 - 1e-9) && low < 1.001 / limb,
        "{low}"
    );
    let transverse = (1.0 - beta * beta).sqrt();
    assert!(facing.0 < 0.05, "{facing:?}");
    // The vertex nearest the facing point lies `off` from it: D moves by about β·off there.
    assert!(
        rel(facing.1, transverse) < beta * facing.0 * 1.1,
        "{} against {transverse} at {}",
        facing.1,
        facing.0
    );
}

#[test]
fn a_wheel_rolling_without_slipping_shows_its_contact_point_at_rest() {
    // The hub moves at 0.8c; in its frame the ground moves at −0.8c and the rim turns at 0.8c
    // (period 2πR/v, clockwise about +z for rolling towards +x). The rim point touching the
    // ground is at rest in the world at that moment: seen by an observer at rest, D = 1 and it
    // is where the contact is. The phase puts body point (R, 0, 0) at the bottom at the contact
    // event (world time t_c, hub proper time t_c/γ).
    let (v, radius, t_c) = (0.8, 1.5, 5.0);
    let gamma = 1.0 / (1.0f64 - v * v).sqrt();
    let omega = -v / radius;
    let phase = -std::f64::consts::FRAC_PI_2 - omega * t_c / gamma;
    let contact = DVec3::new(v * t_c, -radius, -10.0);
    let t_o = t_c + contact.length();
    let rim = relexport::mesh::Mesh {
        positions: vec![
            DVec3::new(radius, 0.0, 0.0),
            DVec3::new(radius - 0.01, 0.01, 0.0),
            DVec3::new(radius - 0.01, -0.01, 0.0),
        ],
        triangles: vec![[0, 1, 2]].into(),
        ..Default::default()
    };
    let plan = plan_with(
        &format!(
            "[time]\nstart = {t_o}\nend = {t_o}\nframes = 1\n[accuracy]\nsubdivide = false\n\
             [[object]]\nname = \"wheel\"\nmesh = \"rim.obj\"\nposition = [0.0, 0.0, -10.0]\n\
             velocity = [{v}, 0.0, 0.0]\nemission = {{ blackbody_k = 5000 }}\n\
             spin = {{ axis = [0.0, 0.0, 1.0], period = {}, phase_deg = {} }}\n",
            std::f64::consts::TAU / omega,
            phase.to_degrees()
        ),
        vec![rim],
    );
    let frame = plan.frame(0);
    let f = &frame.objects[0];
    assert!((f.doppler[0] - 1.0).abs() < 1e-9, "D = {}", f.doppler[0]);
    assert!(
        (f.positions[0] - contact).length() < 1e-9,
        "{:?}",
        f.positions[0]
    );
    // Its neighbours on the rim move: D differs from 1.
    assert!((f.doppler[1] - 1.0).abs() > 1e-4, "{}", f.doppler[1]);
}

#[test]
fn an_approaching_spinning_body_is_seen_turning_faster_by_its_doppler_factor() {
    // A small rim point 0.1 from the axis of a body coming straight at the observer at 0.6c,
    // turning once per unit of its proper time: its seen angle about the line of sight advances
    // D = √(1.6/0.4) = 2 times as fast as it turns, counted over 20 units of observer time.
    let (beta, rho): (f64, f64) = (0.6, 0.1);
    let rim = relexport::mesh::Mesh {
        positions: vec![
            DVec3::new(rho, 0.0, 0.0),
            DVec3::new(rho - 0.01, 0.005, 0.0),
            DVec3::new(rho - 0.01, -0.005, 0.0),
        ],
        triangles: vec![[0, 1, 2]].into(),
        ..Default::default()
    };
    let frames = 401;
    let plan = plan_with(
        &format!(
            "[time]\nstart = 0.0\nend = 20.0\nframes = {frames}\n[accuracy]\nsubdivide = false\n\
             [[object]]\nname = \"top\"\nmesh = \"rim.obj\"\nposition = [0.0, 0.0, -100.0]\n\
             velocity = [0.0, 0.0, {beta}]\nemission = {{ blackbody_k = 5000 }}\n\
             spin = {{ axis = [0.0, 0.0, 1.0], period = 1.0 }}\n"
        ),
        vec![rim],
    );
    let mut turned = 0.0;
    let mut last = None;
    for k in 0..frames {
        let p = plan.frame(k).objects[0].positions[0];
        let angle = p.y.atan2(p.x);
        if let Some(prev) = last {
            let mut step: f64 = angle - prev;
            step -= std::f64::consts::TAU * (step / std::f64::consts::TAU).round();
            assert!(
                step.abs() < 2.0,
                "frame {k}: a step of {step} rad cannot be unwrapped"
            );
            turned += step;
        }
        last = Some(angle);
    }
    let d = ((1.0 + beta) / (1.0 - beta)).sqrt();
    let expected = std::f64::consts::TAU * d * 20.0;
    assert!(
        rel(turned, expected) < 1e-4,
        "turned {turned} rad, expected {expected}"
    );
}

#[test]
fn the_mesh_pipeline_agrees_with_the_tracer_on_a_spinning_lit_sphere() {
    let plan = plan(
        "[time]\nstart = 0.0\nend = 20.0\nframes = 21\n[observer]\nfov_deg = 40.0\n\
         resolution = [320, 180]\n[[light]]\ndirection = [1.0, 0.5, 1.0]\n\
         [[object]]\nname = \"planet\"\nmesh = \"builtin:sphere\"\nsegments = 192\nscale = 2.0\n\
         position = [-4.0, 0.0, -12.0]\nvelocity = [0.4, 0.0, 0.0]\nalbedo = [0.6, 0.5, 0.4]\n\
         spin = { axis = [0.3, 1.0, 0.0], period = 16.0 }\n",
    );
    // Frame 4: everywhere within 2 %. Frame 10: the same pixels covered, colours within 1 % on
    // average; along the approaching limb a one-pixel band's colours differ more: the mesh's
    // vertex colours interpolated across a limb where the turned shading changes fast (the 99th
    // percentile falls from 12 % at 192 segments to 3 % at 384 and 0.5 % at 768; subdivision does
    // not refine for shading yet).
    let a = crate::trace::trace_and_preview(&plan, 4, [320, 180]);
    assert!(a.object_pixels > 1000, "frame 4: {a:?}");
    assert!(a.coverage_mismatch < 0.005, "frame 4: {a:?}");
    assert!(a.luminance_error_p99 < 0.02, "frame 4: {a:?}");
    let a = crate::trace::trace_and_preview(&plan, 10, [320, 180]);
    assert!(a.object_pixels > 3000, "frame 10: {a:?}");
    assert!(a.coverage_mismatch < 0.002, "frame 10: {a:?}");
    assert!(a.luminance_error_mean < 0.01, "frame 10: {a:?}");
    // The same sphere without its spin is a different picture: the test sees the turn.
    let still = plan_meshes(
        {
            let mut d = plan.scene.clone();
            d.objects[0].spin = None;
            d
        },
        vec![Builtin::Sphere.mesh(192).unwrap()],
    );
    let a = crate::trace::trace_and_preview(&plan, 10, [320, 180]);
    let tracer = relexport::trace::Tracer::new(&still, &Default::default()).unwrap();
    let img = tracer.trace(10, &|| {});
    let turned = relexport::trace::agreement(
        &img,
        &relexport_exporters::preview::render(
            &plan,
            None,
            10,
            &relexport_exporters::preview::PreviewOptions {
                size: Some([320, 180]),
                ..relexport_exporters::preview::PreviewOptions::DEFAULT
            },
        ),
    );
    assert!(
        turned.luminance_error_p99 > 5.0 * a.luminance_error_p99.max(0.01),
        "{turned:?} against {a:?}"
    );
}

fn check(text: &str) -> (Option<i32>, String) {
    let dir = scratch("spin-check");
    let scene = dir.join("s.toml");
    std::fs::write(&scene, text).unwrap();
    let o = relexport().arg("check").arg(&scene).output().unwrap();
    (
        o.status.code(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

#[test]
fn spins_that_cannot_be_are_refused_at_load_naming_the_object() {
    let body = "[[object]]\nname = \"wheel\"\nmesh = \"builtin:sphere\"\nscale = 2.0\n";
    // A rim at 2 from the axis turning once per 10: 2·2π/10 ≈ 1.257c.
    let (code, err) = check(&format!(
        "{body}spin = {{ axis = [0.0, 1.0, 0.0], period = 10.0 }}\n"
    ));
    assert_eq!(code, Some(1), "{err}");
    assert!(
        err.contains("\"wheel\"") && err.contains("1.256637c") && err.contains("speed of light"),
        "{err}"
    );
    assert!(!err.contains("panicked"), "{err}");
    // Accelerating at α = 0.2 from rest, the rim at 2 turning at 0.63c about +y: the point 2
    // behind the origin along the acceleration is where the comoving light speed is 1 − 0.4 = 0.6,
    // so it would move at 1.05 of it; refused, and accepted turning 10 % slower.
    let accelerated = "motion = { kind = \"accelerated\", acceleration = [0.2, 0.0, 0.0] }\n";
    let (code, err) = check(&format!(
        "{body}{accelerated}spin = {{ axis = [0.0, 1.0, 0.0], period = 20.0 }}\n"
    ));
    assert_eq!(code, Some(1), "{err}");
    assert!(
        err.contains("\"wheel\"") && err.contains("1.047198c"),
        "{err}"
    );
    let (code, err) = check(&format!(
        "{body}{accelerated}spin = {{ axis = [0.0, 1.0, 0.0], period = 22.0 }}\n"
    ));
    assert_eq!(code, Some(0), "{err}");
    // A period just long enough is accepted.
    let (code, err) = check(&format!(
        "{body}spin = {{ axis = [0.0, 1.0, 0.0], period = 12.6 }}\n"
    ));
    assert_eq!(code, Some(0), "{err}");
    for (extra, needle) in [
        (
            "spin = { axis = [0.0, 0.0, 0.0], period = 100.0 }\n",
            "spin.axis must not be zero",
        ),
        (
            "spin = { axis = [0.0, 1.0, 0.0], period = 0.0 }\n",
            "spin.period must be finite and non-zero",
        ),
        (
            "spin = { axis = [0.0, 1.0, 0.0], period = 100.0 }\n\
             motion = { kind = \"accelerated\", acceleration = [0.1, 0.0, 0.0], \
             start_velocity = [0.2, 0.0, 0.0] }\n",
            "needs it to start from rest",
        ),
        (
            "spin = { axis = [0.0, 1.0, 0.0], period = 100.0 }\n\
             motion = { kind = \"keyframes\", keys = [[0.0, 0.0, 0.0, -5.0], [10.0, 1.0, 0.0, -5.0]] }\n",
            "spin needs an inertial or an accelerated motion",
        ),
    ] {
        let (code, err) = check(&format!("{body}{extra}"));
        assert_eq!(code, Some(1), "{extra}: {err}");
        assert!(
            err.contains(needle) && err.contains("s.toml:"),
            "{extra}: {err}"
        );
    }
    let (code, err) = check(&format!(
        "[effects]\nlight_delay = false\n{body}spin = {{ axis = [0.0, 1.0, 0.0], period = 100.0 }}\n"
    ));
    assert_eq!(code, Some(1), "{err}");
    assert!(
        err.contains("spin needs the contraction and light_delay effects on"),
        "{err}"
    );
}

#[test]
fn the_mesh_pipeline_agrees_with_the_tracer_on_the_rolling_wheel() {
    // examples/rolling_wheel.toml as it comes by, its spokes bent by light delay, with its
    // shadows: 99 % of the pixels within 0.5 %; the mean (1.35 % measured) is the few pixels of
    // the thin spokes' shadows that fall between the road's vertices (the mesh samples light
    // at vertices; without shadows the mean is below 1 %).
    let loaded =
        relexport_exporters::export::load_scene(&repo().join("examples/rolling_wheel.toml"))
            .unwrap();
    let a = crate::trace::trace_and_preview(&loaded.plan, 6, [480, 270]);
    assert!(a.object_pixels > 50_000, "{a:?}");
    assert!(a.coverage_mismatch < 0.004, "{a:?}");
    assert!(a.luminance_error_p99 < 0.005, "{a:?}");
    assert!(a.luminance_error_mean < 0.02, "{a:?}");
}

#[test]
fn a_spinning_textured_globe_turns_its_map_and_agrees_with_the_tracer() {
    // examples/textured_globe.toml, the globe turning once per 20 of its time (equator at
    // 0.63c): each texel baked at its own emission, against the tracer's texture lookup at each
    // hit's turned body point; and the map has turned (the globe without spin differs).
    let dir = scratch("spinning-globe");
    let text = std::fs::read_to_string(repo().join("examples/textured_globe.toml"))
        .unwrap()
        .replace(
            "texture = \"meshes/globe.png\"",
            &format!(
                "texture = {:?}\nspin = {{ axis = [0.0, 1.0, 0.0], period = 20.0 }}",
                repo()
                    .join("examples/meshes/globe.png")
                    .display()
                    .to_string()
            ),
        );
    let scene = dir.join("globe.toml");
    std::fs::write(&scene, &text).unwrap();
    let plan = relexport_exporters::export::load_scene(&scene)
        .unwrap()
        .plan;
    assert!(plan.scene.objects[0].spin.is_some());
    for k in [6, 14] {
        let (exact, drawn) = (
            crate::texture::traced(&plan, k),
            crate::texture::preview(&plan, k),
        );
        let a = relexport::trace::agreement(&exact, &drawn);
        assert!(
            a.object_pixels > 5000 && a.coverage_mismatch < 0.02,
            "frame {k}: {a:?}"
        );
        let (mean, median, p95, _) = crate::texture::colour_difference(&drawn, &exact.to_image());
        assert!(
            mean < 0.03 && median < 0.01 && p95 < 0.1,
            "frame {k}: colour difference mean {mean}, median {median}, p95 {p95}"
        );
    }
    let still =
        relexport_exporters::export::load_scene(&repo().join("examples/textured_globe.toml"))
            .unwrap()
            .plan;
    let (mean, _, _, _) = crate::texture::colour_difference(
        &crate::texture::preview(&plan, 14),
        &crate::texture::preview(&still, 14),
    );
    assert!(
        mean > 0.1,
        "the turned map looks like the still one: {mean}"
    );
}

/// The sphere of [`far_spinning_sphere`]'s kind, turning by `turn` (a `spin = …` or
/// `rotation_keys = …` line), moving at 0.5c across the view, seen at `t_o`.
fn turning_sphere(turn: &str, t_o: f64) -> relexport::Plan {
    plan(&format!(
        "[time]\nstart = {t_o}\nend = {t_o}\nframes = 1\n[accuracy]\nsubdivide = false\n\
         [[light]]\ndirection = [1.0, 0.5, 1.0]\n\
         [[object]]\nname = \"ball\"\nmesh = \"builtin:sphere\"\nsegments = 32\nscale = 1.5\n\
         position = [-6.0, 0.0, -12.0]\nvelocity = [0.5, 0.0, 0.0]\nalbedo = [0.6, 0.5, 0.4]\n{turn}\n"
    ))
}

#[test]
fn rotation_keys_along_a_steady_turn_give_the_spin_s_frames() {
    // Keys every unit of proper time along a steady turn (period 12: 30° a key, the shorter arc)
    // are slerped into exactly that turn: the same positions, D, clocks and colours, by another
    // route (per-interval rates and summed clocks against one rate).
    let period = 12.0;
    let keys: Vec<String> = (-40..=60)
        .map(|k| format!("[{k}.0, 0.0, 1.0, 0.0, {}]", 360.0 * f64::from(k) / period))
        .collect();
    for t_o in [3.0, 17.5] {
        let steady = turning_sphere(
            &format!("spin = {{ axis = [0.0, 1.0, 0.0], period = {period} }}"),
            t_o,
        );
        let keyed = turning_sphere(&format!("rotation_keys = [{}]", keys.join(", ")), t_o);
        let (a, b) = (steady.frame(0), keyed.frame(0));
        let (a, b) = (&a.objects[0], &b.objects[0]);
        assert_same_vertices(a, b);
        for v in 0..a.positions.len() {
            assert!((a.rgb_hdr[v] - b.rgb_hdr[v]).length() < 1e-9 * (1.0 + a.rgb_hdr[v].length()));
        }
    }
}

#[test]
fn a_keyed_turn_is_seen_where_and_when_its_keys_put_it() {
    // Held still before the first key and after the last: the seen body equals the unturned
    // one rotated by the held orientation; and the mesh pipeline agrees with the tracer inside
    // the keys.
    let keys = "rotation_keys = [[-20.0, 0.0, 1.0, 0.0, 0.0], [-5.0, 0.0, 1.0, 0.0, 120.0], \
                [5.0, 1.0, 0.0, 0.0, 90.0], [30.0, 1.0, 0.0, 0.0, 0.0]]";
    // Long after the last key (every emission after τ = 30): the body rests at its last key,
    // the identity, so it is the body without keys.
    let (held, still) = (turning_sphere(keys, 90.0), turning_sphere("", 90.0));
    let (a, b) = (held.frame(0), still.frame(0));
    for v in 0..a.objects[0].positions.len() {
        assert!((a.objects[0].positions[v] - b.objects[0].positions[v]).length() < 1e-9);
    }
    let plan = plan(&format!(
        "[time]\nstart = 0.0\nend = 20.0\nframes = 21\n[observer]\nfov_deg = 40.0\n\
         resolution = [320, 180]\n[[light]]\ndirection = [1.0, 0.5, 1.0]\n\
         [[object]]\nname = \"planet\"\nmesh = \"builtin:sphere\"\nsegments = 96\nscale = 2.0\n\
         position = [-4.0, 0.0, -12.0]\nvelocity = [0.4, 0.0, 0.0]\nalbedo = [0.6, 0.5, 0.4]\n\
         {keys}\n"
    ));
    for k in [6, 10] {
        let a = crate::trace::trace_and_preview(&plan, k, [320, 180]);
        assert!(a.object_pixels > 2000, "frame {k}: {a:?}");
        assert!(a.coverage_mismatch < 0.002, "frame {k}: {a:?}");
        assert!(a.luminance_error_mean < 0.01, "frame {k}: {a:?}");
    }
}

#[test]
fn rotation_keys_that_cannot_be_are_refused_naming_the_interval() {
    let body = "[[object]]\nname = \"top\"\nmesh = \"builtin:sphere\"\nscale = 2.0\n";
    // 179° in 1 time unit: 2 · 3.12 ≈ 6.2c at the equator.
    let (code, err) = check(&format!(
        "{body}rotation_keys = [[0.0, 0.0, 1.0, 0.0, 0.0], [1.0, 0.0, 1.0, 0.0, 179.0], [50.0, 0.0, 1.0, 0.0, 0.0]]\n"
    ));
    assert_eq!(code, Some(1), "{err}");
    assert!(
        err.contains("\"top\"") && err.contains("from 0 to 1") && err.contains("speed of light"),
        "{err}"
    );
    for (keys, needle) in [
        (
            "[[1.0, 0.0, 1.0, 0.0, 0.0], [1.0, 0.0, 1.0, 0.0, 10.0]]",
            "times must increase strictly",
        ),
        ("[[0.0, 0.0, 0.0, 0.0, 10.0]]", "the axis must not be zero"),
    ] {
        let (code, err) = check(&format!("{body}rotation_keys = {keys}\n"));
        assert_eq!(code, Some(1), "{keys}: {err}");
        assert!(
            err.contains(needle) && err.contains("s.toml:"),
            "{keys}: {err}"
        );
    }
    let (code, err) = check(&format!(
        "{body}spin = {{ axis = [0.0, 1.0, 0.0], period = 100.0 }}\n\
         rotation_keys = [[0.0, 0.0, 1.0, 0.0, 0.0]]\n"
    ));
    assert_eq!(code, Some(1), "{err}");
    assert!(err.contains("not both"), "{err}");
}

#[test]
fn the_mesh_pipeline_agrees_with_the_tracer_on_the_painted_wheel_down_the_street() {
    // examples/wheel_street.toml: the textured wheel rolling at 0.9c, each texel baked at its
    // own emission, against the tracer's lookup at each hit's turned body point. The bake takes
    // D from the mesh's vertices (ln D interpolated per texel), so it is looser than the
    // untextured wheel's; a texture whose faces share texels (front and back painted through one
    // projection) is off by twice this.
    let loaded =
        relexport_exporters::export::load_scene(&repo().join("examples/wheel_street.toml"))
            .unwrap();
    use relexport::trace::{agreement, Geometry, Shading, TraceOptions, Tracer};
    let tracer = Tracer::new(
        &loaded.plan,
        &TraceOptions {
            samples: 2,
            size: Some([480, 270]),
            geometry: Geometry::Mesh,
            shading: Shading::Smooth,
        },
    )
    .unwrap();
    for k in [4, 10] {
        let raster = relexport_exporters::preview::render(
            &loaded.plan,
            None,
            k,
            &relexport_exporters::preview::PreviewOptions {
                size: Some([480, 270]),
                ..Default::default()
            },
        );
        let a = agreement(&tracer.trace(k, &|| {}), &raster);
        assert!(a.object_pixels > 70_000, "frame {k}: {a:?}");
        assert!(a.coverage_mismatch < 0.003, "frame {k}: {a:?}");
        assert!(a.luminance_error_mean < 0.025, "frame {k}: {a:?}");
    }
}

/// A sphere of radius 1 accelerating from rest along +x at proper α = 0.04 from (−6, 0, −12),
/// spinning about +x (the acceleration: every point keeps its height) with rim speed 0.5, or
/// with `period` given; observed at rest from the origin at `t_o`.
fn accelerating_spinning_sphere(t_o: f64, period: f64) -> relexport::Plan {
    plan(&format!(
        "[time]\nstart = {t_o}\nend = {t_o}\nframes = 1\n[observer]\nfov_deg = 60\n\
         [accuracy]\nsubdivide = false\n\
         [[object]]\nname = \"ball\"\nmesh = \"builtin:sphere\"\nsegments = 24\n\
         position = [-6.0, 0.0, -12.0]\nemission = {{ blackbody_k = 5000 }}\n\
         motion = {{ kind = \"accelerated\", acceleration = [0.04, 0.0, 0.0] }}\n\
         spin = {{ axis = [1.0, 0.0, 0.0], period = {period} }}\n"
    ))
}

#[test]
fn a_spinning_body_accelerating_from_rest_is_carried_by_its_comoving_frames() {
    // Each vertex's world line, written here from the Rindler chart: at origin proper time τ ≥ 0
    // the point at comoving offset ξ(τ) = R(ωτ) r is at t = L sinh ατ, x = X₀ + ξ⊥ + x̂ (L cosh ατ
    // − 1/α), L = 1/α + ξ·x̂ (at rest at X₀ + ξ(τ) before); the test bisects the light cone on it
    // and checks the frame's position, D (from the tangent dE/dτ) and clock, which for an axis
    // along the acceleration has the closed form τ √((1 + αξ∥)² − ω²ρ²).
    let (alpha, omega) = (0.04, 0.5);
    let x0 = DVec3::new(-6.0, 0.0, -12.0);
    for t_o in [9.0, 30.0] {
        let plan = accelerating_spinning_sphere(t_o, std::f64::consts::TAU / omega);
        let frame = plan.frame(0);
        let f = &frame.objects[0];
        let rest = plan.objects[0].rest_positions().to_vec();
        let mut after_start = 0;
        for (v, r) in rest.iter().enumerate() {
            let height = 1.0 / alpha + r.x;
            let world = |tau: f64| -> (f64, DVec3, f64, DVec3) {
                let xi = rotate(*r, DVec3::X, omega * tau);
                let xi_dot = DVec3::X.cross(xi) * omega;
                if tau < 0.0 {
                    return (tau, x0 + xi, 1.0, xi_dot);
                }
                let (sh, ch) = ((alpha * tau).sinh(), (alpha * tau).cosh());
                let perp = DVec3::new(0.0, xi.y, xi.z);
                let x = x0 + perp + DVec3::X * (height * ch - 1.0 / alpha);
                let dx = DVec3::new(0.0, xi_dot.y, xi_dot.z) + DVec3::X * (alpha * height * sh);
                (height * sh, x, alpha * height * ch, dx)
            };
            let g = |tau: f64| {
                let (t, x, _, _) = world(tau);
                (t_o - t) - x.length()
            };
            let tau = bisect(g, (-40.0, t_o));
            after_start += usize::from(tau > 0.0);
            let (_, x, dt, dx) = world(tau);
            assert!(
                (f.positions[v] - x).length() < 1e-9,
                "t_o {t_o} vertex {v}: {:?} against {x:?}",
                f.positions[v]
            );
            let beta = dx / dt;
            let n = -x / x.length();
            let gamma = 1.0 / (1.0 - beta.length_squared()).sqrt();
            let d = 1.0 / (gamma * (1.0 - beta.dot(n)));
            assert!(
                rel(f.doppler[v], d) < 1e-9,
                "vertex {v}: D {} against {d}",
                f.doppler[v]
            );
            let rho2 = r.y * r.y + r.z * r.z;
            let rate = if tau > 0.0 { 1.0 + alpha * r.x } else { 1.0 };
            let clock = tau * (rate * rate - omega * omega * rho2).sqrt();
            assert!(
                (f.clock[v] - clock).abs() < 1e-9 * clock.abs().max(1.0),
                "vertex {v}: clock {} against {clock}",
                f.clock[v]
            );
        }
        // The late frame is seen after the start, the early one before it.
        if t_o > 20.0 {
            assert_eq!(after_start, rest.len());
        } else {
            assert!(after_start < rest.len());
        }
    }
}

#[test]
fn an_accelerating_body_that_hardly_spins_is_the_accelerating_body() {
    // A turn per 10¹² time units against the same body without spin, through the general
    // solve on the hyperbola (an independent route).
    let spinning = accelerating_spinning_sphere(30.0, 1e12);
    let mut desc = spinning.scene.clone();
    desc.objects[0].spin = None;
    let still = plan_meshes(desc, vec![Builtin::Sphere.mesh(24).unwrap()]);
    let (a, b) = (spinning.frame(0), still.frame(0));
    assert_same_vertices(&a.objects[0], &b.objects[0]);
}

#[test]
fn the_mesh_pipeline_agrees_with_the_tracer_on_an_accelerating_spinning_sphere() {
    // Lit, turning about a tilted axis while it accelerates from rest: the tracer marches each
    // ray through the comoving frames, the body turned back at each event's comoving time.
    let plan = plan(
        "[time]\nstart = 0.0\nend = 24.0\nframes = 13\n[observer]\nfov_deg = 30.0\n\
         resolution = [160, 90]\n[[light]]\ndirection = [1.0, 0.5, 1.0]\n\
         [[object]]\nname = \"planet\"\nmesh = \"builtin:sphere\"\nsegments = 128\nscale = 2.0\n\
         position = [-8.0, 0.0, -14.0]\nalbedo = [0.6, 0.5, 0.4]\n\
         motion = { kind = \"accelerated\", acceleration = [0.03, 0.0, 0.0] }\n\
         spin = { axis = [0.3, 1.0, 0.0], period = 16.0 }\n",
    );
    let a = crate::trace::trace_and_preview(&plan, 12, [160, 90]);
    assert!(a.object_pixels > 600, "{a:?}");
    assert!(a.coverage_mismatch < 0.01, "{a:?}");
    assert!(a.luminance_error_mean < 0.005, "{a:?}");
    // Without its spin the tracer draws another picture (the rim's D): the test sees the turn.
    let mut desc = plan.scene.clone();
    desc.objects[0].spin = None;
    let still = plan_meshes(desc, vec![Builtin::Sphere.mesh(128).unwrap()]);
    let tracer = relexport::trace::Tracer::new(
        &still,
        &relexport::trace::TraceOptions {
            size: Some([160, 90]),
            ..Default::default()
        },
    )
    .unwrap();
    let raster = relexport_exporters::preview::render(
        &plan,
        None,
        12,
        &relexport_exporters::preview::PreviewOptions {
            size: Some([160, 90]),
            ..Default::default()
        },
    );
    let turned = relexport::trace::agreement(&tracer.trace(12, &|| {}), &raster);
    assert!(
        turned.luminance_error_mean > 20.0 * a.luminance_error_mean.max(1e-4),
        "{turned:?} against {a:?}"
    );
}
