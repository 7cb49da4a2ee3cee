//! The `relexport` command end to end: export, read back, validate, determinism, shards.

use crate::common::*;
use relexport_exporters::export::load_scene;
use std::path::{Path, PathBuf};

fn export(scene: &Path, out: &Path, extra: &[&str]) {
    let o = relexport()
        .arg("export")
        .arg(scene)
        .arg("-o")
        .arg(out)
        .args(extra)
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "export {} failed:\n{}",
        scene.display(),
        String::from_utf8_lossy(&o.stderr)
    );
}

fn example(name: &str) -> PathBuf {
    repo().join("examples").join(name)
}

#[test]
fn export_reads_back_with_the_right_names_counts_and_values() {
    let scene = example("plate2_two_ships.toml");
    let out = scratch("readback");
    export(&scene, &out, &["--frames", "0..12", "--quiet"]);
    let m = manifest(&out);
    assert_eq!(m.format, "relexport-sequence");
    assert_eq!(m.version, 1);
    assert_eq!(m.scene, "two ships");
    assert_eq!(m.frame_count, 241);
    assert_eq!(m.frames.len(), 13);
    assert_eq!(m.camera.fov_deg, 60.0);
    assert_eq!(m.camera.resolution, [1280, 720]);
    let loaded = load_scene(&scene).unwrap();
    let plan = &loaded.plan;
    for entry in &m.frames {
        assert_eq!(entry.file, format!("frame_{:05}.glb", entry.index));
        assert!((entry.observer_time - plan.scene.time.observer_time(entry.index)).abs() < 1e-12);
        let bytes = std::fs::read(out.join(&entry.file)).unwrap();
        let doc = gltf::Gltf::from_slice(&bytes).unwrap();
        assert!(doc.extensions_used().any(|e| e == "KHR_materials_unlit"));
        assert_eq!(doc.extensions_required().count(), 0);
        let names: Vec<String> = doc.nodes().map(|n| n.name().unwrap().to_string()).collect();
        assert_eq!(names, ["front ship", "rear ship", "observer"]);
        let frame = plan.frame(entry.index);
        let mut vertices = 0;
        let mut triangles = 0;
        for (node, (obj, data)) in doc.nodes().zip(plan.objects.iter().zip(&frame.objects)) {
            let extras: serde_json::Value =
                serde_json::from_str(node.extras().as_ref().unwrap().get()).unwrap();
            assert!((extras["gamma"].as_f64().unwrap() - obj.gamma).abs() < 1e-12);
            assert_eq!(extras["beta"][2].as_f64().unwrap(), obj.beta.vector().z);
            assert_eq!(
                node.transform().matrix(),
                gltf::scene::Transform::Decomposed {
                    translation: [0.0; 3],
                    rotation: [0.0, 0.0, 0.0, 1.0],
                    scale: [1.0; 3],
                }
                .matrix()
            );
            let prim = node.mesh().unwrap().primitives().next().unwrap();
            assert!(prim.material().unlit());
            let attr = |name: &str| {
                prim.attributes()
                    .find(|(s, _)| s.to_string() == name)
                    .unwrap_or_else(|| panic!("no {name}"))
                    .1
            };
            let pos_acc = attr("POSITION");
            let pos = read_vec3(&doc, &pos_acc);
            let col = read_vec3(&doc, &attr("COLOR_0"));
            let hdr = read_vec3(&doc, &attr("_RGB_HDR"));
            let rel = read_vec3(&doc, &attr("_RELATIVITY"));
            assert_eq!(pos.len(), obj.vertex_count());
            for i in 0..pos.len() {
                assert_eq!(pos[i], data.positions[i].to_array().map(|x| x as f32));
                assert_eq!(hdr[i], data.rgb_hdr[i].to_array().map(|x| x as f32));
                assert!(col[i].iter().all(|c| (0.0..=1.0).contains(c)));
                assert_eq!(
                    rel[i],
                    [
                        data.doppler[i] as f32,
                        data.clock[i] as f32,
                        data.light_time[i] as f32
                    ]
                );
                assert!(rel[i][0] > 0.0 && rel[i][2] > 0.0);
            }
            // POSITION bounds are the exact f32 extremes.
            let lo: Vec<f32> = (0..3)
                .map(|k| pos.iter().map(|p| p[k]).fold(f32::INFINITY, f32::min))
                .collect();
            let hi: Vec<f32> = (0..3)
                .map(|k| pos.iter().map(|p| p[k]).fold(f32::NEG_INFINITY, f32::max))
                .collect();
            let as_f32 = |v: &serde_json::Value| -> Vec<f32> {
                v.as_array()
                    .unwrap()
                    .iter()
                    .map(|x| x.as_f64().unwrap() as f32)
                    .collect()
            };
            assert_eq!(as_f32(&pos_acc.min().unwrap()), lo);
            assert_eq!(as_f32(&pos_acc.max().unwrap()), hi);
            vertices += pos.len();
            triangles += prim.indices().unwrap().count() / 3;
        }
        assert_eq!(entry.vertices, vertices);
        assert_eq!(entry.triangles, triangles);
        let camera_node = doc.nodes().last().unwrap();
        let cam = camera_node.camera().unwrap();
        match cam.projection() {
            gltf::camera::Projection::Perspective(p) => {
                assert!((p.yfov() - 60f32.to_radians()).abs() < 1e-6);
                assert!((p.aspect_ratio().unwrap() - 1280.0 / 720.0).abs() < 1e-6);
            }
            _ => panic!("perspective camera expected"),
        }
    }
    // Nothing half-written is left behind.
    for e in std::fs::read_dir(&out).unwrap() {
        let name = e.unwrap().file_name().into_string().unwrap();
        assert!(!name.ends_with(".tmp"), "{name}");
    }
}

#[test]
fn every_bundled_example_passes_gltf_validator() {
    let mut files = Vec::new();
    for scene in std::fs::read_dir(repo().join("examples")).unwrap() {
        let scene = scene.unwrap().path();
        if scene.extension().is_none_or(|e| e != "toml") {
            continue;
        }
        let loaded = load_scene(&scene).unwrap();
        let last = loaded.plan.scene.time.frames - 1;
        let out = scratch("validate");
        for k in [0, last / 2, last] {
            export(&scene, &out, &["--frames", &k.to_string(), "--quiet"]);
            files.push(out.join(format!("frame_{k:05}.glb")));
        }
    }
    assert!(files.len() >= 15, "all five examples exported");
    assert_valid_gltf(&files);
}

#[test]
fn validator_really_rejects_a_broken_file() {
    // The validation test means something only if the validator fails bad files.
    let modules = validator_modules();
    let out = scratch("broken");
    export(
        &example("terrell_cube.toml"),
        &out,
        &["--frames", "0", "--quiet"],
    );
    let path = out.join("frame_00000.glb");
    let mut bytes = std::fs::read(&path).unwrap();
    // Corrupt the JSON chunk: the first accessor's count becomes all nines (same length, so the
    // chunk stays well-formed), larger than its buffer view holds.
    let text = String::from_utf8_lossy(&bytes[20..]).into_owned();
    let mut at = text.find("\"count\":").unwrap() + 20 + 8;
    let before = bytes.clone();
    while bytes[at].is_ascii_digit() {
        bytes[at] = b'9';
        at += 1;
    }
    assert_ne!(before, bytes, "the count changed");
    std::fs::write(&path, &bytes).unwrap();
    let o = std::process::Command::new("node")
        .arg(repo().join("scripts/validate_gltf.mjs"))
        .arg(&path)
        .env("RELEXPORT_NODE_MODULES", &modules)
        .output()
        .unwrap();
    assert_eq!(
        o.status.code(),
        Some(1),
        "{}",
        String::from_utf8_lossy(&o.stdout)
    );
}

#[test]
fn re_export_is_byte_identical_whatever_the_thread_count() {
    // Frames, the bundle and the manifest alike.
    let scene = example("plate6_board.toml");
    let (a, b) = (scratch("det-a"), scratch("det-b"));
    export(
        &scene,
        &a,
        &["--frames", "0..7", "--jobs", "1", "--quiet", "--bundle"],
    );
    export(
        &scene,
        &b,
        &["--frames", "0..7", "--jobs", "2", "--quiet", "--bundle"],
    );
    let mut names: Vec<_> = std::fs::read_dir(&a)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    names.sort();
    assert_eq!(
        names.len(),
        11,
        "8 frames, the bundle, the manifest and its lock: {names:?}"
    );
    for n in names {
        assert_eq!(
            std::fs::read(a.join(&n)).unwrap(),
            std::fs::read(b.join(&n)).unwrap(),
            "{n:?}"
        );
    }
}

#[test]
fn shards_merge_into_one_sequence() {
    let dir = scratch("shards");
    let scene = dir.join("s.toml");
    std::fs::write(
        &scene,
        "name = \"shards\"\n[time]\nend = 9.0\nframes = 10\n[[object]]\nname = \"a\"\nmesh = \"builtin:sphere\"\nposition = [0.0, 0.0, -5.0]\nvelocity = [0.5, 0.0, 0.0]\n",
    )
    .unwrap();
    let (whole, sharded) = (dir.join("whole"), dir.join("sharded"));
    export(&scene, &whole, &["--quiet"]);
    export(&scene, &sharded, &["--frames", "5..9", "--quiet"]);
    assert_eq!(manifest(&sharded).frames.len(), 5);
    export(&scene, &sharded, &["--frames", "0..=4", "--quiet"]);
    assert_eq!(
        std::fs::read(whole.join("sequence.json")).unwrap(),
        std::fs::read(sharded.join("sequence.json")).unwrap()
    );
    for k in 0..10 {
        let f = format!("frame_{k:05}.glb");
        assert_eq!(
            std::fs::read(whole.join(&f)).unwrap(),
            std::fs::read(sharded.join(&f)).unwrap()
        );
    }
}

#[test]
fn check_prints_the_plan() {
    let o = relexport()
        .arg("check")
        .arg(example("plate4_city.toml"))
        .output()
        .unwrap();
    assert!(o.status.success());
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(text.contains("scene \"city at 0.9c\""), "{text}");
    assert!(text.contains("γ = 2.294157"), "observer γ at 0.9c: {text}");
    assert!(text.contains("\"block 0L\""));
    assert!(text.contains("light-cone solve"));
    let dir = scratch("check");
    let scene = dir.join("s.toml");
    std::fs::write(
        &scene,
        "[observer]\nvelocity = [0.5, 0.0, 0.0]\n[[object]]\nname = \"rider\"\nmesh = \"builtin:cube\"\nvelocity = [0.5, 0.0, 0.0]\n",
    )
    .unwrap();
    let o = relexport().arg("check").arg(&scene).output().unwrap();
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(
        text.contains("static relative to observer: geometry computed once"),
        "{text}"
    );
}

#[test]
fn help_lists_the_commands() {
    let o = relexport().arg("--help").output().unwrap();
    assert!(o.status.success());
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(text.contains("export") && text.contains("check"), "{text}");
    let o = relexport().args(["export", "--help"]).output().unwrap();
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(text.contains("--frames") && text.contains("--jobs") && text.contains("--quiet"));
}

#[test]
fn bundle_is_one_node_per_frame_shown_by_step_keys_half_a_frame_early() {
    let out = scratch("bundle");
    export(
        &example("terrell_cube.toml"),
        &out,
        &["--frames", "10..15", "--bundle", "--quiet"],
    );
    let m = manifest(&out);
    assert_eq!(m.bundle.len(), 1);
    // A part of the scene: the bundle is named by its range, so shards never share one.
    assert_eq!(m.bundle[0].file, "sequence_00010-00015.glb");
    assert_eq!(m.bundle[0].frames, [10, 15]);
    let path = out.join("sequence_00010-00015.glb");
    assert_valid_gltf(std::slice::from_ref(&path));
    let bytes = std::fs::read(&path).unwrap();
    let doc = gltf::Gltf::from_slice(&bytes).unwrap();
    assert!(doc.extensions_required().next().is_none());
    let fps = 24.0f64;
    let frame_nodes: Vec<_> = doc
        .nodes()
        .filter(|n| n.name().is_some_and(|s| s.starts_with("frame_")))
        .collect();
    assert_eq!(frame_nodes.len(), 6);
    let anims: Vec<_> = doc.animations().collect();
    assert_eq!(anims.len(), 1);
    let mut animated = Vec::new();
    for ch in anims[0].channels() {
        let node = ch.target().node();
        assert_eq!(ch.target().property(), gltf::animation::Property::Scale);
        let sampler = ch.sampler();
        assert_eq!(
            sampler.interpolation(),
            gltf::animation::Interpolation::Step
        );
        let k: u32 = node.name().unwrap()["frame_".len()..].parse().unwrap();
        // The frame's children are its objects, with the per-frame file's vertex counts.
        let count: usize = node
            .children()
            .map(|c| {
                c.mesh()
                    .unwrap()
                    .primitives()
                    .next()
                    .unwrap()
                    .get(&gltf::Semantic::Positions)
                    .unwrap()
                    .count()
            })
            .sum();
        assert_eq!(
            count,
            m.frames.iter().find(|f| f.index == k).unwrap().vertices
        );
        // Times and scales: hidden from 0, shown from (k - ½)/fps, hidden again at (k + ½)/fps.
        let input = sampler.input();
        let blob = doc.blob.as_ref().unwrap();
        let at = input.view().unwrap().offset() + input.offset();
        let times: Vec<f32> = (0..input.count())
            .map(|i| f32::from_le_bytes(blob[at + 4 * i..at + 4 * i + 4].try_into().unwrap()))
            .collect();
        let scales = read_vec3(&doc, &sampler.output());
        let on = ((f64::from(k) - 0.5) / fps) as f32;
        let off = ((f64::from(k) + 0.5) / fps) as f32;
        assert_eq!(times, vec![0.0, on, off], "frame {k}");
        assert_eq!(scales, vec![[0.0; 3], [1.0; 3], [0.0; 3]], "frame {k}");
        animated.push(k);
    }
    animated.sort();
    assert_eq!(animated, (10..=15).collect::<Vec<_>>());
}

#[test]
fn bundle_splits_above_the_size_limit_and_refuses_pov() {
    let out = scratch("bundle-split");
    export(
        &example("penrose_sphere.toml"),
        &out,
        &[
            "--frames",
            "0..11",
            "--bundle",
            "--bundle-max-mb",
            "1",
            "--quiet",
        ],
    );
    let m = manifest(&out);
    assert!(m.bundle.len() >= 3, "{:?}", m.bundle);
    let mut next = 0;
    for (i, b) in m.bundle.iter().enumerate() {
        assert_eq!(b.file, format!("sequence_00000-00011_{i:03}.glb"));
        assert_eq!(b.frames[0], next, "consecutive ranges");
        next = b.frames[1] + 1;
        let size = std::fs::metadata(out.join(&b.file)).unwrap().len();
        assert!(
            size <= (1 << 20) + 64 * 1024 || b.frames[0] == b.frames[1],
            "{} is {size} bytes",
            b.file
        );
    }
    assert_eq!(next, 12);
    assert!(!out.join("sequence.glb").exists());
    // Re-exported unsplit into the same folder: the split files go, nothing stale is left.
    export(
        &example("penrose_sphere.toml"),
        &out,
        &["--frames", "0..11", "--bundle", "--quiet"],
    );
    assert_eq!(manifest(&out).bundle.len(), 1);
    assert!(out.join("sequence_00000-00011.glb").exists());
    assert!(!out.join("sequence_00000-00011_000.glb").exists());
    let pov_out = scratch("bundle-pov").join("out");
    let o = relexport()
        .arg("export")
        .arg(example("terrell_cube.toml"))
        .arg("-o")
        .arg(&pov_out)
        .args(["--bundle", "--format", "pov", "--quiet"])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--bundle"));
    assert!(!pov_out.exists(), "no output folder on a usage error");
}

#[test]
fn reused_encoder_buffers_give_the_bytes_of_a_fresh_encoding() {
    // The city plate: many objects, subdivided frames of different sizes, so buffers shrink and
    // grow between frames; and a scene whose colours cannot change and whose second object is
    // static relative to the observer, so its shared buffers are converted once and reused.
    let dir = scratch("reused-encoder");
    let constant = dir.join("constant.toml");
    std::fs::write(
        &constant,
        "[time]\nframes = 4\nend = 3.0\n[effects]\ndoppler = false\nsearchlight = false\n\
         [[object]]\nname = \"moving\"\nmesh = \"builtin:sphere\"\nposition = [-3.0, 0.0, -9.0]\n\
         velocity = [0.7, 0.0, 0.0]\n\
         [[object]]\nname = \"static\"\nmesh = \"builtin:cube\"\nposition = [2.0, 0.0, -6.0]\n",
    )
    .unwrap();
    for (scene, frames) in [
        (example("plate4_city.toml"), vec![80, 0, 120, 80]),
        (constant, vec![0, 1, 3, 2]),
    ] {
        check_reused_buffers(&scene, &frames);
    }
}

fn check_reused_buffers(scene: &Path, frames: &[u32]) {
    use relexport_exporters::gltf_writer::{encode, encode_into, EncodedFrame};
    let loaded = load_scene(scene).unwrap();
    let plan = &loaded.plan;
    let mut buffers = EncodedFrame::default();
    for &k in frames {
        let frame = plan.frame(k);
        let mut fresh = Vec::new();
        encode(plan, &frame)
            .unwrap()
            .write(plan, &mut fresh)
            .unwrap();
        encode_into(plan, &frame, &mut buffers).unwrap();
        let mut reused = Vec::new();
        buffers.write(plan, &mut reused).unwrap();
        assert!(
            fresh == reused,
            "frame {k}: reused buffers wrote other bytes"
        );
        // The POSITION bounds fused into the conversion are the exact f32 extremes.
        for (obj, data) in buffers.objects.iter().zip(&frame.objects) {
            let (lo, hi) = obj.position_bounds;
            for k in 0..3 {
                let v = data.positions.iter().map(|p| p[k] as f32);
                assert_eq!(lo[k], v.clone().fold(f32::INFINITY, f32::min));
                assert_eq!(hi[k], v.fold(f32::NEG_INFINITY, f32::max));
            }
        }
    }
}

#[test]
fn timings_show_every_stage_next_to_the_whole_command() {
    let out = scratch("timings");
    let o = relexport()
        .args(["export", "--quiet", "--timings", "--frames", "60..63", "-o"])
        .arg(&out)
        .arg(example("plate4_city.toml"))
        .output()
        .unwrap();
    assert!(o.status.success());
    let text = String::from_utf8_lossy(&o.stderr);
    let secs = |label: &str| -> f64 {
        let line = text
            .lines()
            .find(|l| l.trim_start().starts_with(label))
            .unwrap_or_else(|| panic!("no {label} line in:\n{text}"));
        line.trim_start()[label.len()..]
            .split_whitespace()
            .next()
            .unwrap()
            .parse()
            .unwrap()
    };
    let whole = secs("timings: whole command");
    let stages: f64 = [
        "solve",
        "colour",
        "subdivision decisions",
        "refinement",
        "encode",
        "write",
    ]
    .iter()
    .map(|s| secs(s))
    .sum();
    assert!(text.contains("4 frame(s)"), "{text}");
    // The city subdivides: its decisions and refinement take measurable time.
    assert!(
        secs("subdivision decisions") > 0.0 && secs("refinement") > 0.0,
        "{text}"
    );
    // Stage times are worker times: at most the whole command times the workers.
    assert!(stages > 0.0 && stages <= whole * 2.0 + 0.05, "{text}");
    assert!(
        secs("load scene and meshes") + secs("plan") <= whole,
        "{text}"
    );
}

#[test]
fn a_value_not_finite_in_f32_is_refused_with_the_first_vertex_it_reaches() {
    use relexport_exporters::gltf_writer::encode;
    use relexport_exporters::ExportError;
    let loaded = load_scene(&example("plate2_two_ships.toml")).unwrap();
    let plan = &loaded.plan;
    let mut frame = plan.frame(3);
    // Finite in f64, infinite in f32, at two vertices: the lower one is reported.
    let rgb = std::sync::Arc::make_mut(&mut frame.objects[1].rgb_hdr);
    let last = rgb.len() - 1;
    rgb[last].y = 1e39;
    rgb[2].z = -3e38 * 10.0;
    match encode(plan, &frame) {
        Err(ExportError::NonFinite {
            frame: 3,
            object,
            vertex: 2,
            what: "_RGB_HDR",
            value,
        }) => {
            assert_eq!(object, "rear ship");
            assert_eq!(value, -3e39);
        }
        other => panic!("expected the non-finite error of vertex 2, got {other:?}"),
    }
}

/// The .glb of `frame` as the bundle writer converts it ([`encode`](relexport_exporters::gltf_writer::encode)).
fn converted_frame(plan: &relexport::Plan, frame: &relexport::Frame) -> Vec<u8> {
    let mut bytes = Vec::new();
    relexport_exporters::gltf_writer::encode(plan, frame)
        .unwrap()
        .write(plan, &mut bytes)
        .unwrap();
    bytes
}

#[test]
fn a_frame_streamed_to_its_file_refuses_a_value_not_finite_in_f32_and_leaves_no_file() {
    use relexport_exporters::files::write_atomic_with;
    use relexport_exporters::gltf_writer::StreamWriter;
    use relexport_exporters::ExportError;
    let loaded = load_scene(&example("plate2_two_ships.toml")).unwrap();
    let plan = &loaded.plan;
    let dir = scratch("stream_not_finite");
    let path = dir.join("frame.glb");
    let expect = |result: Result<(), ExportError>, vertex: usize, what: &str, value: f64| {
        match result {
            Err(ExportError::NonFinite {
                frame: 3,
                object,
                vertex: v,
                what: w,
                value: x,
            }) if v == vertex && w == what && x == value => assert_eq!(object, "rear ship"),
            other => panic!("expected {what} of vertex {vertex} refused, got {other:?}"),
        }
        assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 0, "no file left");
    };
    let stream = |frame: &relexport::Frame| {
        let mut writer = StreamWriter::default();
        let prepared = writer.prepare(plan, frame)?;
        write_atomic_with(&path, |w| prepared.write(w))
    };
    // Colours and _RELATIVITY are checked as they are written, positions before (their bounds).
    let mut frame = plan.frame(3);
    let rgb = std::sync::Arc::make_mut(&mut frame.objects[1].rgb_hdr);
    let last = rgb.len() - 1;
    rgb[last].y = 1e39;
    rgb[2].z = -3e39;
    expect(stream(&frame), 2, "_RGB_HDR", -3e39);
    let mut frame = plan.frame(3);
    frame.objects[1].clock[4] = f64::NAN;
    frame.objects[1].clock[1] = 1e40;
    expect(stream(&frame), 1, "_RELATIVITY", 1e40);
    let mut frame = plan.frame(3);
    let positions = std::sync::Arc::make_mut(&mut frame.objects[1].positions);
    positions[5].x = f64::NAN;
    positions[3].y = 4e38;
    expect(stream(&frame), 3, "position", 4e38);
    // The same frame unchanged streams to the bytes the converted frame writes.
    let frame = plan.frame(3);
    stream(&frame).unwrap();
    let converted = converted_frame(plan, &frame);
    assert!(std::fs::read(&path).unwrap() == converted, "same bytes");
    // With the solve's own f32 copies (what `export` streams): the same bytes again.
    let mut frame = relexport::Frame::default();
    plan.frame_with(3, &mut frame, relexport::FrameOutputs::FILE);
    assert!(frame.objects.iter().all(|o| o.written_f32().is_some()));
    stream(&frame).unwrap();
    assert!(
        std::fs::read(&path).unwrap() == converted,
        "same bytes from the f32 copies"
    );
    std::fs::remove_file(&path).unwrap();
    // A copy the solve found not finite is refused with the vertex and value it reported.
    frame.objects[1].f32_vertices.relativity_problem = Some((7, 1e40));
    expect(stream(&frame), 7, "_RELATIVITY", 1e40);
    // Positions are checked through their bounds, f32 copies or not.
    let positions = std::sync::Arc::make_mut(&mut frame.objects[1].positions);
    positions[3].y = 4e38;
    frame.objects[1].original_bounds.max.y = 4e38;
    expect(stream(&frame), 3, "position", 4e38);
}

#[test]
fn an_export_with_constant_colours_keeps_only_the_f32_copies_of_d_clock_and_light_time() {
    // Plate 2's ships with Doppler colour and subdivision off: neither their colours nor their
    // triangles can depend on D, so the frames export streams hold D, clock and light time in
    // f32 only, and write the same bytes.
    let dir = scratch("f32_only");
    let ship = example("meshes/ship.obj");
    let text = std::fs::read_to_string(example("plate2_two_ships.toml")).unwrap();
    // Betts' plates have no shadows (which would light each vertex on its own).
    assert!(text.contains("shadows = false"));
    let text = text
        .replace("doppler = true", "doppler = false")
        .replace("searchlight = true", "searchlight = false")
        .replace("[[light]]", "[accuracy]\nsubdivide = false\n\n[[light]]")
        .replace(
            "\"meshes/ship.obj\"",
            &format!("{:?}", ship.display().to_string()),
        );
    let scene = dir.join("ships.toml");
    std::fs::write(&scene, text).unwrap();
    let plan = &load_scene(&scene).unwrap().plan;
    let mut frame = relexport::Frame::default();
    plan.frame_with(2, &mut frame, relexport::FrameOutputs::FILE);
    for o in &frame.objects {
        assert!(o.written_f32().is_some());
        assert!(o.doppler.is_empty() && o.clock.is_empty() && o.light_time.is_empty());
    }
    let full = plan.frame(2);
    assert!(full
        .objects
        .iter()
        .all(|o| o.doppler.len() == o.positions.len()));
    let write = |f: &relexport::Frame, name: &str| {
        let mut writer = relexport_exporters::gltf_writer::StreamWriter::default();
        let prepared = writer.prepare(plan, f).unwrap();
        let path = dir.join(name);
        relexport_exporters::files::write_atomic_with(&path, |w| prepared.write(w)).unwrap();
        std::fs::read(path).unwrap()
    };
    assert!(
        write(&frame, "a.glb") == write(&full, "b.glb"),
        "same bytes"
    );
    let bundled = converted_frame(plan, &frame);
    assert!(
        bundled == write(&full, "c.glb"),
        "converted from the copies: same bytes"
    );
}

#[test]
fn workers_share_the_plan_s_constant_colours_converted_once() {
    use relexport_exporters::gltf_writer::{EncodedFrame, StreamWriter};
    // Without Doppler colour and searchlight a sphere's colours cannot change between frames:
    // converted once, the buffers every worker's clone starts from stay the ones written, and
    // the frames are the bytes the plain conversion writes.
    let scene = scratch("shared_colours").join("sphere.toml");
    std::fs::write(
        &scene,
        "[time]\nframes = 4\n[effects]\ndoppler = false\nsearchlight = false\n\
         [[object]]\nname = \"ball\"\nmesh = \"builtin:sphere\"\nsegments = 64\n\
         position = [0.0, 0.0, -10.0]\nvelocity = [0.8, 0.0, 0.0]\n",
    )
    .unwrap();
    let loaded = load_scene(&scene).unwrap();
    let plan = &loaded.plan;
    assert!(plan.objects[0].constant_colors().is_some());
    let shared = StreamWriter::new(plan, 0).unwrap();
    let converted = EncodedFrame::shared_with_frames(plan, 0).unwrap();
    for k in [0, 3] {
        let frame = plan.frame(k);
        let mut worker = shared.clone();
        let mut streamed = Vec::new();
        worker
            .prepare(plan, &frame)
            .unwrap()
            .write(&mut streamed)
            .unwrap();
        let (a, b) = (&worker.held().objects[0], &shared.held().objects[0]);
        assert!(std::sync::Arc::ptr_eq(&a.color, &b.color) && !a.color.is_empty());
        assert!(std::sync::Arc::ptr_eq(&a.rgb_hdr, &b.rgb_hdr));
        // A bundle worker's buffers keep the shared conversion too.
        let mut bundled = converted.clone();
        relexport_exporters::gltf_writer::encode_into(plan, &frame, &mut bundled).unwrap();
        let (a, b) = (&bundled.objects[0], &converted.objects[0]);
        assert!(std::sync::Arc::ptr_eq(&a.color, &b.color));
        assert!(
            streamed == converted_frame(plan, &frame),
            "frame {k}: same bytes"
        );
    }
}

#[test]
fn meshes_writes_each_object_s_mesh_as_the_scene_loads_it() {
    // The OBJ files `relexport meshes` writes, used in place of the builtins and the ship file,
    // give a plan with the same rest meshes; a missing mesh file is named, nothing written.
    let dir = scratch("meshes");
    let meshes = |scene: &Path, out: &str| {
        relexport()
            .arg("meshes")
            .arg(scene)
            .arg("-o")
            .arg(dir.join(out))
            .output()
            .unwrap()
    };
    let example = repo().join("examples/plate2_two_ships.toml");
    let o = meshes(&example, "out");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let listed = String::from_utf8_lossy(&o.stdout).into_owned();
    let original = load_scene(&example).unwrap();
    assert_eq!(
        listed.lines().count(),
        original.plan.objects.len(),
        "{listed}"
    );
    let text = std::fs::read_to_string(&example).unwrap();
    let mut rewritten = String::new();
    let mut index = 0;
    for line in text.lines() {
        if line.trim_start().starts_with("mesh = ") {
            let file = dir.join("out").join(format!("object_{index:03}.obj"));
            rewritten += &format!("mesh = {:?}\n", file.display().to_string());
            index += 1;
        } else {
            rewritten += &format!("{line}\n");
        }
    }
    let scene = dir.join("scene.toml");
    std::fs::write(&scene, rewritten).unwrap();
    let again = load_scene(&scene).unwrap();
    for i in 0..original.plan.objects.len() {
        let (a, b) = (&original.plan.objects[i], &again.plan.objects[i]);
        assert_eq!(a.rest_positions(), b.rest_positions(), "object {i}");
        assert_eq!(a.triangles(), b.triangles(), "object {i}");
    }
    let bad = dir.join("bad.toml");
    std::fs::write(
        &bad,
        "[[object]]\nname = \"ghost\"\nmesh = \"no_such.obj\"\n",
    )
    .unwrap();
    let o = meshes(&bad, "bad-out");
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success() && err.contains("no_such.obj"), "{err}");
    assert!(!dir.join("bad-out").exists());
}
