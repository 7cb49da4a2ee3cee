//! Physics against closed forms, published values and independent routes.

use crate::common::*;
use glam::DVec3;
use relexport::kinematics::{Beta, Boost, Event};
use relexport::lightcone::retarded_offset_rest_frame;
use relexport::mesh::Mesh;
use std::time::{Duration, Instant};

fn observer_at_rest(frames: &str) -> String {
    format!("[time]\n{frames}\n[observer]\nposition = [0.0, 0.0, 0.0]\n")
}

fn object(position: DVec3, velocity: DVec3) -> String {
    format!(
        "[[object]]\nname = \"o\"\nmesh = \"builtin:cube\"\nposition = {:?}\nvelocity = {:?}\n",
        position.to_array(),
        velocity.to_array()
    )
}

#[test]
fn betts_point_approaching_at_half_c_is_seen_twice_as_far() {
    // Betts (1998): a point 2 light-seconds away approaching at 0.5c is seen 4 light-seconds away.
    // Checked with c = 1 and with c = 3 length units per time unit (2 ls = 6 units).
    for c in [1.0, 3.0] {
        let text = format!(
            "c = {c}\n{}{}",
            observer_at_rest("start = 0.0\nframes = 1"),
            object(DVec3::new(0.0, 0.0, -2.0 * c), DVec3::new(0.0, 0.0, 0.5))
        );
        let p = plan_with(&text, vec![speck(1e-9)]);
        let f = p.frame(0);
        let o = &f.objects[0];
        assert!(
            rel(o.positions[0].z, -4.0 * c) < 1e-14,
            "{:?}",
            o.positions[0]
        );
        assert!(
            rel(o.light_time[0], 4.0) < 1e-14,
            "light time {}",
            o.light_time[0]
        );
        // Doppler factor of head-on approach at 0.5c: √3.
        assert!(rel(o.doppler[0], 3f64.sqrt()) < 1e-14);
    }
}

#[test]
fn betts_clock_approaching_at_08c_runs_three_times_fast() {
    // Betts (1998): a clock one light-hour away approaching at 0.8c has D = 3 and appears to run
    // 3× fast. Both for a moving clock and for an observer moving towards a clock at rest.
    let cases = [
        (DVec3::ZERO, DVec3::new(0.0, 0.0, 0.8)),
        (DVec3::new(0.0, 0.0, -0.8), DVec3::ZERO),
    ];
    for (observer_velocity, clock_velocity) in cases {
        let text = format!(
            "[time]\nstart = 0.0\nend = 0.1\nframes = 2\n[observer]\nvelocity = {:?}\n{}",
            observer_velocity.to_array(),
            object(DVec3::new(0.0, 0.0, -1.0), clock_velocity)
        );
        let p = plan_with(&text, vec![speck(1e-9)]);
        let (f0, f1) = (p.frame(0), p.frame(1));
        assert!(
            rel(f0.objects[0].doppler[0], 3.0) < 1e-12,
            "D = {}",
            f0.objects[0].doppler[0]
        );
        let rate = (f1.objects[0].clock[0] - f0.objects[0].clock[0]) / 0.1;
        assert!(rel(rate, 3.0) < 1e-9, "clock rate {rate}");
    }
}

#[test]
fn doppler_at_06c_head_on_receding_and_transverse() {
    let beta = 0.6;
    let cases = [
        // approaching head-on: √((1+β)/(1−β)) = 2
        (DVec3::new(0.0, 0.0, -5.0), DVec3::new(0.0, 0.0, beta), 2.0),
        // receding: 0.5
        (DVec3::new(0.0, 0.0, -5.0), DVec3::new(0.0, 0.0, -beta), 0.5),
        // seen at 90° to its motion (emission position straight ahead): 1/γ = 0.8
        (DVec3::new(6.0, 0.0, -10.0), DVec3::new(beta, 0.0, 0.0), 0.8),
    ];
    for (position, velocity, expected) in cases {
        let text = format!(
            "{}{}",
            observer_at_rest("frames = 1"),
            object(position, velocity)
        );
        let f = plan_with(&text, vec![speck(1e-12)]).frame(0);
        let o = &f.objects[0];
        assert!(
            rel(o.doppler[0], expected) < 1e-12,
            "{velocity:?}: D = {}",
            o.doppler[0]
        );
    }
    // The transverse case really is seen straight ahead.
    let text = format!(
        "{}{}",
        observer_at_rest("frames = 1"),
        object(DVec3::new(6.0, 0.0, -10.0), DVec3::new(beta, 0.0, 0.0))
    );
    let f = plan_with(&text, vec![speck(1e-12)]).frame(0);
    assert!((f.objects[0].positions[0] - DVec3::new(0.0, 0.0, -10.0)).length() < 1e-12);
}

#[test]
fn boost_matrix_entries_and_gamma() {
    let b = Boost::new(Beta::new(DVec3::new(0.6, 0.0, 0.0)).unwrap());
    assert!((b.lorentz_factor() - 1.25).abs() < 1e-15);
    let m = b.matrix();
    assert!((m.entry(0, 1) + 0.75).abs() < 1e-15 && (m.entry(1, 0) + 0.75).abs() < 1e-15);
    assert!((m.entry(1, 1) - 1.25).abs() < 1e-15);
    let b = Beta::new(DVec3::new(0.5, 0.5, 0.5)).unwrap();
    assert!((b.lorentz_factor() - 2.0).abs() < 1e-15);
}

#[test]
fn wigner_rotation_of_two_perpendicular_boosts() {
    // 0.6 along x, then 0.6 along y: a boost with γ = 1.5625 and β = (0.6, 0.48, 0), followed by
    // a rotation of atan(γ₁γ₂β₁β₂/(γ₁+γ₂)) = 12.6804° about z.
    let bx = Boost::new(Beta::new(DVec3::new(0.6, 0.0, 0.0)).unwrap()).matrix();
    let by = Boost::new(Beta::new(DVec3::new(0.0, 0.6, 0.0)).unwrap()).matrix();
    let total = by.then_after(&bx);
    assert!((total.entry(0, 0) - 1.5625).abs() < 1e-14);
    let (beta, r) = total.decompose().unwrap();
    assert!(
        (beta.vector() - DVec3::new(0.6, 0.48, 0.0)).length() < 1e-14,
        "{beta:?}"
    );
    assert!((beta.lorentz_factor() - 1.5625).abs() < 1e-13);
    // Not the Galilean sum, and not the composed contraction.
    assert!((beta.speed() - (0.6f64.hypot(0.6))).abs() > 0.07);
    let angle = ((r.x_axis.x + r.y_axis.y + r.z_axis.z - 1.0) / 2.0)
        .acos()
        .to_degrees();
    assert!((angle - 12.6804).abs() < 1e-4, "Wigner angle {angle}");
    // A rotation about z only.
    assert!((r.z_axis - DVec3::Z).length() < 1e-14);
    let expected = (1.25f64 * 1.25 * 0.36 / 2.5).atan().to_degrees();
    assert!((angle - expected).abs() < 1e-10);
}

#[test]
fn terrell_cube_front_face_and_trailing_face_widths() {
    // A cube of side L = 2 passes at β = 0.6, seen at 90° from far away (R = 10⁴ L): the face
    // towards the observer appears L/γ = 0.8 L wide, the trailing face βL = 0.6 L, beside it.
    let r = 2.0e4;
    let beta = 0.6;
    let text = format!(
        "{}{}",
        observer_at_rest("frames = 1"),
        object(DVec3::new(beta * r, 0.0, -r), DVec3::new(beta, 0.0, 0.0))
    );
    let mesh = cube();
    let p = plan_with(&text, vec![mesh.clone()]);
    let f = p.frame(0);
    let pos = &f.objects[0].positions;
    let extent = |pred: &dyn Fn(DVec3) -> bool| {
        let xs: Vec<f64> = mesh
            .positions
            .iter()
            .zip(pos.iter())
            .filter(|(rest, _)| pred(**rest))
            .map(|(_, p)| p.x)
            .collect();
        let lo = xs.iter().cloned().fold(f64::INFINITY, f64::min);
        let hi = xs.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
        (lo, hi)
    };
    let (f_lo, f_hi) = extent(&|v| v.z == 1.0);
    let (t_lo, t_hi) = extent(&|v| v.x == -1.0);
    let l = 2.0;
    let tol = 1e-3 * l;
    assert!(
        (f_hi - f_lo - 0.8 * l).abs() < tol,
        "front face {}",
        f_hi - f_lo
    );
    assert!(
        (t_hi - t_lo - 0.6 * l).abs() < tol,
        "trailing face {}",
        t_hi - t_lo
    );
    assert!(
        (t_hi - f_lo).abs() < tol,
        "trailing face sits beside the front face"
    );
}

#[test]
fn rod_apparent_length_follows_the_aberration_formula() {
    // A rod of rest length L along its motion, far away, seen at apparent angle θ between its
    // velocity and the direction from the rod to the observer: apparent length L/(γ(1 − β cos θ)).
    let (l, r, beta) = (2.0, 2.0e5, 0.8);
    let gamma = 1.0 / (1.0f64 - beta * beta).sqrt();
    let mut rod = cube();
    rod.transform_positions(|p| p * DVec3::new(1.0, 1e-6, 1e-6));
    let a = vertex_at(&rod, DVec3::new(-1.0, 1e-6, 1e-6));
    let b = vertex_at(&rod, DVec3::new(1.0, 1e-6, 1e-6));
    for theta_deg in [20.0f64, 45.0, 90.0, 135.0, 160.0] {
        let t = theta_deg.to_radians();
        let to_observer = DVec3::new(t.cos(), 0.0, t.sin());
        let emission = -r * to_observer;
        let position = emission + DVec3::new(beta * r, 0.0, 0.0);
        let text = format!(
            "{}{}",
            observer_at_rest("frames = 1"),
            object(position, DVec3::new(beta, 0.0, 0.0))
        );
        let f = plan_with(&text, vec![rod.clone()]).frame(0);
        let pos = &f.objects[0].positions;
        let seen = (pos[b] - pos[a]).length();
        let expected = l / (gamma * (1.0 - beta * t.cos()));
        assert!(
            rel(seen, expected) < 1e-4,
            "θ = {theta_deg}°: {seen} vs {expected}"
        );
    }
}

#[test]
fn penrose_sphere_outline_is_a_circle() {
    // The rest-frame tangent circle of the sphere as seen from the observation event (points r
    // with (x_o' − r)·r = 0) must map to a circle on the observer's sky at any velocity.
    for velocity in [
        DVec3::new(0.9, 0.0, 0.0),
        DVec3::new(0.5, 0.3, 0.7),
        DVec3::new(0.0, 0.0, 0.99),
    ] {
        let position = DVec3::new(-4.0, 1.0, -9.0);
        let beta = Beta::new(velocity).unwrap();
        let boost = Boost::new(beta);
        // Observation event (0, 0); the rest frame's origin is the event (0, position).
        let xo = boost.apply(Event::new(0.0, -position)).x;
        let d = xo.length();
        let c = xo / d;
        let u = c.any_orthonormal_vector();
        let v = c.cross(u);
        let n = 90;
        let mut positions: Vec<DVec3> = (0..n)
            .map(|i| {
                let phi = std::f64::consts::TAU * i as f64 / n as f64;
                c / d + (1.0 - 1.0 / (d * d)).sqrt() * (phi.cos() * u + phi.sin() * v)
            })
            .collect();
        positions.push(-c);
        let triangles = std::sync::Arc::new(
            (0..n as u32)
                .map(|i| [i, (i + 1) % n as u32, n as u32])
                .collect(),
        );
        let mesh = Mesh {
            positions,
            colors: None,
            normals: None,
            triangles,
            ..Mesh::default()
        };
        let text = format!(
            "{}{}",
            observer_at_rest("frames = 1"),
            object(position, velocity)
        );
        let f = plan_with(&text, vec![mesh]).frame(0);
        let dirs: Vec<DVec3> = f.objects[0].positions[..n]
            .iter()
            .map(|p| p.normalize())
            .collect();
        // Points of the unit sphere lie on one circle iff they are coplanar.
        let m = (dirs[n / 3] - dirs[0])
            .cross(dirs[2 * n / 3] - dirs[0])
            .normalize();
        let k = m.dot(dirs[0]);
        let worst = dirs
            .iter()
            .map(|p| (m.dot(*p) - k).abs())
            .fold(0.0, f64::max);
        assert!(
            worst < 1e-9,
            "β = {velocity:?}: outline off its circle by {worst}"
        );
        // And the circle is not the rest-frame one: aberration moved and resized it.
        let rest_radius = (1.0 / d).asin();
        let seen_radius = k.acos();
        assert!(
            (seen_radius - rest_radius).abs() > 1e-3,
            "{seen_radius} {rest_radius}"
        );
    }
}

#[test]
fn measured_picture_contracts_along_the_relative_motion() {
    // light_delay = false: the simultaneous picture. A static cube seen by an observer moving at
    // 0.8c is contracted by 1/γ = 0.6 along the motion; a moving cube with contraction off keeps
    // its rest length.
    let cases = [
        (
            "contraction = true",
            DVec3::new(-0.8, 0.0, 0.0),
            DVec3::ZERO,
            1.2,
        ),
        (
            "contraction = true",
            DVec3::ZERO,
            DVec3::new(0.8, 0.0, 0.0),
            1.2,
        ),
        (
            "contraction = false",
            DVec3::ZERO,
            DVec3::new(0.8, 0.0, 0.0),
            2.0,
        ),
    ];
    for (contraction, observer_velocity, velocity, expected) in cases {
        let text = format!(
            "[time]\nframes = 1\n[observer]\nvelocity = {:?}\n[effects]\nlight_delay = false\n{contraction}\n{}",
            observer_velocity.to_array(),
            object(DVec3::new(0.0, 0.0, -10.0), velocity)
        );
        let f = plan(&text).frame(0);
        let xs: Vec<f64> = f.objects[0].positions.iter().map(|p| p.x).collect();
        let width = xs.iter().cloned().fold(f64::NEG_INFINITY, f64::max)
            - xs.iter().cloned().fold(f64::INFINITY, f64::min);
        assert!(
            (width - expected).abs() < 1e-12,
            "{contraction} {velocity:?}: {width}"
        );
        assert!(f.objects[0].light_time.iter().all(|&t| t == 0.0));
    }
}

#[test]
fn object_comoving_with_the_observer_is_static_and_its_clock_keeps_time() {
    let v = DVec3::new(0.3, -0.5, 0.6);
    let text = format!(
        "[time]\nstart = 1.0\nend = 5.0\nframes = 3\n[observer]\nposition = [1.0, 2.0, 3.0]\nvelocity = {:?}\n{}",
        v.to_array(),
        object(DVec3::new(-4.0, 0.0, -7.0), v)
    );
    let p = plan(&text);
    assert!(p.objects[0].stages.static_relative);
    // In the common rest frame the separation is fixed: boost the world-time-0 displacement.
    let boost = Boost::new(Beta::new(v).unwrap());
    let sep = boost
        .apply(Event::new(0.0, DVec3::new(-5.0, -2.0, -10.0)))
        .x;
    let rest = cube();
    let frames: Vec<_> = (0..3).map(|k| p.frame(k)).collect();
    for f in &frames {
        for (i, x) in f.objects[0].positions.iter().enumerate() {
            assert!((*x - (sep + rest.positions[i])).length() < 1e-12);
            assert!((f.objects[0].doppler[i] - 1.0).abs() < 1e-14);
        }
    }
    for i in 0..rest.positions.len() {
        let dc = frames[2].objects[0].clock[i] - frames[0].objects[0].clock[i];
        assert!((dc - 4.0).abs() < 1e-12, "clock advanced {dc}");
    }
}

fn all_finite(f: &relexport::Frame) -> bool {
    f.objects.iter().all(|o| {
        o.positions.iter().all(|p| p.is_finite())
            && o.doppler.iter().all(|d| d.is_finite() && *d > 0.0)
            && o.clock.iter().all(|c| c.is_finite())
            && o.light_time.iter().all(|t| t.is_finite() && *t >= 0.0)
    })
}

#[test]
fn hard_cases_stay_finite_and_accurate() {
    let b = 1.0 - 1e-12;
    // Towards, away and across at β = 1 − 10⁻¹².
    let cases = [
        (DVec3::new(0.0, 0.0, b), ((1.0 + b) / (1.0 - b)).sqrt()),
        (DVec3::new(0.0, 0.0, -b), ((1.0 - b) / (1.0 + b)).sqrt()),
    ];
    for (velocity, expected) in cases {
        let text = format!(
            "{}{}",
            observer_at_rest("frames = 1"),
            object(DVec3::new(0.0, 0.0, -10.0), velocity)
        );
        let f = plan_with(&text, vec![speck(1e-9)]).frame(0);
        assert!(all_finite(&f));
        assert!(
            rel(f.objects[0].doppler[0], expected) < 1e-9,
            "{velocity:?}: {}",
            f.objects[0].doppler[0]
        );
    }
    let text = format!(
        "{}{}",
        observer_at_rest("frames = 1"),
        object(DVec3::new(10.0 * b, 0.0, -10.0), DVec3::new(b, 0.0, 0.0))
    );
    let f = plan_with(&text, vec![speck(1e-12)]).frame(0);
    assert!(all_finite(&f));
    let inv_gamma = ((1.0 - b) * (1.0 + b)).sqrt();
    assert!(
        rel(f.objects[0].doppler[0], inv_gamma) < 1e-3,
        "across: {}",
        f.objects[0].doppler[0]
    );
    // Full cubes (every vertex off-axis) at these speeds.
    for velocity in [
        DVec3::new(0.0, 0.0, b),
        DVec3::new(0.0, 0.0, -b),
        DVec3::new(b, 0.0, 0.0),
    ] {
        let text = format!(
            "{}{}",
            observer_at_rest("frames = 1"),
            object(DVec3::new(0.0, 0.0, -10.0), velocity)
        );
        assert!(all_finite(&plan(&text).frame(0)));
    }

    // Observer and object both at 0.99c in opposite directions, approaching head on: the Doppler
    // factors multiply, D = ((1+β)/(1−β)) = 199.
    let text = format!(
        "[time]\nframes = 1\n[observer]\nvelocity = [0.0, 0.0, -0.99]\n{}",
        object(DVec3::new(0.0, 0.0, -100.0), DVec3::new(0.0, 0.0, 0.99))
    );
    let f = plan_with(&text, vec![speck(1e-9)]).frame(0);
    assert!(all_finite(&f));
    assert!(
        rel(f.objects[0].doppler[0], 199.0) < 1e-9,
        "{}",
        f.objects[0].doppler[0]
    );

    // 10⁹ units away: null separation kept, light time = distance.
    for velocity in [DVec3::ZERO, DVec3::new(0.5, 0.2, 0.0)] {
        let text = format!(
            "{}{}",
            observer_at_rest("frames = 1"),
            object(DVec3::new(3.0, 0.0, -1e9), velocity)
        );
        let f = plan(&text).frame(0);
        assert!(all_finite(&f));
        for (x, t) in f.objects[0]
            .positions
            .iter()
            .zip(f.objects[0].light_time.iter())
        {
            assert!(rel(x.length(), *t) < 1e-12);
            assert!(*t > 0.9e9);
        }
    }

    // Vertices within 10⁻⁹ of the observer, static and passing through it.
    for velocity in [DVec3::ZERO, DVec3::new(0.9, 0.0, 0.0)] {
        let text = format!(
            "{}{}",
            observer_at_rest("frames = 1"),
            object(DVec3::new(1e-9, 0.0, 0.0), velocity)
        );
        let f = plan_with(&text, vec![speck(1e-10)]).frame(0);
        assert!(all_finite(&f));
        assert!(f.objects[0].positions.iter().all(|p| p.length() < 1e-8));
    }
    let text = format!(
        "{}{}",
        observer_at_rest("frames = 1"),
        object(DVec3::ZERO, DVec3::new(0.9, 0.0, 0.0))
    );
    assert!(all_finite(&plan_with(&text, vec![speck(1e-10)]).frame(0)));
}

#[test]
fn zero_velocity_reproduces_the_static_positions() {
    let text = "[time]\nstart = 3.0\nframes = 1\n[observer]\nposition = [0.5, 0.0, 0.25]\n\
                [[object]]\nname = \"o\"\nmesh = \"builtin:cube\"\nposition = [1.0, 2.0, -3.0]\n\
                rotation_deg = [10.0, 20.0, 30.0]\nscale = [1.0, 2.0, 3.0]\n";
    let p = plan(text);
    let f = p.frame(0);
    let rot = relexport::scene::euler_xyz_deg(DVec3::new(10.0, 20.0, 30.0));
    for (rest, seen) in cube().positions.iter().zip(f.objects[0].positions.iter()) {
        let world = DVec3::new(1.0, 2.0, -3.0) + rot * (*rest * DVec3::new(1.0, 2.0, 3.0));
        assert_eq!(*seen, world - DVec3::new(0.5, 0.0, 0.25));
    }
    assert!(f.objects[0].doppler.iter().all(|&d| d == 1.0));
    for (x, t) in f.objects[0]
        .positions
        .iter()
        .zip(f.objects[0].light_time.iter())
    {
        assert!(rel(*t, x.length()) < 1e-15);
    }
    for c in &f.objects[0].clock {
        // A static clock reads the world time of emission: 3 minus the light travel time.
        assert!(c.is_finite() && *c < 3.0);
    }
}

#[test]
fn closed_form_agrees_with_the_rest_frame_route_over_random_scenes() {
    // Property test, time-budgeted: for random observer and object velocities, positions,
    // orientations and times, every vertex's output matches the exact rest-frame route (emission
    // found in the object's rest frame, then boosted into the observer frame), and its Doppler
    // factor matches the rate at which its clock is seen to run.
    let budget = Duration::from_secs(3);
    let started = Instant::now();
    let mut rng = Rng(0x5eed_2026);
    let mut cases = 0;
    while cases < 20 || (started.elapsed() < budget && cases < 2000) {
        cases += 1;
        let vo = rng.ball(0.95);
        let v = rng.ball(0.95);
        let po = rng.ball(5.0);
        let p = rng.ball(50.0);
        let tau = rng.uniform(-20.0, 20.0);
        let rot = DVec3::new(
            rng.uniform(0.0, 360.0),
            rng.uniform(0.0, 360.0),
            rng.uniform(0.0, 360.0),
        );
        let h = 1e-4;
        let text = format!(
            "[time]\nstart = {}\nend = {}\nframes = 3\n[observer]\nposition = {:?}\nvelocity = {:?}\n\
             [[object]]\nname = \"o\"\nmesh = \"builtin:cube\"\nposition = {:?}\nvelocity = {:?}\nrotation_deg = {:?}\n",
            tau - h,
            tau + h,
            po.to_array(),
            vo.to_array(),
            p.to_array(),
            v.to_array(),
            rot.to_array()
        );
        let plan = plan(&text);
        let (before, now, after) = (plan.frame(0), plan.frame(1), plan.frame(2));
        assert!((now.observer_time - tau).abs() < 1e-12);
        let beta_o = Beta::new(vo).unwrap();
        let beta = Beta::new(v).unwrap();
        let obs_boost = Boost::new(beta_o);
        let e_o = Event::new(
            beta_o.lorentz_factor() * tau,
            po + vo * beta_o.lorentz_factor() * tau,
        );
        let rotation = relexport::scene::euler_xyz_deg(rot);
        for (i, rest) in cube().positions.iter().enumerate() {
            let r = rotation * *rest;
            let e = retarded_offset_rest_frame(e_o, Event::new(0.0, p), Boost::new(beta), r);
            let rel_event = obs_boost.apply(e.minus(e_o));
            let seen = now.objects[0].positions[i];
            let scale = rel_event.x.length().max(1.0);
            assert!(
                (seen - rel_event.x).length() < 1e-9 * scale,
                "case {cases} vertex {i}: {seen:?} vs {:?}",
                rel_event.x
            );
            assert!((now.objects[0].light_time[i] + rel_event.t).abs() < 1e-9 * scale);
            let clock = Boost::new(beta).apply(e.minus(Event::new(0.0, p))).t;
            assert!((now.objects[0].clock[i] - clock).abs() < 1e-9 * scale.max(tau.abs()));
            let rate = (after.objects[0].clock[i] - before.objects[0].clock[i]) / (2.0 * h);
            let d = now.objects[0].doppler[i];
            assert!(
                rel(rate, d) < 1e-5,
                "case {cases} vertex {i}: clock rate {rate} vs D {d}"
            );
        }
    }
}
