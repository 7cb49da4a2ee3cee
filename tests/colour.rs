//! Colour and light against published values and physical laws.

use crate::common::*;
use glam::DVec3;
use relexport::shading::{band_value, rest_frame_light, BAND_FREQUENCIES_THZ};
use relexport::spectrum::{
    chromaticity, planck, reflectance_to_rgb, uplift_reflectance, xyz_to_linear_srgb, Spectrum,
    BOLTZMANN_K, LIGHT_SPEED, PLANCK_H, WIEN_B,
};

#[test]
fn planck_matches_the_frequency_form_and_stefan_boltzmann() {
    // Independent route: B_ν = 2hν³/c² / (e^{hν/kT} − 1), B_λ = B_ν c/λ².
    for (l_nm, t) in [
        (500.0, 5778.0),
        (1000.0, 3000.0),
        (300.0, 10000.0),
        (2500.0, 1500.0),
    ] {
        let nu = LIGHT_SPEED / (l_nm * 1e-9);
        let b_nu = 2.0 * PLANCK_H * nu.powi(3)
            / (LIGHT_SPEED * LIGHT_SPEED)
            / ((PLANCK_H * nu / (BOLTZMANN_K * t)).exp() - 1.0);
        let b_lambda = b_nu * LIGHT_SPEED / (l_nm * 1e-9).powi(2) * 1e-9;
        assert!(rel(planck(l_nm, t), b_lambda) < 1e-12, "{l_nm} nm {t} K");
    }
    // The Sun-like 5778 K blackbody at 500 nm: 26.4 kW·sr⁻¹·m⁻²·nm⁻¹ (published value).
    assert!((planck(500.0, 5778.0) / 1e3 - 26.4).abs() < 0.1);
    // ∫ B_λ dλ = σT⁴/π (Stefan–Boltzmann, σ = 5.670374419e-8 W·m⁻²·K⁻⁴).
    let t = 5000.0;
    let mut sum = 0.0;
    let mut l = 50.0;
    while l < 2.0e5 {
        sum += planck(l + 0.05, t) * 0.1;
        l += 0.1;
    }
    assert!(
        rel(sum, 5.670_374_419e-8 * t.powi(4) / std::f64::consts::PI) < 1e-4,
        "{sum}"
    );
}

#[test]
fn wien_peak() {
    for t in [3000.0, 5000.0, 6504.0] {
        let peak = (0..200_000)
            .map(|i| 200.0 + i as f64 * 0.01)
            .max_by(|a, b| planck(*a, t).total_cmp(&planck(*b, t)))
            .unwrap();
        let expected = 2.8978e-3 / t * 1e9;
        assert!(
            (peak - expected).abs() < 0.05,
            "{t} K: peak {peak} nm vs {expected}"
        );
        assert!((WIEN_B - 2.8978e-3).abs() < 1e-7);
    }
}

#[test]
fn cie_chromaticities_of_illuminant_a_and_equal_energy() {
    let (x, y) = chromaticity(Spectrum::blackbody(2856.0).xyz());
    assert!(
        (x - 0.4476).abs() < 1e-3 && (y - 0.4074).abs() < 1e-3,
        "A: ({x}, {y})"
    );
    let (x, y) = chromaticity(Spectrum::flat(1.0).xyz());
    assert!(
        (x - 1.0 / 3.0).abs() < 1e-3 && (y - 1.0 / 3.0).abs() < 1e-3,
        "E: ({x}, {y})"
    );
    // The sRGB white point: D65 → (1, 1, 1) after normalising Y.
    let d65 = relexport::spectrum::d65();
    let rgb = xyz_to_linear_srgb(d65.xyz() / d65.xyz().y);
    assert!((rgb - DVec3::ONE).abs().max_element() < 2e-3, "{rgb:?}");
}

#[test]
fn smits_uplift_white_is_flat_and_round_trips() {
    let white = uplift_reflectance(DVec3::ONE);
    for l in [100.0, 380.0, 555.0, 720.0, 4999.0] {
        assert_eq!(white.sample(l), 1.0);
    }
    let rgb = reflectance_to_rgb(&white);
    assert!((rgb - DVec3::ONE).abs().max_element() < 0.01, "{rgb:?}");
    // Greys scale linearly; colours come back near where they started (Smits' basis is not
    // exact for sRGB, so saturated colours drift by a few per cent).
    for c in [
        DVec3::splat(0.5),
        DVec3::new(0.8, 0.2, 0.2),
        DVec3::new(0.2, 0.6, 0.3),
        DVec3::new(0.3, 0.4, 0.9),
    ] {
        let back = reflectance_to_rgb(&uplift_reflectance(c));
        assert!((back - c).abs().max_element() < 0.06, "{c:?} -> {back:?}");
    }
}

fn emitter_scene(temperature: f64, velocity_z: f64, searchlight: bool) -> String {
    format!(
        "[time]\nframes = 1\n[effects]\nsearchlight = {searchlight}\n[ambient]\nintensity = 0.0\n\
         [[object]]\nname = \"star\"\nmesh = \"builtin:sphere\"\nsegments = 8\nscale = 0.01\n\
         position = [0.0, 0.0, -100.0]\nvelocity = [0.0, 0.0, {velocity_z}]\nalbedo = [0.0, 0.0, 0.0]\n\
         emission = {{ blackbody_k = {temperature}, radiance = 1.0 }}\n"
    )
}

/// Exports a one-frame scene and reads (_RGB_HDR, D) back from the .glb.
fn exported_colours(name: &str, text: &str) -> Vec<([f32; 3], f32)> {
    let (o, out) = export_text(name, text, &[]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let bytes = std::fs::read(out.join("frame_00000.glb")).unwrap();
    let doc = gltf::Gltf::from_slice(&bytes).unwrap();
    let blob = doc.blob.as_ref().unwrap();
    let prim = doc.meshes().next().unwrap().primitives().next().unwrap();
    let read = |name: &str| -> Vec<[f32; 3]> {
        let acc = prim
            .attributes()
            .find(|(s, _)| s.to_string() == name)
            .unwrap()
            .1;
        let start = acc.view().unwrap().offset();
        (0..acc.count())
            .map(|i| {
                [0, 1, 2].map(|k| {
                    f32::from_le_bytes(blob[start + 12 * i + 4 * k..][..4].try_into().unwrap())
                })
            })
            .collect()
    };
    read("_RGB_HDR")
        .into_iter()
        .zip(read("_RELATIVITY"))
        .map(|(c, r)| (c, r[0]))
        .collect()
}

fn luminance(rgb: [f32; 3]) -> f64 {
    0.2126 * f64::from(rgb[0]) + 0.7152 * f64::from(rgb[1]) + 0.0722 * f64::from(rgb[2])
}

fn rg_chromaticity(rgb: [f32; 3]) -> (f64, f64) {
    let s = f64::from(rgb[0] + rgb[1] + rgb[2]);
    (f64::from(rgb[0]) / s, f64::from(rgb[1]) / s)
}

#[test]
fn blackbody_seen_with_d_2_is_the_blackbody_at_twice_the_temperature() {
    // Head-on approach at 0.6c gives D = 2: a 3000 K emitter then looks exactly like a 6000 K
    // emitter at rest (searchlight on). With searchlight off only the chromaticity matches, and
    // the brightness lacks the D⁵ = 32.
    let moving = exported_colours("bb-moving", &emitter_scene(3000.0, 0.6, true));
    let rest = exported_colours("bb-rest", &emitter_scene(6000.0, 0.0, true));
    let no_search = exported_colours("bb-nosearch", &emitter_scene(3000.0, 0.6, false));
    for ((m, r), n) in moving.iter().zip(&rest).zip(&no_search) {
        assert!((f64::from(m.1) - 2.0).abs() < 1e-5, "D = {}", m.1);
        assert!((r.1 - 1.0).abs() < 1e-6);
        for k in 0..3 {
            assert!(
                rel(f64::from(m.0[k]), f64::from(r.0[k])) < 0.01,
                "{:?} vs {:?}",
                m.0,
                r.0
            );
        }
        let (a, b) = (rg_chromaticity(n.0), rg_chromaticity(r.0));
        assert!(
            (a.0 - b.0).abs() < 0.005 && (a.1 - b.1).abs() < 0.005,
            "{a:?} vs {b:?}"
        );
        assert!(rel(luminance(m.0) / luminance(n.0), 32.0) < 0.01);
    }
}

#[test]
fn illumination_terminator_follows_the_aberration() {
    // A sphere moving along +x, lit from +y (90° to its motion): in its rest frame the light
    // comes from l' with cos α' = β along the motion, so the terminator is the great circle
    // n·l' = 0 with l' = (β, √(1−β²), 0). At β = 0 it is the equator.
    for beta in [0.0, 0.8] {
        let text = format!(
            "[time]\nframes = 1\n[colour]\nshift_compress = 1.0\n[[light]]\ndirection = [0.0, 1.0, 0.0]\n\
             spectrum = \"rayleigh-jeans\"\n[[object]]\nname = \"ball\"\nmesh = \"builtin:sphere\"\nsegments = 128\n\
             position = [0.0, 0.0, -30.0]\nvelocity = [{beta}, 0.0, 0.0]\nalbedo = [0.7, 0.7, 0.7]\n"
        );
        let p = plan(&text);
        let f = p.frame(0);
        let rest = relexport::mesh::Builtin::Sphere.mesh(128).unwrap();
        let l = DVec3::new(beta, (1.0f64 - beta * beta).sqrt(), 0.0);
        let mut checked = 0;
        for (n, c) in rest.positions.iter().zip(f.objects[0].rgb_hdr.iter()) {
            let cos = n.dot(l);
            if cos > 0.03 {
                assert!(c.max_element() > 0.0, "β = {beta}: lit side dark at {n:?}");
                checked += 1;
            } else if cos < -0.03 {
                assert_eq!(*c, DVec3::ZERO, "β = {beta}: dark side lit at {n:?}");
                checked += 1;
            }
        }
        assert!(checked > 7000);
    }
}

#[test]
fn rayleigh_jeans_light_keeps_its_colour_blackbody_does_not() {
    // The light as received in the rest frame of an object racing towards it at 0.8c (D = 3)
    // and at 0.3c (D = √(1.3/0.7)).
    for (speed, d) in [(0.8, 3.0), (0.3, (1.3f64 / 0.7).sqrt())] {
        let beta = relexport::Beta::new(DVec3::new(0.0, speed, 0.0)).unwrap();
        let r = rest_frame_light(DVec3::Y, beta);
        assert!((r.doppler - d).abs() < 1e-12);
        let rj = Spectrum::rayleigh_jeans();
        let (a, b) = (
            chromaticity(rj.xyz()),
            chromaticity(rj.beam_shifted(r.doppler).xyz()),
        );
        assert!(
            (a.0 - b.0).abs() < 1e-4 && (a.1 - b.1).abs() < 1e-4,
            "{a:?} {b:?}"
        );
        // Only dimmer, by 1/D (plane-wave irradiance D², spectrum λ⁻⁴).
        assert!(rel(rj.beam_shifted(r.doppler).xyz().y, rj.xyz().y / d) < 1e-3);
    }
    let d = (1.3f64 / 0.7).sqrt();
    for s in [
        Spectrum::blackbody(5800.0),
        relexport::shading::equal_energy(),
    ] {
        let (a, b) = (chromaticity(s.xyz()), chromaticity(s.beam_shifted(d).xyz()));
        assert!(
            (a.0 - b.0).abs() > 0.02 || (a.1 - b.1).abs() > 0.02,
            "{a:?} {b:?}"
        );
    }
}

#[test]
fn betts_five_band_mode_on_a_hand_computed_vertex() {
    // bands = (i, r, g, b, u) = (0.1, 0.2, 0.4, 0.6, 0.9), lit only by ambient 1 (flat in every
    // band), no emission: the emitted bands equal the reflectance. Seen head-on at β = 0.6
    // (D = 2) with shift_compress = 2: D_c = √2. Each channel c reads the band spectrum at
    // ν_c/D_c and multiplies by D_c³:
    //   red   ν = 430/√2 = 304.06 THz → between i (300) and r (430): 0.1 + 0.1·4.06/130
    //   green ν = 550/√2 = 388.91 THz → 0.1 + 0.1·88.91/130
    //   blue  ν = 690/√2 = 487.90 THz → between r and g: 0.2 + 0.2·57.90/120
    let text = "[time]\nframes = 1\n[ambient]\nintensity = 1.0\n[colour]\nmodel = \"bands\"\nshift_compress = 2.0\n\
                [[object]]\nname = \"o\"\nmesh = \"builtin:cube\"\nposition = [0.0, 0.0, -10.0]\n\
                velocity = [0.0, 0.0, 0.6]\nbands = [0.1, 0.2, 0.4, 0.6, 0.9]\n";
    let p = plan_with(text, vec![speck(1e-9)]);
    let f = p.frame(0);
    assert!((f.objects[0].doppler[0] - 2.0).abs() < 1e-9);
    let dc = 2f64.sqrt();
    let red = 0.1 + 0.1 * (430.0 / dc - 300.0) / 130.0;
    let green = 0.1 + 0.1 * (550.0 / dc - 300.0) / 130.0;
    let blue = 0.2 + 0.2 * (690.0 / dc - 430.0) / 120.0;
    let expected = DVec3::new(red, green, blue) * dc.powi(3);
    assert!(
        (f.objects[0].rgb_hdr[0] - expected).length() < 1e-9,
        "{:?} vs {expected:?}",
        f.objects[0].rgb_hdr[0]
    );
    assert_eq!(
        band_value(&[0.1, 0.2, 0.4, 0.6, 0.9], BAND_FREQUENCIES_THZ[2]),
        0.4
    );
}

#[test]
fn extreme_doppler_factors_stay_finite_and_off_grid_is_black() {
    // D → 0 (receding at 1 − 10⁻¹²) and D → 10⁴ and beyond (approaching): finite everywhere;
    // a spectrum shifted wholly off the grid is exactly black.
    for vz in [-(1.0 - 1e-12), 1.0 - 1e-8, 1.0 - 1e-12] {
        for model in ["spectral", "bands"] {
            let text = format!(
                "[time]\nframes = 1\n[colour]\nmodel = \"{model}\"\n[[light]]\ndirection = [0.0, 0.0, 1.0]\nspectrum = \"flat\"\n\
                 [ambient]\nintensity = 0.5\n[[object]]\nname = \"o\"\nmesh = \"builtin:sphere\"\nposition = [0.0, 0.0, -10.0]\n\
                 velocity = [0.0, 0.0, {vz}]\nemission = {{ blackbody_k = 3000, radiance = 1.0 }}\n"
            );
            let f = plan(&text).frame(0);
            let o = &f.objects[0];
            assert!(o.rgb_hdr.iter().all(|c| c.is_finite()));
            assert!((0..o.rgb_hdr.len())
                .map(|i| o.display_color(i))
                .all(|c| c.is_finite() && c.min_element() >= 0.0 && c.max_element() <= 1.0));
            let d_max = o.doppler.iter().cloned().fold(0.0, f64::max);
            let d_min = o.doppler.iter().cloned().fold(f64::INFINITY, f64::min);
            if d_min > 20.0 || d_max < 0.05 {
                assert!(
                    o.rgb_hdr.iter().all(|c| *c == DVec3::ZERO),
                    "{model} vz {vz}: D in [{d_min}, {d_max}]"
                );
            }
        }
    }
}

#[test]
fn no_spectral_work_per_frame_without_doppler_and_searchlight() {
    let text = "[time]\nframes = 3\nend = 2.0\n[effects]\ndoppler = false\nsearchlight = false\n\
                [[object]]\nname = \"o\"\nmesh = \"builtin:sphere\"\nposition = [0.0, 0.0, -10.0]\nvelocity = [0.9, 0.0, 0.0]\n";
    let p = plan(text);
    assert!(p.objects[0].colour().is_constant());
    let (a, b) = (p.frame(0), p.frame(2));
    assert_eq!(a.objects[0].rgb_hdr, b.objects[0].rgb_hdr);
    assert_ne!(a.objects[0].positions, b.objects[0].positions);
    // With only searchlight the colour keeps its hue and scales with D⁴.
    let text = text.replace("searchlight = false", "searchlight = true");
    let p = plan(&text);
    assert!(!p.objects[0].colour().is_constant());
    let f = p.frame(0);
    let rest = p.objects[0].colour().rest_colors();
    for ((c, r), d) in f.objects[0]
        .rgb_hdr
        .iter()
        .zip(rest)
        .zip(f.objects[0].doppler.iter())
    {
        assert!((*c - *r * d.powi(4)).length() < 1e-9 * c.length().max(1.0));
    }
}
