//! Point lamps and shadows against closed forms computed here: a lamp's retarded position, its
//! Doppler factor and inverse-square-and-D_l² law, the blackbody at D·T, Lorentz invariance of
//! the light in the surface's frame, a pole's shadow cast by a lamp at 0.5c (Huira's case), an
//! occluder crossing a beam at 0.9c, a braking body lit in its instantaneous rest frame, and the
//! preview's shadow against the tracer's, its edge refined to the tolerance.

use crate::common::*;
use glam::DVec3;
use relexport::kinematics::{Beta, Boost, Event};
use relexport::shading::{rest_frame_light, Incidence};

/// A floor (the builtin plane, normal +Y, 20 × 20) at rest, the `lights` and `more` objects.
fn floor_scene(lights: &str, more: &str) -> String {
    format!(
        r#"
[effects]
shadows = true
[observer]
position = [0.0, 30.0, 30.0]
look = [0.0, -1.0, -1.0]
up = [0.0, 1.0, -1.0]
[accuracy]
subdivide = false
{lights}
[[object]]
name = "floor"
mesh = "builtin:plane"
segments = 4
scale = 10.0
albedo = [1.0, 1.0, 1.0]
{more}
"#
    )
}

/// The incidences of every light at world event `e` on a surface moving with `beta`, normal `n`,
/// of body `own` (at rest at the origin, so that `e.x` is the point's rest offset).
fn incidences(
    plan: &relexport::Plan,
    e: Event,
    beta: DVec3,
    n: DVec3,
    own: usize,
) -> Vec<Incidence> {
    let field = plan.light_field().expect("objects lit point by point");
    let mut out = vec![Incidence::DARK; field.len()];
    // The floor rests at the origin: a floor point's rest offset is its world position.
    let own = relexport::frame::Own {
        index: own,
        rest: e.x,
        turn: glam::DMat3::IDENTITY,
        facet: None,
    };
    field.incidences(e, Beta::new(beta).unwrap(), n, Some(own), &mut out);
    out
}

/// Δ = t_E − t_L ≥ 0 of a lamp moving with `v` that is at offset `p` from the surface point at
/// the surface's time: |p − v Δ| = Δ, the positive root of (1 − v²)Δ² + 2(p·v)Δ − p² = 0.
fn light_delay(p: DVec3, v: DVec3) -> f64 {
    let (b, a) = (p.dot(v), 1.0 - v.length_squared());
    (-b + (b * b + a * p.length_squared()).sqrt()) / a
}

#[test]
fn a_passing_lamp_lights_the_floor_from_where_its_retarded_position_says() {
    let beta = DVec3::new(0.9, 0.0, 0.0);
    let start = DVec3::new(-20.0, 2.0, 0.0);
    let plan = plan(&floor_scene(
        "[[light]]\nkind = \"point\"\nposition = [-20.0, 2.0, 0.0]\nvelocity = [0.9, 0.0, 0.0]\nintensity = 4.0",
        "",
    ));
    let gamma = 1.0 / (1.0 - beta.length_squared()).sqrt();
    let t_e = 20.0;
    let present = start + beta * t_e;
    let mut brightest = (f64::NEG_INFINITY, 0.0);
    let mut expected_brightest = (f64::NEG_INFINITY, 0.0);
    for i in 0..=400 {
        let x = -6.0 + 0.03 * f64::from(i);
        let p = DVec3::new(x, 0.0, 0.0);
        let got = incidences(&plan, Event::new(t_e, p), DVec3::ZERO, DVec3::Y, 0)[0];
        // Closed form: the lamp where it was when the light left it.
        let delay = light_delay(present - p, beta);
        let retarded = present - beta * delay;
        let towards = (retarded - p).normalize();
        let d = 1.0 / (gamma * (1.0 - beta.dot(-towards)));
        let r = (retarded - p).length();
        assert!((r - delay).abs() < 1e-9 * r, "the light travels at c");
        assert!(
            (got.direction - towards).length() < 1e-9,
            "x = {x}: {got:?} vs {towards}"
        );
        assert!(
            (got.doppler - d).abs() < 1e-9 * d,
            "x = {x}: D {} vs {d}",
            got.doppler
        );
        let scale = d * d / (r * r);
        assert!(
            (got.scale - scale).abs() < 1e-9 * scale,
            "x = {x}: {got:?} vs {scale}"
        );
        // Irradiance of a Rayleigh–Jeans lamp: D_l³ S(λ D_l) = S(λ)/D_l, times g cos θ.
        let lit = got.scale * got.direction.y / got.doppler;
        if lit > brightest.0 {
            brightest = (lit, x);
        }
        let expected = scale * towards.y / d;
        if expected > expected_brightest.0 {
            expected_brightest = (expected, x);
        }
    }
    assert_eq!(brightest.1, expected_brightest.1);
    // Not under the lamp's present position: the light seen left it well behind.
    assert!(
        (brightest.1 - present.x).abs() > 0.5,
        "brightest at {} with the lamp now at {}",
        brightest.1,
        present.x
    );
}

#[test]
fn a_blackbody_lamp_approaching_along_the_normal_lights_a_white_plate_as_a_blackbody_at_d_t() {
    let beta: f64 = 0.6;
    let plan = plan(&floor_scene(
        &format!(
            "[[light]]\nkind = \"point\"\nposition = [0.0, 40.0, 0.0]\nvelocity = [0.0, -{beta}, 0.0]\nspectrum = {{ blackbody_k = 3000 }}"
        ),
        "",
    ));
    let inc = incidences(
        &plan,
        Event::new(10.0, DVec3::ZERO),
        DVec3::ZERO,
        DVec3::Y,
        0,
    );
    let d = ((1.0 + beta) / (1.0 - beta)).sqrt();
    assert!((inc[0].doppler - d).abs() < 1e-12, "{:?}", inc[0]);
    assert!((inc[0].direction - DVec3::Y).length() < 1e-12);
    let points = plan.point_colour_plan(0);
    let seen = points.observed_lit(DVec3::Y, DVec3::ONE, 1.0, &inc);
    let rgb = |t: f64| {
        relexport::spectrum::xyz_to_linear_srgb(relexport::spectrum::Spectrum::blackbody(t).xyz())
    };
    let unit = |c: DVec3| c / (c.x + c.y + c.z);
    let err = (unit(seen) - unit(rgb(d * 3000.0))).length();
    assert!(
        err < 3e-3,
        "{seen} vs blackbody at {} K ({err:e})",
        d * 3000.0
    );
    // And far from the lamp's own colour.
    assert!((unit(seen) - unit(rgb(3000.0))).length() > 0.1);
}

#[test]
fn moving_the_lamp_or_the_plate_gives_the_same_light_in_the_plates_frame() {
    // Scene A: the lamp at rest at the origin, the plate moving with β. Scene B (the plate's
    // frame): the same events boosted, the lamp moving with −β through the origin.
    let beta = DVec3::new(0.5, 0.2, -0.3);
    let lamp = |v: DVec3| {
        format!(
            "[[light]]\nkind = \"point\"\nposition = [0.0, 0.0, 0.0]\nvelocity = [{}, {}, {}]",
            v.x, v.y, v.z
        )
    };
    let unshaded = |text: String| plan(&text.replace("shadows = true", "shadows = false"));
    let a = unshaded(floor_scene(&lamp(DVec3::ZERO), ""));
    let b = unshaded(floor_scene(&lamp(-beta), ""));
    let boost = Boost::new(Beta::new(beta).unwrap());
    let mut discriminating = false;
    for e in [
        Event::new(7.0, DVec3::new(3.0, -2.0, 1.0)),
        Event::new(-4.0, DVec3::new(-1.0, 5.0, 2.5)),
        Event::new(30.0, DVec3::new(15.0, 6.0, -9.0)),
    ] {
        // A surface roughly facing the lamp.
        let normal = (DVec3::new(0.1, 0.2, 0.3) - e.x).normalize();
        let in_a = incidences(&a, e, beta, normal, 0)[0];
        let in_b = incidences(&b, boost.apply(e), DVec3::ZERO, normal, 0)[0];
        assert!(in_a.scale > 0.0, "{in_a:?}");
        assert!(
            (in_a.direction - in_b.direction).length() < 1e-12,
            "{in_a:?} {in_b:?}"
        );
        assert!((in_a.doppler - in_b.doppler).abs() < 1e-12 * in_a.doppler);
        assert!((in_a.scale - in_b.scale).abs() < 1e-10 * in_a.scale);
        discriminating |= (in_a.doppler - 1.0).abs() > 0.05;
    }
    assert!(discriminating, "some event sees the lamp shifted");
}

/// Whether the segment from `a` to `b` meets the box |x − c| ≤ h (slabs).
fn segment_meets_box(a: DVec3, b: DVec3, c: DVec3, h: DVec3) -> bool {
    let d = b - a;
    let (mut lo, mut hi) = (0.0f64, 1.0f64);
    for k in 0..3 {
        let (p, q) = (a[k] - c[k], d[k]);
        if q == 0.0 {
            if p.abs() > h[k] {
                return false;
            }
            continue;
        }
        let (t0, t1) = ((-h[k] - p) / q, (h[k] - p) / q);
        lo = lo.max(t0.min(t1));
        hi = hi.min(t0.max(t1));
    }
    lo <= hi
}

#[test]
fn a_poles_shadow_cast_by_a_lamp_at_half_c_falls_where_the_lamps_retarded_position_puts_it() {
    // Huira's failure case: a lamp passing at 0.5c; the shadow of a pole on the floor follows
    // the lamp's retarded position at each floor point, not its present or its seen position.
    let beta = DVec3::new(0.5, 0.0, 0.0);
    let start = DVec3::new(-10.0, 4.0, 3.0);
    let plan = plan(&floor_scene(
        "[[light]]\nkind = \"point\"\nposition = [-10.0, 4.0, 3.0]\nvelocity = [0.5, 0.0, 0.0]",
        "[[object]]\nname = \"pole\"\nmesh = \"builtin:cube\"\nsegments = 1\nscale = [0.1, 1.5, 0.1]\nposition = [0.0, 1.5, 0.0]",
    ));
    let (centre, half) = (DVec3::new(0.0, 1.5, 0.0), DVec3::new(0.1, 1.5, 0.1));
    let t_e = 20.0;
    let present = start + beta * t_e;
    let (mut shadowed, mut naive_wrong, mut compared) = (0, 0, 0);
    for z in [-1.0, -2.0, -4.0] {
        for i in 0..=480 {
            let p = DVec3::new(-6.0 + 0.025 * f64::from(i), 0.0, z);
            let retarded = present - beta * light_delay(present - p, beta);
            let grown = segment_meets_box(retarded, p, centre, half + 1e-3);
            let shrunk = segment_meets_box(retarded, p, centre, half - 1e-3);
            if grown != shrunk {
                continue; // within a thousandth of the shadow's edge
            }
            compared += 1;
            let got = incidences(&plan, Event::new(t_e, p), DVec3::ZERO, DVec3::Y, 0)[0];
            assert_eq!(got.scale == 0.0, grown, "floor point {p}");
            shadowed += usize::from(grown);
            naive_wrong += usize::from(segment_meets_box(present, p, centre, half) != grown);
        }
    }
    assert!(
        compared > 1000 && shadowed > 30,
        "{compared} compared, {shadowed} in shadow"
    );
    assert!(
        naive_wrong > 20,
        "the present position would put {naive_wrong} points wrong"
    );
}

#[test]
fn an_occluder_crossing_a_beam_at_0_9c_shades_the_floor_where_its_own_retarded_position_does() {
    // Sunlight straight down; a cube of half-size 0.5 at height 2 crosses it at 0.9c. A floor
    // point at time t is dark when the light that reaches it, passing heights 1.5 to 2.5 at
    // times t − 2.5 to t − 1.5, met the contracted cube then.
    let plan = plan(&floor_scene(
        "[[light]]\ndirection = [0.0, 1.0, 0.0]",
        "[[object]]\nname = \"runner\"\nmesh = \"builtin:cube\"\nsegments = 1\nscale = 0.5\nposition = [-20.0, 2.0, 0.0]\nvelocity = [0.9, 0.0, 0.0]",
    ));
    let gamma = 1.0 / (1.0f64 - 0.81).sqrt();
    let h = 0.5 / gamma;
    let centre = |t: f64| -20.0 + 0.9 * t;
    let t_e = 22.0;
    let (lo, hi) = (centre(t_e - 2.5) - h, centre(t_e - 1.5) + h);
    let naive = (centre(t_e) - h, centre(t_e) + h);
    let mut dark = 0;
    for i in 0..=600 {
        let x = -4.0 + 0.01 * f64::from(i);
        if (x - lo).abs() < 1e-3 || (x - hi).abs() < 1e-3 {
            continue;
        }
        let got = incidences(
            &plan,
            Event::new(t_e, DVec3::new(x, 0.0, 0.0)),
            DVec3::ZERO,
            DVec3::Y,
            0,
        )[0];
        let expected = x > lo && x < hi;
        assert_eq!(got.scale == 0.0, expected, "x = {x}: shadow [{lo}, {hi}]");
        dark += usize::from(expected);
    }
    assert!(dark > 50, "{dark} points in shadow");
    assert!(
        naive.1 < lo || naive.0 > hi || (naive.0 - lo).abs() > 0.5,
        "{naive:?} vs [{lo}, {hi}]"
    );
}

#[test]
fn a_braking_body_is_lit_in_its_instantaneous_rest_frame_at_each_emission() {
    // A sphere moving at −0.8c, braked by a proper acceleration 0.05 along +x, sunlit from +z.
    // Born-rigid: the point at height ξ along the acceleration is on the hyperbola of radius
    // L + ξ (L = 1/α) about the event (t_h, ·), t_h = −β₀γ₀L, so its velocity at world time t
    // is (t − t_h)/√((L + ξ)² + (t − t_h)²) along +x.
    let text = r#"
[time]
start = 45.0
end = 75.0
frames = 4
[observer]
look = [0.0, 0.0, -1.0]
[effects]
shadows = false
[accuracy]
subdivide = false
[[light]]
direction = [0.0, 0.0, 1.0]
spectrum = { blackbody_k = 5800 }
[[object]]
name = "rocket"
mesh = "builtin:sphere"
segments = 24
position = [10.0, 0.0, -40.0]
motion = { kind = "accelerated", acceleration = [0.05, 0.0, 0.0], start_velocity = [-0.8, 0.0, 0.0] }
"#;
    let plan = plan(text);
    let (alpha, beta0) = (0.05, -0.8);
    let length = 1.0 / alpha;
    let t_h = -beta0 / (1.0f64 - beta0 * beta0).sqrt() * length;
    let rest = plan.objects[0].rest_positions().to_vec();
    let normals = plan.rest_normals(0);
    let points = plan.point_colour_plan(0);
    let sun = DVec3::Z;
    let mut lit_sides = Vec::new();
    for k in [0, 3] {
        let f = plan.frame(k);
        let o = &f.objects[0];
        let t_o = plan.observation_event(f.observer_time).t;
        let (mut checked, mut differs, mut lit) = (0, 0, 0);
        for v in 0..rest.len() {
            let t = t_o - o.light_time[v];
            assert!(t > 0.0, "emitted while braking");
            let xi = rest[v].x;
            let speed = (t - t_h) / ((length + xi).powi(2) + (t - t_h).powi(2)).sqrt();
            let at = |b: f64| {
                let r = rest_frame_light(sun, Beta::new(DVec3::new(b, 0.0, 0.0)).unwrap());
                let inc = [Incidence {
                    direction: r.direction,
                    doppler: r.doppler,
                    scale: 1.0,
                }];
                points.observed_lit(
                    normals[v],
                    relexport::shading::DEFAULT_ALBEDO,
                    o.doppler[v],
                    &inc,
                )
            };
            let expected = at(speed);
            let got = o.rgb_hdr[v];
            assert!(
                (got - expected).length() <= 1e-9 * expected.length().max(1e-9),
                "frame {k}, vertex {v}: {got} vs {expected}"
            );
            checked += 1;
            differs += usize::from((at(beta0) - expected).length() > 1e-3 * expected.length());
            lit += usize::from(
                normals[v].dot(
                    rest_frame_light(sun, Beta::new(DVec3::new(speed, 0.0, 0.0)).unwrap())
                        .direction,
                ) > 0.0,
            );
        }
        assert!(
            checked > 100 && differs > 10,
            "frame {k}: {differs} of {checked} differ from world-time-0 lighting"
        );
        lit_sides.push(lit);
    }
    assert_ne!(
        lit_sides[0], lit_sides[1],
        "the sunlit side changes as it slows"
    );
}

#[test]
fn bad_lamps_are_refused_with_the_light_named() {
    let object = "[[object]]\nname = \"ship\"\nmesh = \"builtin:cube\"\n";
    for (light, message) in [
        (
            "kind = \"point\"\ndirection = [0.0, 1.0, 0.0]",
            "light 1: a point lamp takes position",
        ),
        (
            "position = [0.0, 1.0, 0.0]",
            "light 1: position is for point lamps",
        ),
        (
            "kind = \"spot\"",
            "light 1: kind \"spot\" is not one of distant, point",
        ),
        (
            "kind = \"point\"\nattached_to = \"boat\"",
            "attached_to = \"boat\" names no object",
        ),
        (
            "kind = \"point\"\nattached_to = \"ship\"\nvelocity = [0.5, 0.0, 0.0]",
            "takes offset, not position",
        ),
        (
            "kind = \"point\"\noffset = [1.0, 0.0, 0.0]",
            "offset applies to a lamp attached",
        ),
        (
            "kind = \"point\"\nvelocity = [1.0, 0.0, 0.0]",
            "light 1: velocity",
        ),
        ("kind = \"point\"\nintensity = -1.0", "light 1: intensity"),
        (
            "direction = [0.0, 0.0, 0.0]",
            "light 1: direction must be a non-zero vector",
        ),
    ] {
        let text = format!("[[light]]\n{light}\n{object}");
        let e = relexport::scene::parse(&text, "s.toml")
            .unwrap_err()
            .to_string();
        assert!(e.contains(message) && e.contains("s.toml:"), "{light}: {e}");
    }
    let spinning = format!(
        "[[light]]\nkind = \"point\"\nattached_to = \"ship\"\n{object}spin = {{ axis = [0.0, 1.0, 0.0], period = 10.0 }}\n"
    );
    let e = relexport::scene::parse(&spinning, "s.toml")
        .unwrap_err()
        .to_string();
    assert!(e.contains("attached to a turning body"), "{e}");
}

/// The box crossing the sunlight at 0.6c over a floor of `segments`² squares, with `accuracy`.
fn crossing_box(segments: u32, accuracy: &str) -> String {
    format!(
        r#"
[time]
start = 30.0
end = 30.0
[observer]
position = [0.0, 12.0, 9.0]
look = [0.0, -12.0, -9.0]
up = [0.0, 1.0, 0.0]
fov_deg = 50.0
resolution = [320, 180]
[effects]
shadows = true
[accuracy]
{accuracy}
[[light]]
direction = [0.25, 1.0, 0.3]
spectrum = {{ blackbody_k = 5800 }}
[ambient]
intensity = 0.1
[[object]]
name = "floor"
mesh = "builtin:plane"
segments = {segments}
scale = 8.0
albedo = [0.8, 0.8, 0.8]
[[object]]
name = "box"
mesh = "builtin:cube"
segments = 2
scale = 0.9
position = [-9.0, 2.5, 0.0]
velocity = [0.6, 0.0, 0.0]
albedo = [0.8, 0.3, 0.2]
"#
    )
}

/// How the preview's shadow on the floor agrees with the tracer's (per sample, exact): the
/// intersection over union of the dark floor pixels, how many the tracer has dark, and how many
/// pixels the two classify differently farther than 2 pixels from an edge of the tracer's
/// shadow.
struct ShadowAgreement {
    iou: f64,
    traced_dark: usize,
    far_from_edge: usize,
}

fn shadow_agreement(text: &str) -> ShadowAgreement {
    let plan = plan(text);
    let size = [320, 180];
    let tracer = relexport::trace::Tracer::new(
        &plan,
        &relexport::trace::TraceOptions {
            samples: 1,
            size: Some(size),
            ..Default::default()
        },
    )
    .unwrap();
    let traced = tracer.trace(0, &|| {});
    let raster = relexport_exporters::preview::render(
        &plan,
        None,
        0,
        &relexport_exporters::preview::PreviewOptions {
            size: Some(size),
            ..Default::default()
        },
    );
    let overlap = relexport::trace::shadow_overlap(&traced, &raster, 0);
    let (w, h) = (size[0] as i64, size[1] as i64);
    // A tracer pixel near its shadow's edge: some floor pixel within 2 pixels is classified
    // the other way.
    let near_edge = |i: usize, here: bool| {
        let (x, y) = ((i as i64) % w, (i as i64) / w);
        (-2..=2).any(|dy| {
            (-2..=2).any(|dx| {
                let (u, v) = (x + dx, y + dy);
                (0..w).contains(&u)
                    && (0..h).contains(&v)
                    && overlap.dark[(v * w + u) as usize].is_some_and(|(t, _)| t != here)
            })
        })
    };
    let far_from_edge = (0..overlap.dark.len())
        .filter(|&i| overlap.dark[i].is_some_and(|(a, b)| a != b && !near_edge(i, a)))
        .count();
    ShadowAgreement {
        iou: overlap.iou,
        traced_dark: overlap.traced_dark,
        far_from_edge,
    }
}

#[test]
fn the_previews_shadow_covers_the_tracers() {
    // A box crossing the sunlight at 0.6c over a fine floor, unrefined: the shadow the preview
    // draws (per vertex) and the one the tracer draws cover the same floor pixels.
    let a = shadow_agreement(&crossing_box(128, "subdivide = false"));
    assert!(
        a.traced_dark > 300,
        "the tracer sees a shadow: {}",
        a.traced_dark
    );
    assert!(a.iou > 0.9, "shadow IoU {:.3}", a.iou);
}

#[test]
fn shadow_edges_are_refined_to_the_tolerance() {
    // The same box over a floor of 12 × 12 squares, each about 30 pixels across: unrefined, the
    // shadow's edge runs across whole triangles; refined at 0.5 px, the preview classifies every
    // floor pixel as the tracer does except within 2 pixels of the tracer's shadow edge.
    let coarse = shadow_agreement(&crossing_box(12, "subdivide = false"));
    let refined = shadow_agreement(&crossing_box(12, "tolerance_px = 0.5"));
    assert!(refined.traced_dark > 300, "the tracer sees a shadow");
    // Measured: 0.738 with 58 pixels off the edge unrefined; 0.992 and none refined.
    assert!(
        coarse.iou < 0.8 && coarse.far_from_edge > 20,
        "the coarse floor draws the shadow badly: IoU {:.3}, {} pixels off",
        coarse.iou,
        coarse.far_from_edge
    );
    assert!(refined.iou > 0.97, "refined shadow IoU {:.3}", refined.iou);
    assert_eq!(
        refined.far_from_edge, 0,
        "pixels classified otherwise than by the tracer, farther than 2 px from its edge"
    );
}

/// The box crossing the sunlight (shadows refined at 0.5 px) written to a scratch folder as a
/// scene file of 320 × 180, and the preview's picture of its frame 0.
pub(crate) fn crossing_box_scene(what: &str) -> (std::path::PathBuf, relexport::raster::Image) {
    let dir = scratch(what);
    let scene = dir.join("crossing_box.toml");
    std::fs::write(&scene, crossing_box(12, "tolerance_px = 0.5")).unwrap();
    let plan = relexport_exporters::export::load_scene(&scene)
        .unwrap()
        .plan;
    let preview = relexport_exporters::preview::render(
        &plan,
        None,
        0,
        &relexport_exporters::preview::PreviewOptions {
            size: Some([320, 180]),
            ..Default::default()
        },
    );
    (scene, preview)
}

/// How a renderer's picture (`rendered`, 320 × 180 sRGB) shows the preview's shadow on the
/// floor: the intersection over union of the dark floor pixels of both (dark: below half the
/// 75th percentile of each picture's own floor luminance), and how many the preview has dark.
pub(crate) fn shadow_iou(
    preview: &relexport::raster::Image,
    rendered: &image::RgbImage,
) -> (f64, usize) {
    let srgb = preview.to_srgb8(1.0);
    let lum =
        |c: &[u8]| 0.2126 * f64::from(c[0]) + 0.7152 * f64::from(c[1]) + 0.0722 * f64::from(c[2]);
    // The floor (mesh 0) where the preview draws it and the renderer drew something.
    let floor: Vec<usize> = (0..320 * 180)
        .filter(|&i| {
            preview.coverage[i] == 1 && rendered.as_raw()[3 * i..3 * i + 3].iter().any(|&c| c > 0)
        })
        .collect();
    let dark = |pixels: &[u8]| {
        let mut l: Vec<f64> = floor
            .iter()
            .map(|&i| lum(&pixels[3 * i..3 * i + 3]))
            .collect();
        l.sort_by(f64::total_cmp);
        let threshold = 0.5 * l[l.len() * 3 / 4];
        floor
            .iter()
            .map(|&i| lum(&pixels[3 * i..3 * i + 3]) < threshold)
            .collect::<Vec<bool>>()
    };
    let (a, b) = (dark(&srgb), dark(rendered.as_raw()));
    let both = a.iter().zip(&b).filter(|(x, y)| **x && **y).count();
    let either = a.iter().zip(&b).filter(|(x, y)| **x || **y).count();
    (
        both as f64 / either.max(1) as f64,
        a.iter().filter(|x| **x).count(),
    )
}
