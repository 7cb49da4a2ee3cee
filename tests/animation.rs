//! Shape animation (morph targets keyed in the object's proper time): every vertex shows the
//! shape of its own emission event's rest-frame time (checked against that time computed here
//! from the seen position alone), an approaching body's animation seen faster by D and a
//! receding one's slower, the far side lagging the near side, a moving vertex's clock running
//! slow, the glTF import of targets and a LINEAR weights animation end to end, and what is
//! refused (a key interval at c, a body that also turns, an accelerated one, STEP keys, the
//! tracer).

use crate::common::*;
use glam::DVec3;
use relexport::mesh::{Mesh, MorphTargets};
use std::sync::Arc;

/// A thin rod of two triangles along −z from `near` to `far` (depth), a little off the axis, one
/// target moving every vertex by `shift`, keyed `weights` at `times`.
fn rod(near: f64, far: f64, shift: DVec3, times: &[f64], weights: &[f64]) -> Mesh {
    let positions = vec![
        DVec3::new(0.01, 0.0, -near),
        DVec3::new(0.01, 0.02, -near),
        DVec3::new(0.01, 0.0, -far),
        DVec3::new(0.01, 0.02, -far),
    ];
    Mesh {
        morph: Some(Arc::new(MorphTargets {
            displacements: vec![vec![shift; positions.len()]],
            times: times.to_vec(),
            weights: weights.iter().map(|w| vec![*w]).collect(),
        })),
        positions,
        triangles: vec![[0, 2, 1], [1, 2, 3]].into(),
        ..Mesh::default()
    }
}

/// A scene of one emitting object at `position` moving with `velocity`, observed at rest from
/// the origin at times `t0`..`t1` in `frames` frames.
fn scene(position: DVec3, velocity: DVec3, (t0, t1, frames): (f64, f64, u32)) -> String {
    format!(
        "[time]\nstart = {t0}\nend = {t1}\nframes = {frames}\n[observer]\nfov_deg = 30\n\
         [[object]]\nname = \"rod\"\nmesh = \"rod.glb\"\nposition = {:?}\nvelocity = {:?}\n\
         emission = {{ blackbody_k = 5000 }}\n",
        position.to_array(),
        velocity.to_array()
    )
}

/// The piecewise-linear weight at `t` of keys (`times`, `weights`), held outside them (written
/// here from the glTF definition, not taken from the code under test).
fn weight_at(times: &[f64], weights: &[f64], t: f64) -> f64 {
    if t <= times[0] {
        return weights[0];
    }
    for k in 0..times.len() - 1 {
        if t <= times[k + 1] {
            let s = (t - times[k]) / (times[k + 1] - times[k]);
            return weights[k] + (weights[k + 1] - weights[k]) * s;
        }
    }
    weights[weights.len() - 1]
}

#[test]
fn every_vertex_shows_the_shape_of_its_own_emission_time() {
    // The rod approaches along +z at 0.8c; the target moves it sideways (x, transverse: no
    // contraction). For each vertex seen at p (observer at rest at the origin, so p is the
    // emission position and t_e = t_o − |p|), the rest-frame time of its emission is
    // t′ = γ (t_e − β·(p − X₀)), and p.x must be r.x + a w(t′).
    let (times, weights) = ([0.0, 30.0, 50.0], [0.0, 1.0, 0.2]);
    let shift = DVec3::new(0.5, 0.0, 0.0);
    let beta = DVec3::new(0.0, 0.0, 0.8);
    let x0 = DVec3::new(0.0, 0.0, -200.0);
    let plan = plan_with(
        &scene(x0, beta, (200.0, 216.0, 9)),
        vec![rod(0.0, 2.0, shift, &times, &weights)],
    );
    let gamma = 1.0 / (1.0 - beta.length_squared()).sqrt();
    let rest = plan.objects[0].rest_positions().to_vec();
    let mut seen_weights = Vec::new();
    for k in 0..9 {
        let frame = plan.frame(k);
        let t_o = frame.observer_time;
        let f = &frame.objects[0];
        for (v, p) in f.positions.iter().enumerate() {
            let t_e = t_o - p.length();
            let t_rest = gamma * (t_e - beta.dot(*p - x0));
            let expected = rest[v].x + shift.x * weight_at(&times, &weights, t_rest);
            assert!(
                (p.x - expected).abs() < 1e-9,
                "frame {k} vertex {v}: x {} against {expected} (t′ = {t_rest})",
                p.x
            );
            // Along the motion: the origin's path plus the contracted offset.
            let z = x0.z + beta.z * t_e + rest[v].z / gamma;
            assert!(
                (p.z - z).abs() < 1e-9,
                "frame {k} vertex {v}: z {} against {z}",
                p.z
            );
        }
        seen_weights.push((p_weight(f.positions[0].x, rest[0].x, shift.x), t_o));
    }
    // The animation was seen through its middle (not only its held ends).
    assert!(seen_weights.iter().any(|(w, _)| *w > 0.3 && *w < 0.9));
}

fn p_weight(seen_x: f64, rest_x: f64, shift: f64) -> f64 {
    (seen_x - rest_x) / shift
}

#[test]
fn an_approaching_animation_is_seen_faster_by_d_and_a_receding_one_slower() {
    // w = τ/1000 over a long key interval: the seen weight's rate against observer time is
    // D/1000, D = √((1 + β)/(1 − β)) approaching along the line of sight, its inverse receding.
    let (times, weights) = ([-1000.0, 1000.0], [-1.0, 1.0]);
    let shift = DVec3::new(0.01, 0.0, 0.0);
    for (beta, x0, d) in [
        (0.6, -80.0, (1.6f64 / 0.4).sqrt()),
        (-0.6, -30.0, (0.4f64 / 1.6).sqrt()),
    ] {
        let plan = plan_with(
            &scene(
                DVec3::new(0.0, 0.0, x0),
                DVec3::new(0.0, 0.0, beta),
                (0.0, 20.0, 11),
            ),
            vec![rod(0.0, 1.0, shift, &times, &weights)],
        );
        let rest_x = plan.objects[0].rest_positions()[0].x;
        let seen: Vec<(f64, f64)> = (0..11)
            .map(|k| {
                let frame = plan.frame(k);
                let w = p_weight(frame.objects[0].positions[0].x, rest_x, shift.x);
                (frame.observer_time, w)
            })
            .collect();
        let rate = (seen[10].1 - seen[0].1) / (seen[10].0 - seen[0].0);
        // The point is 0.01 off the axis: D differs from the on-axis value by O((0.01/26)²).
        assert!(
            rel(rate * 1000.0, d) < 1e-5,
            "β = {beta}: seen rate {} against D = {d}",
            rate * 1000.0
        );
        // The frame's D of the vertex says the same.
        let frame = plan.frame(5);
        assert!(rel(frame.objects[0].doppler[0], d) < 1e-5);
    }
}

#[test]
fn the_far_end_of_a_rod_at_rest_lags_its_near_end_by_the_light_time_between() {
    // A rod at rest, 10 long along the line of sight, its shape keyed linearly: the far end is
    // seen 10 time units earlier in its animation than the near end.
    let (times, weights) = ([0.0, 100.0], [0.0, 1.0]);
    let shift = DVec3::new(0.2, 0.0, 0.0);
    let plan = plan_with(
        &scene(DVec3::new(0.0, 0.0, -5.0), DVec3::ZERO, (60.0, 60.0, 1)),
        vec![rod(0.0, 10.0, shift, &times, &weights)],
    );
    let rest = plan.objects[0].rest_positions().to_vec();
    let frame = plan.frame(0);
    let p = &frame.objects[0].positions;
    let near = p_weight(p[0].x, rest[0].x, shift.x);
    let far = p_weight(p[2].x, rest[2].x, shift.x);
    // Each end shows w = t_e/100 of its own emission t_e = 60 − |p|: the near end 5 away, the
    // far end 15 (to 1e-4 from the sideways offsets).
    assert!(
        (near - (60.0 - p[0].length()) / 100.0).abs() < 1e-12,
        "{near}"
    );
    assert!(
        (far - (60.0 - p[2].length()) / 100.0).abs() < 1e-12,
        "{far}"
    );
    assert!(
        (near - 0.55).abs() < 1e-4 && (far - 0.45).abs() < 1e-4,
        "{near} {far}"
    );
}

#[test]
fn a_vertex_moving_between_keys_keeps_its_own_slow_clock() {
    // Moved 6 along x in 10 of the rod's time: 0.6c in the rest frame, so between the keys each
    // vertex's clock runs at √(1 − 0.6²) = 0.8 of the rod's (all reading 0 at time 0).
    let (times, weights) = ([0.0, 10.0], [0.0, 1.0]);
    let plan = plan_with(
        &scene(DVec3::new(0.0, 0.0, -20.0), DVec3::ZERO, (30.0, 30.0, 1)),
        vec![rod(0.0, 1.0, DVec3::new(6.0, 0.0, 0.0), &times, &weights)],
    );
    let frame = plan.frame(0);
    let f = &frame.objects[0];
    for v in 0..4 {
        let t_e = 30.0 - f.positions[v].length();
        assert!(t_e > 0.0 && t_e < 10.0, "{t_e}");
        assert!(
            (f.clock[v] - 0.8 * t_e).abs() < 1e-9,
            "vertex {v}: clock {} against {}",
            f.clock[v],
            0.8 * t_e
        );
    }
}

/// A .gltf (JSON with the buffer as a data URI) of the rod's triangles with one morph target
/// shifting every vertex by `shift` and a weights animation of `interpolation` over (`times`,
/// `weights`).
fn rod_gltf(shift: [f32; 3], times: &[f32], weights: &[f32], interpolation: &str) -> String {
    let positions: [[f32; 3]; 4] = [
        [0.01, 0.0, 0.0],
        [0.01, 0.02, 0.0],
        [0.01, 0.0, -1.0],
        [0.01, 0.02, -1.0],
    ];
    let mut bin: Vec<u8> = Vec::new();
    for p in positions {
        bin.extend(p.iter().flat_map(|c| c.to_le_bytes()));
    }
    for _ in 0..4 {
        bin.extend(shift.iter().flat_map(|c| c.to_le_bytes()));
    }
    for i in [0u16, 2, 1, 1, 2, 3] {
        bin.extend(i.to_le_bytes());
    }
    let at_times = bin.len();
    bin.extend(times.iter().flat_map(|c| c.to_le_bytes()));
    let at_weights = bin.len();
    bin.extend(weights.iter().flat_map(|c| c.to_le_bytes()));
    let n = times.len();
    format!(
        r#"{{"asset":{{"version":"2.0"}},"scene":0,"scenes":[{{"nodes":[0]}}],
        "nodes":[{{"mesh":0}}],
        "meshes":[{{"primitives":[{{"attributes":{{"POSITION":0}},"indices":2,
            "targets":[{{"POSITION":1}}]}}],"weights":[0.0]}}],
        "animations":[{{"channels":[{{"sampler":0,"target":{{"node":0,"path":"weights"}}}}],
            "samplers":[{{"input":3,"output":4,"interpolation":"{interpolation}"}}]}}],
        "accessors":[
            {{"bufferView":0,"componentType":5126,"count":4,"type":"VEC3",
              "min":[0.01,0.0,-1.0],"max":[0.01,0.02,0.0]}},
            {{"bufferView":0,"byteOffset":48,"componentType":5126,"count":4,"type":"VEC3"}},
            {{"bufferView":1,"componentType":5123,"count":6,"type":"SCALAR"}},
            {{"bufferView":2,"componentType":5126,"count":{n},"type":"SCALAR",
              "min":[{}],"max":[{}]}},
            {{"bufferView":3,"componentType":5126,"count":{n},"type":"SCALAR"}}],
        "bufferViews":[
            {{"buffer":0,"byteLength":96}},
            {{"buffer":0,"byteOffset":96,"byteLength":12}},
            {{"buffer":0,"byteOffset":{at_times},"byteLength":{}}},
            {{"buffer":0,"byteOffset":{at_weights},"byteLength":{}}}],
        "buffers":[{{"byteLength":{},"uri":"data:application/octet-stream;base64,{}"}}]}}"#,
        times[0],
        times[n - 1],
        4 * n,
        4 * n,
        bin.len(),
        base64(&bin)
    )
}

#[test]
fn a_gltf_weights_animation_is_imported_and_exported_frame_by_frame() {
    // The rod of a .gltf file at rest 20 away, its target keyed 0 → 1 → 0 over 0..10..20 s; the
    // frame files' positions against p.x = r.x + a w(t_o − |p|).
    let dir = scratch("morph-import");
    let (times, weights) = ([0.0f32, 10.0, 20.0], [0.0f32, 1.0, 0.0]);
    std::fs::write(
        dir.join("rod.gltf"),
        rod_gltf([0.5, 0.0, 0.0], &times, &weights, "LINEAR"),
    )
    .unwrap();
    let text = scene(DVec3::new(0.0, 0.0, -20.0), DVec3::ZERO, (22.0, 42.0, 5))
        .replace("rod.glb", "rod.gltf");
    std::fs::write(dir.join("s.toml"), &text).unwrap();
    let out = dir.join("out");
    let status = relexport()
        .args(["export"])
        .arg(dir.join("s.toml"))
        .arg("--output")
        .arg(&out)
        .output()
        .unwrap();
    assert!(
        status.status.success(),
        "{}",
        String::from_utf8_lossy(&status.stderr)
    );
    let (times, weights) = (times.map(f64::from), weights.map(f64::from));
    let mut middle = 0;
    for k in 0..5 {
        let t_o = 22.0 + 5.0 * f64::from(k);
        let doc = gltf::Gltf::open(out.join(format!("frame_{k:05}.glb"))).unwrap();
        let mesh = doc.meshes().next().unwrap();
        let prim = mesh.primitives().next().unwrap();
        let pos = read_vec3(&doc, &prim.get(&gltf::Semantic::Positions).unwrap());
        for (v, p) in pos.iter().enumerate() {
            let p = DVec3::from_array(p.map(f64::from));
            let w = weight_at(&times, &weights, t_o - p.length());
            middle += usize::from(w > 0.1 && w < 0.9);
            // f32 positions, f32 keys: 1e-5 of the 20-unit distance.
            assert!(
                (p.x - (0.01 + 0.5 * w)).abs() < 2e-5,
                "frame {k} vertex {v}: {p:?}, w = {w}"
            );
        }
    }
    assert!(middle > 4, "the animation was seen between its keys");
}

#[test]
fn what_shape_animation_cannot_be_is_refused_with_the_object_named() {
    let dir = scratch("morph-refused");
    let export = |gltf: String, extra: &str| {
        std::fs::write(dir.join("rod.gltf"), gltf).unwrap();
        let mut text = scene(DVec3::new(0.0, 0.0, -20.0), DVec3::ZERO, (0.0, 1.0, 2))
            .replace("rod.glb", "rod.gltf");
        if extra.contains("accelerated") {
            text = text.replace("velocity = [0.0, 0.0, 0.0]\n", "");
        }
        text.push_str(extra);
        std::fs::write(dir.join("s.toml"), text).unwrap();
        let out = relexport()
            .arg("export")
            .arg(dir.join("s.toml"))
            .arg("--output")
            .arg(dir.join("out"))
            .output()
            .unwrap();
        assert!(!dir.join("out").join("frame_00000.glb").exists());
        (
            out.status.code(),
            String::from_utf8_lossy(&out.stderr).to_string(),
        )
    };
    let linear = || rod_gltf([0.5, 0.0, 0.0], &[0.0, 10.0], &[0.0, 1.0], "LINEAR");
    // 6 in 5 time units: 1.2c.
    let (code, err) = export(
        rod_gltf([6.0, 0.0, 0.0], &[0.0, 5.0], &[0.0, 1.0], "LINEAR"),
        "",
    );
    assert_eq!(code, Some(1), "{err}");
    assert!(
        err.contains("\"rod\"") && err.contains("from 0 to 5") && err.contains("1.200000c"),
        "{err}"
    );
    let (code, err) = export(
        rod_gltf([0.5, 0.0, 0.0], &[0.0, 10.0], &[0.0, 1.0], "STEP"),
        "",
    );
    assert_eq!(code, Some(1), "{err}");
    assert!(err.contains("rod.gltf") && err.contains("STEP"), "{err}");
    let (code, err) = export(
        linear(),
        "spin = { axis = [0.0, 1.0, 0.0], period = 100.0 }\n",
    );
    assert_eq!(code, Some(1), "{err}");
    assert!(
        err.contains("\"rod\"") && err.contains("does not also turn"),
        "{err}"
    );
    let (code, err) = export(
        linear(),
        "motion = { kind = \"accelerated\", acceleration = [0.0, 0.0, 0.01] }\n",
    );
    assert_eq!(code, Some(1), "{err}");
    assert!(err.contains("on an inertial world line"), "{err}");
    // The tracer says it does not follow it.
    std::fs::write(dir.join("rod.gltf"), linear()).unwrap();
    let text = scene(DVec3::new(0.0, 0.0, -20.0), DVec3::ZERO, (0.0, 1.0, 2))
        .replace("rod.glb", "rod.gltf");
    std::fs::write(dir.join("s.toml"), text).unwrap();
    let out = relexport()
        .arg("trace")
        .arg(dir.join("s.toml"))
        .arg("--output")
        .arg(dir.join("traced.png"))
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(err.contains("does not follow shape animation"), "{err}");
}
