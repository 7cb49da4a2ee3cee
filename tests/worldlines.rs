//! General world lines through the whole pipeline: hyperbolic motion against its closed form,
//! keyframes on an inertial path against the inertial answer, the solver at γ = 10⁶, the bent
//! clock hand, and what is refused at load.

use crate::common::*;
use glam::DVec3;
use relexport::kinematics::Event;
use relexport::lightcone::{retarded_time, SolveStatus};

/// A tiny object (a speck near its origin) accelerating along −z away from the observer.
fn rocket(alpha: f64, start: f64) -> String {
    format!(
        r#"
name = "rocket"
[time]
start = 0.0
end = 40.0
frames = 5
[observer]
fov_deg = 60.0
resolution = [64, 64]
[accuracy]
subdivide = false
[[object]]
name = "rocket"
mesh = "builtin:cube"
segments = 1
scale = 0.001
position = [0.0, 0.0, -5.0]
motion = {{ kind = "accelerated", acceleration = [0.0, 0.0, -{alpha}], start_velocity = [0.0, 0.0, -{start}] }}
emission = {{ blackbody_k = 5000, radiance = 1.0 }}
"#
    )
}

#[test]
fn receding_rocket_matches_hyperbolic_motion() {
    let alpha = 0.2;
    let plan = plan(&rocket(alpha, 0.0));
    for k in 0..5 {
        let f = plan.frame(k);
        let t_o = plan.scene.time.observer_time(k);
        // Independently: at rest at z = −5 until t = 0, then the hyperbola
        // z(t) = −5 − (√(1 + α²t²) − 1)/α; the emission time by bisection on t_o − t = |z(t)|,
        // then β = αt/√(1 + α²t²) away from the observer and D = √((1 − β)/(1 + β)).
        let z = |t: f64| -5.0 - ((1.0 + (alpha * t.max(0.0)).powi(2)).sqrt() - 1.0) / alpha;
        let (mut lo, mut hi) = (-100.0, t_o);
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if t_o - mid - z(mid).abs() > 0.0 {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        let te = 0.5 * (lo + hi);
        let beta = if te > 0.0 {
            alpha * te / (1.0 + (alpha * te).powi(2)).sqrt()
        } else {
            0.0
        };
        let d_expected = ((1.0 - beta) / (1.0 + beta)).sqrt();
        let tau_expected = if te > 0.0 {
            (alpha * te).asinh() / alpha
        } else {
            te
        };
        // The vertex nearest the origin stands for the reference point (the cube is 2 mm).
        let o = &f.objects[0];
        let mean_d: f64 = o.doppler.iter().sum::<f64>() / o.doppler.len() as f64;
        let mean_z: f64 = o.positions.iter().map(|p| p.z).sum::<f64>() / o.positions.len() as f64;
        let mean_clock: f64 = o.clock.iter().sum::<f64>() / o.clock.len() as f64;
        assert!(
            rel(mean_d, d_expected) < 1e-5,
            "frame {k}: D {mean_d} vs {d_expected}"
        );
        assert!(
            (mean_z - z(te)).abs() < 1e-5,
            "frame {k}: z {mean_z} vs {}",
            z(te)
        );
        assert!(
            (mean_clock - tau_expected).abs() < 1e-5,
            "frame {k}: τ {mean_clock} vs {tau_expected}"
        );
        assert_eq!(f.unconverged, 0);
    }
    // The red shift grows and the clock slows: D falls frame by frame.
    let ds: Vec<f64> = (0..5)
        .map(|k| plan.frame(k).objects[0].doppler[0])
        .collect();
    assert!(ds.windows(2).all(|w| w[1] < w[0]), "{ds:?}");
}

#[test]
fn keyframes_on_an_inertial_path_give_the_inertial_answer() {
    let inertial = r#"
name = "k"
[time]
start = 0.0
end = 6.0
frames = 4
[observer]
fov_deg = 60.0
resolution = [64, 64]
velocity = [0.0, 0.0, -0.3]
[accuracy]
subdivide = false
[[object]]
name = "box"
mesh = "builtin:cube"
segments = 2
position = [-3.0, 0.5, -8.0]
velocity = [0.6, 0.0, 0.2]
"#;
    let keys: Vec<String> = [-40.0, -10.0, 0.0, 3.0, 20.0]
        .iter()
        .map(|t: &f64| format!("[{t}, {}, 0.5, {}]", -3.0 + 0.6 * t, -8.0 + 0.2 * t))
        .collect();
    let keyed = inertial
        .replace(
            "position = [-3.0, 0.5, -8.0]\nvelocity = [0.6, 0.0, 0.2]\n",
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
    for k in 0..4 {
        let (fa, fb) = (a.frame(k), b.frame(k));
        assert_eq!(fb.unconverged, 0);
        let (oa, ob) = (&fa.objects[0], &fb.objects[0]);
        for i in 0..oa.positions.len() {
            assert!(
                (oa.positions[i] - ob.positions[i]).length() < 1e-9,
                "frame {k} vertex {i}"
            );
            assert!(rel(ob.doppler[i], oa.doppler[i]) < 1e-9);
            assert!((oa.clock[i] - ob.clock[i]).abs() < 1e-9);
            assert!((oa.light_time[i] - ob.light_time[i]).abs() < 1e-9);
        }
    }
}

#[test]
fn the_solver_converges_quickly_up_to_gamma_a_million() {
    // Hyperbolic motion from rest, α = 1: γ(t) = √(1 + t²), so at t = 10⁶ γ ≈ 10⁶. Observe the
    // point both from behind (it recedes) and from ahead (it approaches, the hard case).
    let h = relexport::kinematics::Hyperbolic::new(
        DVec3::ZERO,
        DVec3::X,
        relexport::Beta::new(DVec3::ZERO).unwrap(),
    )
    .unwrap();
    for (x_o, t_o) in [(-10.0, 1e6), (2e6, 1e6 + 10.0), (1e3, 1e6)] {
        let s = retarded_time(Event::new(t_o, DVec3::new(x_o, 0.0, 0.0)), |t| {
            let p = h.point(DVec3::ZERO, t);
            (p.position, p.velocity)
        });
        assert_eq!(s.status, SolveStatus::Converged, "x_o = {x_o}");
        assert!(s.iterations <= 60, "{} iterations", s.iterations);
        let p = h.point(DVec3::ZERO, s.t);
        let residual = (t_o - s.t) - (p.position.x - x_o).abs();
        assert!(residual.abs() <= 1e-9 * t_o, "residual {residual}");
    }
}

#[test]
fn a_clock_hand_seen_edge_on_lags_by_the_light_travel_difference() {
    // A clock face at rest 20 in front of the observer, seen edge-on (its face in the x-z plane,
    // the hand turning about +y once every 20 time units), observed at t = 50.
    let text = r#"
name = "clock"
[time]
start = 50.0
end = 50.0
frames = 1
[observer]
fov_deg = 40.0
resolution = [64, 64]
[ambient]
intensity = 0.0
[accuracy]
subdivide = false
[[object]]
name = "face"
mesh = "builtin:plane"
segments = 80
scale = [4.0, 1.0, 4.0]
position = [0.0, 0.0, -20.0]
albedo = [0.0, 0.0, 0.0]
[[object.pattern]]
length = 4.0
width = 0.3
period = 20.0
emission = { blackbody_k = 3000, radiance = 1.0 }
"#;
    let plan = plan(text);
    let f = plan.frame(0);
    let o = &f.objects[0];
    let rest = plan.objects[0].rest_positions();
    let omega = std::f64::consts::TAU / 20.0;
    for (i, r) in rest.iter().enumerate() {
        // Hand-computed: the clock at rest point r reads t_o minus its distance to the observer.
        let seen_at = 50.0 - (DVec3::new(0.0, 0.0, -20.0) + *r).length();
        assert!((o.clock[i] - seen_at).abs() < 1e-9, "vertex {i}");
        // Lit exactly where the hand was when that light left.
        let angle = omega * seen_at;
        let u = DVec3::new(angle.cos(), 0.0, -angle.sin()); // e1 = y × z = x, e2 = y × x = −z
        let along = r.dot(u);
        let across = (*r - u * along).length();
        let lit = (0.0..=4.0).contains(&along) && across <= 0.15;
        assert_eq!(o.rgb_hdr[i].length() > 0.0, lit, "vertex {i} at {r}");
    }
    // The far tip (4 behind the centre) is seen 4 time units earlier than the centre: its hand
    // angle lags by ω · 4 = 1.2566 rad, so the hand looks bent.
    let centre = rest.iter().position(|r| r.length() < 1e-9).unwrap();
    let far = rest
        .iter()
        .position(|r| (*r - DVec3::new(0.0, 0.0, -4.0)).length() < 1e-9)
        .unwrap();
    let lag = omega * (o.clock[centre] - o.clock[far]);
    assert!((lag - omega * 4.0).abs() < 1e-3, "lag {lag}");
}

#[test]
fn bad_motions_are_refused_at_load_with_the_object_and_time() {
    let cases = [
        (
            r#"motion = { kind = "keyframes", keys = [[0, 0, 0, -5], [1, 0.5, 0, -5], [2, 2.5, 0, -5]] }"#,
            "not below c",
        ),
        (
            r#"motion = { kind = "keyframes", keys = [[0, 0, 0, -5]] }"#,
            "at least two",
        ),
        (
            r#"motion = { kind = "accelerated", acceleration = [1, 0, 0], start_velocity = [0, 0.5, 0] }"#,
            "parallel",
        ),
        (r#"motion = { kind = "wobbly" }"#, "not one of"),
        (r#"motion = { kind = "accelerated" }"#, "needs acceleration"),
    ];
    for (motion, word) in cases {
        let text = format!(
            r#"
name = "bad"
[time]
start = 0.0
end = 1.0
frames = 2
[[object]]
name = "mover"
mesh = "builtin:cube"
{motion}
"#
        );
        let (o, out) = export_text("bad-motion", &text, &[]);
        assert_eq!(o.status.code(), Some(1), "{motion}");
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(
            err.contains("object \"mover\"") && err.contains(word),
            "{motion}: {err}"
        );
        assert!(err.contains("scene.toml:"), "{err}");
        assert!(!out.exists());
    }
    // A body longer than c²/a cannot accelerate rigidly: refused, naming the object.
    let text = r#"
name = "long"
[time]
start = 0.0
end = 1.0
frames = 2
[[object]]
name = "train"
mesh = "builtin:cube"
scale = [1.0, 1.0, 10.0]
motion = { kind = "accelerated", acceleration = [0.0, 0.0, -0.5] }
"#;
    let (o, out) = export_text("bad-motion", text, &[]);
    assert_eq!(o.status.code(), Some(1));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("\"train\"") && err.contains("Rindler"),
        "{err}"
    );
    assert!(!out.exists());
}

/// A point accelerating from rest at the origin along +x with proper acceleration 1 (L = 1/α =
/// 1, x(t) = √(1 + t²) − 1), seen by an observer at rest on the x axis at `x_o` at time `t_o`:
/// the Doppler factor of the origin vertex. Its closed form comes from the null coordinates of
/// the hyperbola, (x + 1 − t)(x + 1 + t) = 1: light received from behind the observer's back
/// (receding) was emitted where x + 1 + t = t_o + 1 + x_o =: A, and D = 1/A; light received
/// head-on (approaching) was emitted where x + 1 − t = x_o + 1 − t_o =: B, and D = 1/B.
fn hyperbolic_doppler(x_o: f64, t_o: f64) -> f64 {
    doppler_at_reference_point(
        "{ kind = \"accelerated\", acceleration = [1.0, 0.0, 0.0] }",
        x_o,
        t_o,
    )
}

/// D at observer time `t_o` of the vertex at the reference point of a speck moving with
/// `motion`, seen by an observer at rest on the x axis at `x_o`.
fn doppler_at_reference_point(motion: &str, x_o: f64, t_o: f64) -> f64 {
    let text = format!(
        "[time]\nstart = {t_o:e}\nend = {t_o:e}\nframes = 1\n[observer]\nposition = [{x_o:e}, 0.0, 0.0]\n\
         [accuracy]\nsubdivide = false\n[effects]\ndoppler = false\nsearchlight = false\n\
         [[object]]\nname = \"p\"\nmesh = \"builtin:cube\"\nmotion = {motion}\n"
    );
    // A speck with a corner at the reference point: rest offset 0.
    let plan = plan_with(&text, vec![speck(1e-6)]);
    let corner = plan.objects[0]
        .rest_positions()
        .iter()
        .position(|p| p.length() < 1e-12)
        .expect("a vertex at the reference point");
    plan.frame(0).objects[0].doppler[corner]
}

#[test]
fn doppler_of_a_receding_hyperbolic_source_is_exact_up_to_gamma_a_million() {
    // Observer 1 behind the start; at t_o the light left at γ ≈ t_o/2.
    for t_o in [2e2, 2e4, 2e6] {
        let x_o = -1.0;
        let a = t_o + 1.0 + x_o;
        let exact = 1.0 / a;
        let d = hyperbolic_doppler(x_o, t_o);
        assert!(
            rel(d, exact) < 1e-6,
            "t_o = {t_o}: D = {d:e}, exact {exact:e}, rel {:e}",
            rel(d, exact)
        );
    }
}

#[test]
fn doppler_of_an_approaching_hyperbolic_source_is_exact_up_to_gamma_a_million() {
    // Observer far ahead; light emitted at γ ≈ 1/(2B) arrives at t_o = x_o + 1 − B.
    for gamma in [1e2, 1e4, 1e6] {
        let x_o = 4.0 * gamma;
        let b_wanted = 1.0 / (2.0 * gamma);
        let t_o = x_o + 1.0 - b_wanted;
        // B from the times as the scene holds them (the subtraction is exact: Sterbenz).
        let b = (x_o + 1.0) - t_o;
        let exact = 1.0 / b;
        let d = hyperbolic_doppler(x_o, t_o);
        assert!(
            rel(d, exact) < 1e-6,
            "γ ≈ {gamma}: D = {d:e}, exact {exact:e}, rel {:e}",
            rel(d, exact)
        );
    }
}

#[test]
fn the_closed_form_on_the_hyperbola_agrees_with_the_general_solve() {
    // Off-axis observers and rest offsets, moving observers' events, γ up to ~100 where the
    // general solve is accurate: the two independent methods agree.
    use relexport::kinematics::{Beta, Hyperbolic, Motion};
    use relexport::lightcone::hyperbolic_retarded_time;
    let mut rng = Rng(99);
    let mut compared = 0;
    for _ in 0..2000 {
        let dir = rng.ball(1.0).normalize_or(DVec3::X);
        let start = Beta::new(dir * rng.uniform(-0.9, 0.9)).unwrap();
        let h = Hyperbolic::new(rng.ball(5.0), dir * rng.uniform(0.05, 2.0), start).unwrap();
        let r = rng.ball(0.3);
        let e_o = Event::new(rng.uniform(0.0, 60.0), rng.ball(30.0));
        let Some(t) = hyperbolic_retarded_time(&h, r, e_o) else {
            continue;
        };
        let motion = Motion::Accelerated(h);
        let general = retarded_time(e_o, |t| {
            let p = motion.point(r, t, true);
            (p.position, p.velocity)
        });
        assert_eq!(general.status, SolveStatus::Converged);
        let scale = (e_o.t - t).abs().max(1.0);
        assert!(
            (general.t - t).abs() <= 1e-9 * scale,
            "closed form {t}, general {}",
            general.t
        );
        // And it is on the past light cone.
        let p = motion.point(r, t, true);
        let miss = (e_o.t - t) - (e_o.x - p.position).length();
        assert!(miss.abs() <= 1e-9 * scale, "residual {miss}");
        compared += 1;
    }
    assert!(compared > 1000, "{compared} cases compared");
}

/// A keyframed point on the x axis through (0, 0) and (T, L) with L = T(1 − δ) (a straight
/// path at speed L/T), seen by an observer at rest on the axis at `x_o` at time `t_o`: D of the
/// vertex at the reference point.
fn keyframed_doppler(t_key: f64, l_key: f64, x_o: f64, t_o: f64) -> f64 {
    let motion = format!(
        "{{ kind = \"keyframes\", keys = [[0.0, 0.0, 0.0, 0.0], [{t_key:e}, {l_key:e}, 0.0, 0.0]] }}"
    );
    doppler_at_reference_point(&motion, x_o, t_o)
}

#[test]
fn doppler_of_keyframed_sources_near_c_is_exact_receding_and_approaching() {
    // Speed v = L/T with 1 − v = (T − L)/T (the subtraction exact): D = √((T ∓ L)/(T ± L)).
    // T = 1.1 makes L/T inexact in f64: a velocity formed in f64 would leave 1 − v with only
    // three significant digits at γ = 10⁶.
    for gamma in [1e2, 1e4, 1e6] {
        let t_key = 1.1;
        let l_key = 1.1 * (1.0 - 1.0 / (2.0 * gamma * gamma));
        let (plus, minus) = (t_key + l_key, t_key - l_key);
        // Receding: the observer behind the start, light emitted after the first key.
        let d = keyframed_doppler(t_key, l_key, -1.0, 10.0);
        let exact = (minus / plus).sqrt();
        assert!(
            rel(d, exact) < 1e-6,
            "receding γ ≈ {gamma}: D {d:e} exact {exact:e} rel {:e}",
            rel(d, exact)
        );
        // Approaching: the observer far ahead.
        let d = keyframed_doppler(t_key, l_key, 1e3, 1e3 - 1e-3);
        let exact = (plus / minus).sqrt();
        assert!(
            rel(d, exact) < 1e-6,
            "approaching γ ≈ {gamma}: D {d:e} exact {exact:e} rel {:e}",
            rel(d, exact)
        );
    }
}

#[test]
fn a_start_velocity_parallel_in_single_precision_is_accepted_as_parallel() {
    // Blender's (0.12, 0.3, 0) and (0.08, 0.2, 0), each component rounded to f32 as Blender
    // stores it: parallel only to ~10⁻⁷. Accepted, with frames equal to the exactly parallel
    // motion's to single precision; a component across the acceleration of 10⁻⁵ of the speed
    // is still refused.
    let scene = |acceleration: [f64; 3], start: [f64; 3]| {
        format!(
            "[time]\nstart = 2.0\nend = 6.0\nframes = 3\n[accuracy]\nsubdivide = false\n\
             [[object]]\nname = \"ship\"\nmesh = \"builtin:sphere\"\nsegments = 16\n\
             position = [-3.0, 0.0, -12.0]\nemission = {{ blackbody_k = 5000 }}\n\
             motion = {{ kind = \"accelerated\", acceleration = {acceleration:?}, \
             start_velocity = {start:?} }}\n"
        )
    };
    let single = |x: f64| f64::from(x as f32);
    let exact = plan(&scene([0.12, 0.3, 0.0], [0.08, 0.2, 0.0]));
    let rounded = plan(&scene(
        [single(0.12), single(0.3), 0.0],
        [single(0.08), single(0.2), 0.0],
    ));
    for k in 0..3 {
        let (a, b) = (exact.frame(k), rounded.frame(k));
        let (a, b) = (&a.objects[0], &b.objects[0]);
        for v in 0..a.positions.len() {
            assert!(
                (a.positions[v] - b.positions[v]).length() < 1e-5,
                "frame {k} vertex {v}"
            );
            assert!(
                rel(a.doppler[v], b.doppler[v]) < 1e-5,
                "frame {k} vertex {v}"
            );
        }
    }
    let desc = relexport::scene::parse(&scene([1.0, 0.0, 0.0], [0.3, 3e-6, 0.0]), "s.toml");
    let err = desc.map(|_| ()).unwrap_err().to_string();
    assert!(err.contains("parallel") && err.contains("s.toml:"), "{err}");
}
