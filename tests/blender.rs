//! The Blender path (exporters/blender) with the real Blender, as the PyPI `bpy` 4.5 LTS module:
//! imports checked against the .glb files and the manifest under several Python hash seeds,
//! frame k on Blender frame k at 24, 25, 29.97 and 30 fps, a Cycles render against the preview, and
//! the extension zip installed and used.

use crate::common::*;
use std::path::{Path, PathBuf};

fn blender_python() -> PathBuf {
    installed(
        "RELEXPORT_BLENDER_PYTHON",
        "venv-bpy/bin/python",
        "Python with bpy",
    )
}

/// A Blender Python process with the relexport_blender module importable and its own,
/// empty Blender user folder.
fn bpy(seed: u32, home: &Path) -> std::process::Command {
    let mut c = std::process::Command::new(blender_python());
    c.env("PYTHONPATH", repo().join("exporters/blender"))
        .env("PYTHONHASHSEED", seed.to_string())
        .env("HOME", home);
    c
}

fn run(mut c: std::process::Command, what: &str) -> String {
    let o = c.output().unwrap();
    assert!(
        o.status.success(),
        "{what} failed:\n{}\n{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// A lamp passing at 0.8c and a lit box: emission and reflection, two objects per frame.
fn scene(frames: u32, fps: f64, segments: u32) -> String {
    lamp(frames, fps, segments, 0.3)
        + r#"
[[object]]
name = "box"
mesh = "builtin:cube"
segments = 2
position = [0.0, -2.5, -9.0]
velocity = [-0.5, 0.0, 0.0]
albedo = [0.6, 0.6, 0.6]
"#
}

/// The lamp alone, with emission `radiance`.
fn lamp(frames: u32, fps: f64, segments: u32, radiance: f64) -> String {
    format!(
        r#"
name = "blender check"
[time]
start = -6.0
end = 6.0
frames = {frames}
fps = {fps}
[observer]
fov_deg = 60.0
resolution = [160, 90]
[ambient]
intensity = 0.0
[[light]]
direction = [0.0, 1.0, 0.3]
intensity = 0.3
[[object]]
name = "lamp"
mesh = "builtin:sphere"
segments = {segments}
position = [0.0, 0.0, -6.0]
velocity = [0.8, 0.0, 0.0]
emission = {{ blackbody_k = 5000, radiance = {radiance} }}
"#
    )
}

/// Exports `text` with `--bundle` plus `extra` flags; returns the scene file and the output.
fn export_bundle(text: &str, extra: &[&str]) -> (PathBuf, PathBuf) {
    let dir = scratch("blender");
    let scene = dir.join("scene.toml");
    std::fs::write(&scene, text).unwrap();
    let out = dir.join("out");
    let mut c = relexport();
    c.arg("export")
        .arg(&scene)
        .arg("-o")
        .arg(&out)
        .args(["--quiet", "--bundle"])
        .args(extra);
    run(c, "export");
    (scene, out)
}

/// What tests/blender/inspect_import.py found after importing `out`.
fn inspect(out: &Path, source: &str, seed: u32) -> serde_json::Value {
    let report = out.join(format!("inspect-{source}-{seed}.json"));
    let mut c = bpy(seed, &out.join("blender-home"));
    c.arg(repo().join("tests/blender/inspect_import.py"))
        .arg(out)
        .args(["--source", source, "--out"])
        .arg(&report);
    run(c, &format!("import ({source}, PYTHONHASHSEED={seed})"));
    serde_json::from_slice(&std::fs::read(&report).unwrap()).unwrap()
}

fn floats(v: &serde_json::Value) -> Vec<f32> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap() as f32)
        .collect()
}

/// Per object node of a per-frame .glb: (name, vertices, _RGB_HDR, _RELATIVITY), read with the
/// gltf crate.
fn glb_objects(path: &Path) -> Vec<(String, usize, Vec<f32>, Vec<f32>)> {
    let doc = gltf::Gltf::from_slice(&std::fs::read(path).unwrap()).unwrap();
    let mut v: Vec<_> = doc
        .nodes()
        .filter_map(|n| {
            let prim = n.mesh()?.primitives().next().unwrap();
            let attr = |name: &str| {
                let (_, a) = prim
                    .attributes()
                    .find(|(s, _)| *s == gltf::Semantic::Extras(name.to_string()))
                    .unwrap();
                read_vec3(&doc, &a)
                    .into_iter()
                    .flatten()
                    .collect::<Vec<f32>>()
            };
            let count = prim.get(&gltf::Semantic::Positions).unwrap().count();
            Some((
                n.name().unwrap().to_string(),
                count,
                attr("RGB_HDR"),
                attr("RELATIVITY"),
            ))
        })
        .collect();
    v.sort_by(|a, b| a.0.cmp(&b.0));
    v
}

#[test]
fn blender_imports_both_forms_with_the_values_of_the_glb_files() {
    let (_, out) = export_bundle(&scene(6, 24.0, 10), &[]);
    let m = manifest(&out);
    assert_eq!(m.bundle.len(), 1);
    for source in ["bundle", "frames"] {
        // Blender's glTF importer keys custom attributes by a Python set: a type mismatch
        // between them crashes at some hash seeds, so every import runs under several.
        for seed in [0u32, 1, 2, 12345] {
            let r = inspect(&out, source, seed);
            let at = format!("{source}, PYTHONHASHSEED={seed}");
            assert_eq!(r["source"], source, "{at}");
            assert_eq!(r["fps"].as_f64(), Some(24.0), "{at}");
            assert_eq!(r["frame_range"], serde_json::json!([0, 5]), "{at}");
            assert_eq!(r["camera"], "observer", "{at}");
            assert_eq!(r["cameras"], 1, "{at}");
            assert_eq!(r["resolution"], serde_json::json!([160, 90]), "{at}");
            assert_eq!(r["view_transform"], "Standard", "{at}");
            assert_eq!(r["relexport"]["scene"], "blender check", "{at}");
            assert_eq!(r["relexport"]["frame_count"], 6, "{at}");
            let frames = r["frames"].as_array().unwrap();
            assert_eq!(frames.len(), m.frames.len(), "{at}");
            for (f, entry) in frames.iter().zip(&m.frames) {
                assert_eq!(f["index"], entry.index, "{at}");
                assert_eq!(f["frame_prop"], entry.index, "{at}");
                assert_eq!(
                    f["observer_time"].as_f64(),
                    Some(entry.observer_time),
                    "{at}"
                );
                let expected = glb_objects(&out.join(&entry.file));
                let got = f["objects"].as_array().unwrap();
                assert_eq!(got.len(), expected.len(), "{at}: frame {}", entry.index);
                let total: usize = expected.iter().map(|e| e.1).sum();
                assert_eq!(total, entry.vertices, "{at}: manifest vertex count");
                for (g, (name, count, hdr, rel)) in got.iter().zip(&expected) {
                    let what = format!("{at}: frame {} object {name}", entry.index);
                    assert_eq!(g["name"], name.as_str(), "{what}");
                    assert_eq!(g["vertices"].as_u64(), Some(*count as u64), "{what}");
                    assert_eq!(g["material"], "relexport emission (_RGB_HDR)", "{what}");
                    assert_eq!(&floats(&g["rgb_hdr"]), hdr, "{what}: _RGB_HDR");
                    assert_eq!(&floats(&g["relativity"]), rel, "{what}: _RELATIVITY");
                }
            }
            for v in r["visible"].as_array().unwrap() {
                let f = v["blender_frame"].as_u64().unwrap();
                let entry = &m.frames[f as usize];
                assert_eq!(
                    v["shown"],
                    serde_json::json!([[entry.index, entry.vertices]]),
                    "{at}: Blender frame {f}"
                );
            }
        }
    }
}

#[test]
fn frame_k_shows_mesh_k_at_24_25_29_97_and_30_fps() {
    for (fps, extra) in [
        (24.0, &[][..]),
        (25.0, &[][..]),
        // NTSC: Blender plays 30/1.001 and its importer needs the rate set its own way.
        (30000.0 / 1001.0, &[][..]),
        // Large enough frames that the bundle splits into several files.
        (30.0, &["--bundle-max-mb", "1"][..]),
    ] {
        let segments = if fps == 30.0 { 96 } else { 12 };
        let (_, out) = export_bundle(&scene(48, fps, segments), extra);
        let m = manifest(&out);
        if fps == 30.0 {
            assert!(m.bundle.len() > 2, "split bundle: {:?}", m.bundle);
            let files: Vec<PathBuf> = m.bundle.iter().map(|b| out.join(&b.file)).collect();
            assert_valid_gltf(&files);
        }
        let r = inspect(&out, "bundle", 0);
        // Blender keeps fps_base in single precision.
        assert!(
            (r["fps"].as_f64().unwrap() / fps - 1.0).abs() < 1e-6,
            "{fps} fps: {}",
            r["fps"]
        );
        let visible = r["visible"].as_array().unwrap();
        assert_eq!(visible.len(), 48);
        for v in visible {
            let f = v["blender_frame"].as_u64().unwrap();
            let entry = &m.frames[f as usize];
            let expected = serde_json::json!([[entry.index, entry.vertices]]);
            assert_eq!(
                v["shown"], expected,
                "{fps} fps: Blender frame {f} must show frame {f} alone"
            );
            // From k − ½ to k + ½: exact keys at k/fps would fail the first of these.
            assert_eq!(v["before"], expected, "{fps} fps: at frame {f} − 0.4");
            assert_eq!(v["after"], expected, "{fps} fps: at frame {f} + 0.4");
        }
    }
}

/// Renders frame `k` of `out` with Cycles (160 × 90) and returns, at the brightest preview
/// pixel whose 3×3 neighbourhood has its colour within 4 levels (inside the image, away from
/// edges, where Cycles' pixel filter cannot mix in the background), the Cycles and the preview
/// colour.
fn cycles_and_preview_at_a_flat_spot(
    scene: &Path,
    out: &Path,
    k: u32,
    extra: &[&str],
) -> ([u8; 3], [u8; 3]) {
    let png = out.join(format!("cycles_{k}_{}.png", extra.len()));
    let mut c = bpy(0, &out.join("blender-home"));
    c.args(["-m", "relexport_blender", "render"])
        .arg(out)
        .args([
            "--frame",
            &k.to_string(),
            "--size",
            "160x90",
            "--samples",
            "16",
        ])
        .args(extra)
        .arg("-o")
        .arg(&png);
    run(c, "render");
    let cycles = image::open(&png).unwrap().to_rgb8();
    assert_eq!((cycles.width(), cycles.height()), (160, 90));
    let srgb = small_preview(scene, k).to_srgb8(1.0);
    let px = |x: u32, y: u32| {
        let i = 3 * (y * 160 + x) as usize;
        [srgb[i], srgb[i + 1], srgb[i + 2]]
    };
    let lit = |x: u32, y: u32| px(x, y).iter().map(|&c| u32::from(c)).sum::<u32>();
    let mut best = None;
    for y in 2..88 {
        for x in 2..158 {
            let c = px(x, y);
            let flat = (0..3).all(|dy| {
                (0..3).all(|dx| {
                    let n = px(x + dx - 1, y + dy - 1);
                    (0..3).all(|ch| n[ch].abs_diff(c[ch]) <= 4)
                })
            });
            if flat && lit(x, y) > 60 && best.is_none_or(|(_, _, l)| lit(x, y) > l) {
                best = Some((x, y, lit(x, y)));
            }
        }
    }
    let (x, y, _) = best.unwrap_or_else(|| panic!("frame {k}: something lit in view"));
    (cycles.get_pixel(x, y).0, px(x, y))
}

fn assert_close(got: [u8; 3], expected: [u8; 3], what: &str) {
    for ch in 0..3 {
        assert!(
            got[ch].abs_diff(expected[ch]) <= 4,
            "{what}: Cycles {got:?}, preview {expected:?}"
        );
    }
}

#[test]
fn cycles_renders_the_apparent_colour_of_two_frames() {
    let (scene, out) = export_bundle(&lamp(13, 24.0, 24, 0.3), &["--frames", "5..11"]);
    let mut colours = Vec::new();
    for k in [7u32, 10] {
        let (got, expected) = cycles_and_preview_at_a_flat_spot(&scene, &out, k, &[]);
        assert!(
            expected.iter().all(|&c| c < 250),
            "unclamped colour {expected:?}"
        );
        assert_close(got, expected, &format!("frame {k}"));
        colours.push(got);
    }
    // The lamp approaching, then receding: the brightest flat spot is bluer before than after.
    let ratio = |c: [u8; 3]| f64::from(c[2]) / f64::from(c[0].max(1));
    assert!(
        ratio(colours[0]) > 1.2 * ratio(colours[1]),
        "blue/red before {:?} vs after {:?}",
        colours[0],
        colours[1]
    );
}

#[test]
fn keep_hue_matches_the_preview_where_light_is_brighter_than_white() {
    // A hundred times brighter: the receding, reddened lamp's channels pass 1.
    let (scene, out) = export_bundle(&lamp(13, 24.0, 24, 30.0), &["--frames", "10"]);
    let (kept, expected) = cycles_and_preview_at_a_flat_spot(&scene, &out, 10, &["--keep-hue"]);
    assert!(
        expected.contains(&255),
        "the preview clamps here: {expected:?}"
    );
    assert_close(kept, expected, "--keep-hue");
    // Without it the view transform clips each channel: the same spot turns whiter.
    let (clipped, _) = cycles_and_preview_at_a_flat_spot(&scene, &out, 10, &[]);
    let min = |c: [u8; 3]| *c.iter().min().unwrap();
    assert!(
        u32::from(min(clipped)) > u32::from(min(kept)) + 20,
        "clipped {clipped:?} vs kept {kept:?}"
    );
}

#[test]
fn the_extension_zip_installs_and_imports() {
    let dir = scratch("blender-addon");
    let zip = dir.join("relexport_blender.zip");
    let mut c = std::process::Command::new("bash");
    c.arg(repo().join("scripts/blender_addon.sh")).arg(&zip);
    run(c, "scripts/blender_addon.sh");
    let (_, out) = export_bundle(&scene(4, 24.0, 8), &[]);
    let script = r#"
import sys, bpy
zip, seq = sys.argv[1], sys.argv[2]
assert "FINISHED" in bpy.ops.extensions.package_install_files(
    filepath=zip, repo="user_default", enable_on_install=True)
assert "bl_ext.user_default.relexport_blender" in bpy.context.preferences.addons.keys()
for o in list(bpy.data.objects):
    bpy.data.objects.remove(o)
assert "FINISHED" in bpy.ops.import_scene.relexport_sequence(filepath=seq)
names = sorted(o.name for o in bpy.data.objects if o.name.startswith("frame_"))
print("FRAMES", " ".join(names))
print("CAMERA", bpy.context.scene.camera.name)
# The binary's path lives in the extension's preferences, checked with `relexport --version`;
# the import records which relexport wrote the sequence (the scene panel shows both).
module = "bl_ext.user_default.relexport_blender"
bpy.context.preferences.addons[module].preferences.binary = sys.argv[3]
author = sys.modules[module + ".author"]
print("BINARY", author.find_binary(bpy.context.scene) == sys.argv[3], author.binary_version())
print("GENERATOR", bpy.context.scene["relexport"]["generator"])
# Disabling the extension leaves no property group behind; enabling it again brings them back.
assert hasattr(bpy.types.Object, "relativity") and hasattr(bpy.types.Scene, "relativity")
bpy.ops.preferences.addon_disable(module=module)
print("DISABLED", hasattr(bpy.types.Object, "relativity"), hasattr(bpy.types.Scene, "relativity"),
      hasattr(bpy.types, "RelexportObjectSettings"))
bpy.ops.preferences.addon_enable(module=module)
print("ENABLED", hasattr(bpy.types.Object, "relativity"), hasattr(bpy.types.Scene, "relativity"))
"#;
    let mut c = bpy(0, &dir.join("home"));
    c.env_remove("PYTHONPATH")
        .args(["-c", script])
        .arg(&zip)
        .arg(out.join("sequence.json"))
        .arg(env!("CARGO_BIN_EXE_relexport"));
    let stdout = run(c, "extension install");
    assert!(
        stdout.contains("FRAMES frame_00000 frame_00001 frame_00002 frame_00003"),
        "{stdout}"
    );
    assert!(stdout.contains("CAMERA observer"), "{stdout}");
    let version = String::from_utf8(relexport().arg("--version").output().unwrap().stdout).unwrap();
    assert!(
        stdout.contains(&format!("BINARY True {}", version.trim())),
        "{stdout}"
    );
    assert!(stdout.contains("GENERATOR relexport "), "{stdout}");
    assert!(stdout.contains("DISABLED False False False"), "{stdout}");
    assert!(stdout.contains("ENABLED True True"), "{stdout}");
}

#[test]
fn headless_errors_name_the_folder() {
    let dir = scratch("blender-bad");
    let mut c = bpy(0, &dir);
    c.args(["-m", "relexport_blender", "import"]).arg(&dir);
    let o = c.output().unwrap();
    assert_eq!(o.status.code(), Some(1));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains(&dir.join("sequence.json").display().to_string())
            && err.contains("no sequence.json"),
        "{err}"
    );
}

#[test]
fn blink_shader_follows_each_points_clock() {
    // An emissive cube at rest, its front face 9 from the observer: seen at t = 9.5 its clock
    // read 0.5 at emission (first half of a 2-unit period: on), at t = 10.5 it read 1.5 (off).
    let text = r#"
name = "blink"
[time]
start = 9.5
end = 10.5
frames = 2
[observer]
fov_deg = 30.0
resolution = [48, 48]
[ambient]
intensity = 0.0
[[object]]
name = "lamp"
mesh = "builtin:cube"
segments = 4
position = [0.0, 0.0, -10.0]
albedo = [0.0, 0.0, 0.0]
emission = { blackbody_k = 6500, radiance = 0.5 }
"#;
    let (_, out) = export_bundle(text, &[]);
    let centre = |k: u32, blink: bool| {
        let png = out.join(format!("blink_{k}_{blink}.png"));
        let mut c = bpy(0, &out.join("blender-home"));
        c.args(["-m", "relexport_blender", "render"])
            .arg(&out)
            .args(["--frame", &k.to_string(), "--samples", "4"])
            .args(if blink {
                &["--blink", "2"][..]
            } else {
                &[][..]
            })
            .arg("-o")
            .arg(&png);
        run(c, "render");
        let img = image::open(&png).unwrap().to_rgb8();
        img.get_pixel(24, 24)
            .0
            .iter()
            .map(|&c| u32::from(c))
            .sum::<u32>()
    };
    assert!(
        centre(0, false) > 300 && centre(1, false) > 300,
        "lit without blinking"
    );
    assert!(centre(0, true) > 300, "clock 0.5 of 2: on");
    assert!(centre(1, true) < 10, "clock 1.5 of 2: off");
}

/// The textured globe passing at 0.9c, rendered by Cycles from its frames (the baked texture
/// through the imported material) and by the preview: the same image inside the silhouette.
#[test]
fn cycles_renders_a_textured_globe_as_the_preview_draws_it() {
    let dir = scratch("blender-texture");
    std::fs::create_dir_all(dir.join("meshes")).unwrap();
    std::fs::copy(
        repo().join("examples/meshes/globe.png"),
        dir.join("meshes/globe.png"),
    )
    .unwrap();
    let scene = dir.join("globe.toml");
    std::fs::copy(repo().join("examples/textured_globe.toml"), &scene).unwrap();
    let out = dir.join("out");
    let mut c = relexport();
    c.arg("export")
        .arg(&scene)
        .arg("-o")
        .arg(&out)
        .args(["--quiet", "--frames", "5..7"]);
    run(c, "export");
    let (w, h) = (320u32, 180u32);
    let png = out.join("cycles.png");
    let mut c = bpy(0, &dir.join("blender-home"));
    c.args(["-m", "relexport_blender", "render"])
        .arg(&out)
        .args([
            "--frame",
            "6",
            "--size",
            &format!("{w}x{h}"),
            "--samples",
            "16",
        ])
        .arg("-o")
        .arg(&png);
    run(c, "render");
    let cycles = image::open(&png).unwrap().to_rgb8();
    let loaded = relexport_exporters::export::load_scene(&scene).unwrap();
    let preview = relexport_exporters::preview::render(
        &loaded.plan,
        None,
        6,
        &relexport_exporters::preview::PreviewOptions {
            size: Some([w, h]),
            ..Default::default()
        },
    );
    let srgb = preview.to_srgb8(1.0);
    let inside = |x: u32, y: u32| {
        (0..3).all(|dy| {
            (0..3).all(|dx| preview.coverage[((y + dy - 1) * w + x + dx - 1) as usize] != 0)
        })
    };
    let (mut sum, mut n, mut worst) = (0u64, 0u64, 0u8);
    for y in 1..h - 1 {
        for x in 1..w - 1 {
            if inside(x, y) {
                let i = 3 * (y * w + x) as usize;
                for ch in 0..3 {
                    let d = cycles.get_pixel(x, y)[ch].abs_diff(srgb[i + ch]);
                    sum += u64::from(d);
                    worst = worst.max(d);
                }
                n += 3;
            }
        }
    }
    assert!(n > 3 * 1500, "the globe in view: {n} values");
    let mean = sum as f64 / n as f64;
    // Measured 2.8 (Cycles' pixel filter blurs the 1-2 px graticule lines the preview samples
    // at pixel centres); per-vertex _RGB_HDR instead of the texture gives 8.9.
    assert!(mean < 4.5, "mean difference {mean} (of 255), worst {worst}");
}

/// Per object node of a .glb: name → rows of (POSITION, _RELATIVITY, _RGB_HDR), sorted by
/// position.
fn glb_rows(path: &Path, sorted: bool) -> std::collections::BTreeMap<String, Vec<[f32; 9]>> {
    let doc = gltf::Gltf::from_slice(&std::fs::read(path).unwrap()).unwrap();
    doc.nodes()
        .filter_map(|n| {
            let prim = n.mesh()?.primitives().next().unwrap();
            let get = |s: &gltf::Semantic| read_vec3(&doc, &prim.get(s).unwrap());
            let p = get(&gltf::Semantic::Positions);
            let r = get(&gltf::Semantic::Extras("RELATIVITY".to_string()));
            let c = get(&gltf::Semantic::Extras("RGB_HDR".to_string()));
            let mut rows: Vec<[f32; 9]> = p
                .iter()
                .zip(&r)
                .zip(&c)
                .map(|((p, r), c)| [p[0], p[1], p[2], r[0], r[1], r[2], c[0], c[1], c[2]])
                .collect();
            if sorted {
                rows.sort_by(|a, b| a.partial_cmp(b).unwrap());
            }
            Some((n.name().unwrap().to_string(), rows))
        })
        .collect()
}

/// The objects of two .glb frames have the same names and vertex counts, and every position,
/// `_RELATIVITY` and `_RGB_HDR` value agrees to 1e-5 relative (of values above 1, else absolute);
/// vertices compared in their order, or sorted when the two files may order them differently.
fn assert_frames_close(a: &Path, b: &Path, sorted: bool, what: &str) {
    assert_frames_close_but(a, b, (sorted, 0), what);
}

/// [`assert_frames_close`], but up to `flips` vertices per thousand of an object (at least one)
/// may differ in colour alone: in a scene with shadows a vertex on a shadow's edge is lit or not as the
/// single-precision values Blender keeps put it (its position and relativity still agree), and
/// so vertices may be added on one side and not the other (that edge refined otherwise; the
/// vertices are then matched by place, at least 90 % of them).
fn assert_frames_close_but(a: &Path, b: &Path, (sorted, flips): (bool, usize), what: &str) {
    let (a, b) = (glb_rows(a, sorted), glb_rows(b, sorted));
    assert_eq!(
        a.keys().collect::<Vec<_>>(),
        b.keys().collect::<Vec<_>>(),
        "{what}"
    );
    for (object, rows) in &a {
        let other = &b[object];
        let allowed = if flips > 0 {
            (rows.len() * flips / 1000).max(1)
        } else {
            0
        };
        let near = |x: &[f32; 9], y: &[f32; 9]| {
            (0..6).all(|i| (x[i] - y[i]).abs() <= 1e-5 * (1.0 + y[i].abs()))
        };
        let in_order = rows.len() == other.len() && rows.iter().zip(other).all(|(x, y)| near(x, y));
        if flips > 0 && !in_order {
            // A flipped vertex on a shadow's edge also refines that edge otherwise: the same
            // vertices but for added ones more or less (and numbered otherwise after them).
            assert!(
                rows.len().abs_diff(other.len()) <= rows.len() / 10,
                "{what}, {object}: {} vertices against {}",
                rows.len(),
                other.len()
            );
            // Each vertex of one frame matched with an unused vertex of the other at its place.
            let mut by_x: Vec<&[f32; 9]> = other.iter().collect();
            by_x.sort_by(|p, q| p[0].total_cmp(&q[0]));
            let mut used = vec![false; by_x.len()];
            let (mut apart, mut lit_otherwise) = (0, 0);
            for x in rows {
                let slack = 1e-5 * (1.0 + x[0].abs());
                let first = by_x.partition_point(|y| y[0] < x[0] - slack);
                let found = (first..by_x.len())
                    .take_while(|&k| by_x[k][0] <= x[0] + slack)
                    .find(|&k| !used[k] && near(x, by_x[k]));
                match found {
                    Some(k) => {
                        used[k] = true;
                        let y = by_x[k];
                        // Matched, but lit otherwise: a vertex near the shadow's edge.
                        if (6..9).any(|i| (x[i] - y[i]).abs() > 1e-4 * (1.0 + y[i].abs())) {
                            apart += 1;
                            lit_otherwise += 1;
                        }
                    }
                    None => apart += 1,
                }
            }
            apart += used.iter().filter(|u| !**u).count();
            // A shadow's edge refined otherwise re-triangulates the faces it crosses, whose added
            // vertices then lie elsewhere (measured: up to 7.4 % of the headlight's floor, the
            // others matched by place, 2 of them lit otherwise): at least 90 % matched, at most
            // the allowed few of them lit otherwise.
            let unmatched = apart - lit_otherwise;
            assert!(
                unmatched <= rows.len() / 10 && lit_otherwise <= allowed,
                "{what}, {object}: {unmatched} vertices unmatched, {lit_otherwise} lit otherwise \
                 ({} against {})",
                rows.len(),
                other.len()
            );
            continue;
        }
        let mut flipped = 0;
        for (x, y) in rows.iter().zip(other) {
            let colour_differs = (6..9).any(|i| (x[i] - y[i]).abs() > 1e-4 * (1.0 + y[i].abs()));
            let mut compared = 9;
            if colour_differs && flipped < allowed {
                flipped += 1;
                compared = 6;
            }
            for i in 0..compared {
                // Colours (the last three) are steep functions of D, up to d ln c / d ln D ≈ 100
                // where a shifted spectrum leaves the visible range; a turning body's D moves with
                // its points' single-precision positions (their velocity is ω × r), by ~10⁻⁷.
                let tolerance = if i < 6 { 1e-5 } else { 1e-4 };
                assert!(
                    (x[i] - y[i]).abs() <= tolerance * (1.0 + y[i].abs()),
                    "{what}, {object}: {x:?} vs {y:?}"
                );
            }
        }
    }
}

/// `python -m relexport_blender build SCENE -o BLEND` with this build's relexport, under hash
/// seed `seed`.
fn build_in_blender(
    seed: u32,
    home: &Path,
    scene: impl AsRef<std::ffi::OsStr>,
    blend: &Path,
    what: &str,
) {
    let mut c = bpy(seed, home);
    c.args(["-m", "relexport_blender", "build"])
        .arg(scene)
        .arg("-o")
        .arg(blend)
        .arg("--relexport")
        .arg(env!("CARGO_BIN_EXE_relexport"));
    run(c, what);
}

/// Runs tests/blender/author_scene.py: the test scene saved as `blend`, with `flags`, the
/// panel's report in `report`.
fn build_scene(home: &Path, blend: &Path, flags: &[&str], report: &Path) {
    let mut c = bpy(0, home);
    c.arg(repo().join("tests/blender/author_scene.py"))
        .arg(blend)
        .args(flags)
        .arg("--report")
        .arg(report);
    run(c, "building the Blender scene");
}

/// `python -m relexport_blender author BLEND -o OUT` with this build's relexport.
fn author_cmd(
    seed: u32,
    home: &Path,
    blend: &Path,
    out: &Path,
    extra: &[&str],
) -> std::process::Command {
    let mut c = bpy(seed, home);
    c.args(["-m", "relexport_blender", "author"])
        .arg(blend)
        .arg("-o")
        .arg(out)
        .arg("--relexport")
        .arg(env!("CARGO_BIN_EXE_relexport"))
        .args(extra);
    c
}

/// tests/blender/author_scene.py's scene, written by hand: the box as relexport's own cube
/// (Blender's rotation of 30° about +Z is 30° about relexport's +Y), the others (the ball with
/// its clock hand) from the meshes the author wrote, both suns.
const AUTHORED_BY_HAND: &str = r#"
name = "Scene"
[time]
start = 0.0
end = 0.25
frames = 7
fps = 24.0
[observer]
position = [0.0, 0.5, 0.0]
velocity = [0.0, 0.0, -0.3]
look = [0.0, 0.0, -1.0]
up = [0.0, 1.0, 0.0]
fov_deg = 32.268802171116
resolution = [320, 180]
[accuracy]
subdivide = false
[[object]]
name = "ball"
mesh = "../scene/meshes/ball.obj"
position = [3.0, 0.0, -16.0]
motion = { kind = "accelerated", acceleration = [-0.2, 0.0, 0.0], start_velocity = [0.5, 0.0, 0.0] }
[[object.pattern]]
length = 1.2
width = 0.6
period = 0.2
phase_deg = 20.0
axis = [0.0, 0.0, 1.0]
emission = { blackbody_k = 6500, radiance = 2.0 }
[[object]]
name = "box"
mesh = "builtin:cube"
rotation_deg = [0.0, 30.0, 0.0]
position = [-3.0, 0.5, -14.0]
velocity = [0.8, 0.0, 0.0]
albedo = [0.8, 0.2, 0.1]
[[object]]
name = "cone"
mesh = "../scene/meshes/cone.obj"
motion = { kind = "keyframes", keys = [[0.0, -0.2, -1.0, -12.0], [1.0, 0.2, -1.0, -12.0]] }
[[light]]
direction = [0.0, 0.7071067811865476, 0.7071067811865476]
spectrum = "rayleigh-jeans"
intensity = 0.5
[[light]]
direction = [0.0, 1.0, 0.0]
spectrum = { blackbody_k = 4500 }
intensity = 2.0
"#;

#[test]
fn a_blender_scene_authors_the_frames_of_its_hand_written_scene_file() {
    let dir = scratch("author");
    let blend = dir.join("street.blend");
    let home = dir.join("blender-home");
    build_scene(&home, &blend, &[], &dir.join("report.json"));
    let before = std::fs::read(&blend).unwrap();
    for seed in [0, 1, 12345] {
        let out = dir.join(format!("out-{seed}"));
        let c = author_cmd(seed, &home, &blend, &out, &[]);
        let text = run(c, &format!("author (PYTHONHASHSEED={seed})"));
        assert!(text.contains("7 frame(s) imported"), "{text}");
        let hand = out.join("hand");
        std::fs::create_dir_all(&hand).unwrap();
        std::fs::write(hand.join("scene.toml"), AUTHORED_BY_HAND).unwrap();
        let o = relexport()
            .args(["export", "--quiet"])
            .arg(hand.join("scene.toml"))
            .arg("-o")
            .arg(hand.join("frames"))
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        for k in 0..7 {
            let name = format!("frame_{k:05}.glb");
            assert_frames_close(
                &out.join(&name),
                &hand.join("frames").join(&name),
                true,
                &format!("frame {k}"),
            );
        }
    }
    assert!(
        std::fs::read(&blend).unwrap() == before,
        "the .blend is never changed"
    );
    // Animation relexport does not take is named, not silently dropped.
    let turning = dir.join("turning.blend");
    build_scene(
        &home,
        &turning,
        &["--turning-camera"],
        &dir.join("report-turning.json"),
    );
    let mut c = author_cmd(
        0,
        &home,
        &turning,
        &dir.join("out-turning"),
        &["--no-import"],
    );
    let o = c.output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    // The camera's rotation keys become `turns`: at frames 0 and 6 (τ 0 and 0.25), the second
    // look 10° from the first, each up at right angles to its look.
    let text = std::fs::read_to_string(dir.join("out-turning/scene/scene.toml")).unwrap();
    let authored: toml::Table = toml::from_str(&text).unwrap();
    let line = format!("{:?}", authored["observer"].get("turns"));
    let numbers: Vec<f64> = authored["observer"]["turns"]
        .as_array()
        .unwrap_or_else(|| panic!("no turns in\n{text}"))
        .iter()
        .flat_map(|row| {
            row.as_array()
                .unwrap()
                .iter()
                .map(|x| x.as_float().unwrap())
        })
        .collect();
    assert_eq!(numbers.len(), 14, "{line}");
    let v = |i: usize| glam::DVec3::new(numbers[i], numbers[i + 1], numbers[i + 2]);
    assert_eq!((numbers[0], numbers[7]), (0.0, 0.25), "{line}");
    let turned = v(1).angle_between(v(8)).to_degrees();
    assert!((turned - 10.0).abs() < 1e-4, "{line}: turned {turned}°");
    assert!(
        v(1).dot(v(4)).abs() < 1e-6 && v(8).dot(v(11)).abs() < 1e-6,
        "{line}"
    );
    assert!(
        !err.contains("rotation_euler keyframes are not used"),
        "{err}"
    );
}

#[test]
fn a_superluminal_velocity_is_refused_with_relexport_s_message_and_nothing_changes() {
    let dir = scratch("author-superluminal");
    let blend = dir.join("fast.blend");
    let home = dir.join("blender-home");
    let report = dir.join("report.json");
    build_scene(&home, &blend, &["--superluminal"], &report);
    let before = std::fs::read(&blend).unwrap();
    let out = dir.join("out");
    let mut c = author_cmd(0, &home, &blend, &out, &[]);
    let o = c.output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    // relexport's own message for the same velocity, as `relexport check` gives it.
    let hand = dir.join("hand.toml");
    std::fs::write(
        &hand,
        "[[object]]\nname = \"box\"\nmesh = \"builtin:cube\"\nvelocity = [1.2000000476837158, 0.0, -0.0]\n",
    )
    .unwrap();
    let check = relexport().arg("check").arg(&hand).output().unwrap();
    let cli = String::from_utf8_lossy(&check.stderr);
    let message = cli
        .split("object \"box\"")
        .nth(1)
        .map(|m| format!("object \"box\"{}", m.trim_end()))
        .unwrap_or_else(|| panic!("no message in {cli}"));
    assert!(
        message.contains("not below the speed of light"),
        "{message}"
    );
    assert!(
        err.contains(&message),
        "author said {err}, relexport says {message}"
    );
    // The panel shows the same message at once.
    let shown: serde_json::Value =
        serde_json::from_slice(&std::fs::read(&report).unwrap()).unwrap();
    assert_eq!(shown["warning"].as_str(), Some(message.as_str()));
    // Nothing changed: the .blend, and no frame was written.
    assert!(std::fs::read(&blend).unwrap() == before);
    let frames = std::fs::read_dir(&out)
        .map(|d| {
            d.flatten()
                .filter(|e| e.file_name().to_string_lossy().ends_with(".glb"))
                .count()
        })
        .unwrap_or(0);
    assert_eq!(frames, 0);
    // An animation faster than light: relexport's message, and the Blender frame.
    let fast = dir.join("fast-cone.blend");
    build_scene(&home, &fast, &["--fast-cone"], &report);
    let mut c = author_cmd(0, &home, &fast, &dir.join("out-cone"), &[]);
    let o = c.output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(
        err.contains("object \"cone\": motion.keys: the path reaches speed 30.2")
            && err.contains("(Blender frame 0)"),
        "{err}"
    );
}

#[test]
fn the_extension_s_export_operator_authors_and_reports_relexport_s_refusal() {
    let dir = scratch("blender-addon-author");
    let zip = dir.join("relexport_blender.zip");
    let mut c = std::process::Command::new("bash");
    c.arg(repo().join("scripts/blender_addon.sh")).arg(&zip);
    run(c, "scripts/blender_addon.sh");
    let home = dir.join("home");
    let blend = dir.join("street.blend");
    build_scene(&home, &blend, &[], &dir.join("report.json"));
    let script = r#"
import sys, bpy
zip, blend, binary, out = sys.argv[1:5]
assert "FINISHED" in bpy.ops.extensions.package_install_files(
    filepath=zip, repo="user_default", enable_on_install=True)
bpy.ops.wm.open_mainfile(filepath=blend)
scene = bpy.context.scene
scene.relativity.binary = binary
state = lambda: (sorted(o.name for o in bpy.data.objects), sorted(c.name for c in bpy.data.collections),
                 bpy.context.scene.frame_start, bpy.context.scene.frame_end, bpy.context.scene.camera.name)
before_export = state()
bpy.ops.ed.undo_push(message="before the export")
# As the File menu runs it: with the undo step its UNDO option asks for.
assert "FINISHED" in bpy.ops.export_scene.relexport_author("EXEC_DEFAULT", True, directory=out + "/ok")
frames = sorted(o.name for o in bpy.data.objects if o.name.startswith("frame_"))
print("FRAMES", len(frames))
# Undo after the import leaves the file as it was before the export.
assert state() != before_export
bpy.ops.ed.undo()
print("UNDONE", state() == before_export)
bpy.data.objects["box"].relativity.velocity = (1.2, 0.0, 0.0)
before = len(bpy.data.objects)
try:
    bpy.ops.export_scene.relexport_author(directory=out + "/refused")
    print("REFUSED no")
except RuntimeError as e:
    print("REFUSED", str(e).replace("\n", " "))
print("UNCHANGED", len(bpy.data.objects) == before)
"#;
    let mut c = bpy(0, &home);
    c.env_remove("PYTHONPATH")
        .args(["-c", script])
        .arg(&zip)
        .arg(&blend)
        .arg(env!("CARGO_BIN_EXE_relexport"))
        .arg(dir.join("out"));
    let stdout = run(c, "authoring through the extension's operator");
    assert!(stdout.contains("FRAMES 7"), "{stdout}");
    assert!(stdout.contains("UNDONE True"), "{stdout}");
    assert!(
        stdout.contains("REFUSED")
            && stdout
                .contains("object \"box\": velocity [1.2000000476837158, 0.0, -0.0] has speed")
            && stdout.contains("not below the speed of light"),
        "{stdout}"
    );
    assert!(stdout.contains("UNCHANGED True"), "{stdout}");
    assert!(dir.join("out/ok/frame_00006.glb").exists());
}

#[test]
fn every_bundled_example_round_trips_through_blender() {
    // TOML → `python -m relexport_blender build` → author → the example's own frames. Three
    // frames each (the first, and two that test the time mapping), under three hash seeds.
    let dir = scratch("round-trip");
    let home = dir.join("blender-home");
    let mut examples: Vec<PathBuf> = std::fs::read_dir(repo().join("examples"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    examples.sort();
    assert!(examples.len() >= 10, "{examples:?}");
    // And what no example has: Betts' bands on an object, under the bands colour model.
    let bands = dir.join("bands.toml");
    std::fs::write(
        &bands,
        "name = \"bands\"\n[time]\nstart = 1.0\nend = 3.0\nframes = 3\n[colour]\nmodel = \"bands\"\n\
         [[light]]\ndirection = [0.0, 1.0, 1.0]\n\
         [[object]]\nname = \"banded\"\nmesh = \"builtin:sphere\"\nsegments = 24\n\
         position = [0.0, 0.0, -6.0]\nvelocity = [0.5, 0.0, 0.3]\nbands = [0.1, 0.2, 0.4, 0.6, 0.9]\n",
    )
    .unwrap();
    examples.push(bands);
    // And a motion Blender can only hold in single precision: a start velocity parallel to a
    // tilted acceleration (relexport accepts it within single-precision rounding).
    let tilted = dir.join("tilted.toml");
    std::fs::write(
        &tilted,
        "name = \"tilted\"\n[time]\nstart = 1.0\nend = 3.0\nframes = 3\n[accuracy]\nsubdivide = false\n\
         [[object]]\nname = \"ship\"\nmesh = \"builtin:sphere\"\nsegments = 16\n\
         position = [0.0, 0.0, -9.0]\nemission = { blackbody_k = 5000 }\n\
         motion = { kind = \"accelerated\", acceleration = [0.12, 0.0, -0.3], \
         start_velocity = [0.08, 0.0, -0.2] }\n",
    )
    .unwrap();
    examples.push(tilted);
    // And a lamp on its own world line (the headlight example rides its ship), with shadows.
    let lamp = dir.join("lamp.toml");
    std::fs::write(
        &lamp,
        "name = \"lamp\"\n[time]\nstart = 1.0\nend = 3.0\nframes = 3\n[effects]\nshadows = true\n\
         [accuracy]\nsubdivide = false\n\
         [[light]]\nkind = \"point\"\nposition = [-6.0, 3.0, -8.0]\nvelocity = [0.6, 0.0, 0.0]\n\
         spectrum = { blackbody_k = 3500 }\nintensity = 20.0\n\
         [[object]]\nname = \"ball\"\nmesh = \"builtin:sphere\"\nsegments = 16\nposition = [0.0, 0.0, -9.0]\n\
         [[object]]\nname = \"ground\"\nmesh = \"builtin:plane\"\nsegments = 24\nscale = 8.0\n\
         position = [0.0, -1.2, -9.0]\n",
    )
    .unwrap();
    examples.push(lamp);
    for (i, example) in examples.iter().enumerate() {
        let name = example.file_stem().unwrap().to_string_lossy().into_owned();
        let seed = [0, 1, 12345][i % 3];
        let blend = dir.join(format!("{name}.blend"));
        build_in_blender(
            seed,
            &home,
            example,
            &blend,
            &format!("building {name} in Blender"),
        );
        let out = dir.join(format!("{name}-authored"));
        let c = author_cmd(
            seed,
            &home,
            &blend,
            &out,
            &["--no-import", "--", "--frames", "0..2"],
        );
        run(c, &format!("authoring {name}"));
        // The authored folder stands on its own: textures beside its meshes, named relatively.
        let authored = std::fs::read_to_string(out.join("scene/scene.toml")).unwrap();
        for line in authored.lines().filter(|l| l.starts_with("texture = ")) {
            let file = line.trim_start_matches("texture = ").trim_matches('"');
            assert!(file.starts_with("meshes/"), "{name}: {line}");
            assert!(out.join("scene").join(file).is_file(), "{name}: {line}");
        }
        let reference = dir.join(format!("{name}-exported"));
        let o = relexport()
            .args(["export", "--quiet", "--frames", "0..2"])
            .arg(example)
            .arg("-o")
            .arg(&reference)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let text = std::fs::read_to_string(example).unwrap();
        // Shadows are on wherever a scene has lights and does not turn them off.
        let flips = if text.contains("[[light]]") && !text.contains("shadows = false") {
            2
        } else {
            0
        };
        for k in 0..3 {
            let file = format!("frame_{k:05}.glb");
            assert_frames_close_but(
                &out.join(&file),
                &reference.join(&file),
                (false, flips),
                &format!("{name}, frame {k}"),
            );
        }
    }
}

#[test]
fn a_cancelled_export_stops_relexport_and_imports_nothing() {
    // The city (161 frames, seconds of work), built in Blender, authored with a cancel request
    // as soon as its first frame is written: relexport stops (no frame appears afterwards),
    // the message says so, nothing is imported and the .blend is unchanged.
    let dir = scratch("author-cancel");
    let home = dir.join("blender-home");
    let blend = dir.join("city.blend");
    build_in_blender(
        0,
        &home,
        repo().join("examples/plate4_city.toml"),
        &blend,
        "building the city in Blender",
    );
    let before = std::fs::read(&blend).unwrap();
    let script = r#"
import os, sys, time, bpy
from relexport_blender.author import AuthorError, author, register_properties
blend, binary, out = sys.argv[1:4]
bpy.ops.wm.open_mainfile(filepath=blend)
register_properties()
objects = len(bpy.data.objects)
frames = lambda: sorted(n for n in os.listdir(out) if n.startswith("frame_") and n.endswith(".glb"))
try:
    author(bpy.context.scene, out, binary=binary, cancelled=lambda: len(frames()) > 0)
    print("CANCELLED no")
except AuthorError as e:
    print("CANCELLED", e)
written = len(frames())
time.sleep(1.5)
print("WRITTEN", written, "LATER", len(frames()))
print("UNCHANGED", len(bpy.data.objects) == objects)
"#;
    let mut c = bpy(0, &home);
    c.args(["-c", script])
        .arg(&blend)
        .arg(env!("CARGO_BIN_EXE_relexport"))
        .arg(dir.join("out"));
    let stdout = run(c, "authoring with a cancel");
    assert!(
        stdout.contains("CANCELLED export cancelled after") && stdout.contains("of 161 frame(s)"),
        "{stdout}"
    );
    let line = stdout.lines().find(|l| l.starts_with("WRITTEN")).unwrap();
    let n: Vec<usize> = line
        .split_whitespace()
        .filter_map(|w| w.parse().ok())
        .collect();
    assert!(n[0] >= 1 && n[0] < 161 && n[0] == n[1], "{line}");
    assert!(stdout.contains("UNCHANGED True"), "{stdout}");
    assert!(
        std::fs::read(&blend).unwrap() == before,
        "the .blend is never changed"
    );
}

/// `relexport export` of frame `k` of `scene` into `out`.
fn export_frame(scene: &Path, k: u32, out: &Path) {
    let o = relexport()
        .args(["export", "--quiet", "--frames", &k.to_string()])
        .arg(scene)
        .arg("-o")
        .arg(out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

#[test]
fn cycles_renders_turning_and_shape_animated_bodies_as_the_preview_draws_them() {
    // The spinning planet (each vertex lit with its turned normal, shifted by its own D) and the
    // pulsing star (each vertex at its own emission's shape): Cycles shows the colours the
    // frame files carry, as the preview draws them.
    for (name, k) in [("spinning_planet", 45u32), ("pulsing_star", 16)] {
        let scene = repo().join("examples").join(format!("{name}.toml"));
        let out = scratch(&format!("cycles-{name}"));
        export_frame(&scene, k, &out);
        let (got, expected) = cycles_and_preview_at_a_flat_spot(&scene, &out, k, &["--keep-hue"]);
        assert_close(got, expected, &format!("{name}, frame {k}"));
    }
}

#[test]
fn cycles_shows_the_shadows_the_preview_draws() {
    // The box crossing the sunlight at 0.6c, its shadow refined into the frame's colours:
    // Cycles draws it where the preview does.
    let (scene, preview) = crate::lamps::crossing_box_scene("cycles-shadow");
    let out = scene.parent().unwrap().join("frames");
    export_frame(&scene, 0, &out);
    let png = out.join("cycles.png");
    let mut c = bpy(0, &out.join("blender-home"));
    c.args(["-m", "relexport_blender", "render"])
        .arg(&out)
        .args(["--frame", "0", "--size", "320x180", "--samples", "16", "-o"])
        .arg(&png);
    run(c, "render");
    let rendered = image::open(&png).unwrap().to_rgb8();
    let (iou, dark) = crate::lamps::shadow_iou(&preview, &rendered);
    assert!(dark > 300, "the preview draws a shadow: {dark} pixels");
    // Measured: IoU 0.967 of 817 dark floor pixels (Cycles' pixel filter blurs the edge).
    assert!(
        iou > 0.85,
        "Cycles' shadow against the preview's: IoU {iou:.3}"
    );
}

#[test]
fn export_change_export_again_replaces_the_sequence_on_the_frames_it_came_from() {
    // tests/blender/export_again.py on examples/clock_flyby.toml built in Blender: authored from
    // Blender frames 40..43, twice, then with a changed velocity into the same folder.
    let dir = scratch("export-again");
    let home = dir.join("blender-home");
    let blend = dir.join("flyby.blend");
    build_in_blender(
        0,
        &home,
        repo().join("examples/clock_flyby.toml"),
        &blend,
        "building the fly-by",
    );
    let report = dir.join("report.json");
    let mut c = bpy(0, &home);
    c.arg(repo().join("tests/blender/export_again.py"))
        .arg(&blend)
        .arg(env!("CARGO_BIN_EXE_relexport"))
        .arg(&dir)
        .arg("--report")
        .arg(&report);
    run(c, "exporting again");
    let r: serde_json::Value = serde_json::from_slice(&std::fs::read(&report).unwrap()).unwrap();
    for step in ["first", "again", "changed"] {
        let s = &r[step];
        // The frame range kept, one authored collection, the one object only (never the
        // imported frames), sequence frame k shown at Blender frame 40 + k.
        assert_eq!(s["range"], serde_json::json!([40, 43]), "{step}: {s}");
        assert_eq!(s["collections"], 1, "{step}: {s}");
        assert_eq!(s["objects"], 1, "{step}: {s}");
        assert_eq!(s["shown"]["40"], 0, "{step}: {s}");
        assert_eq!(s["shown"]["42"], 2, "{step}: {s}");
    }
    // The second export wrote what the first did; the changed one, written over the first
    // folder, is what a fresh export of the changed file gives.
    assert_eq!(r["again_is_first"], true, "{r}");
    let fresh = dir.join("fresh");
    let c = author_cmd(
        0,
        &home,
        &dir.join("changed.blend"),
        &fresh,
        &["--no-import"],
    );
    run(c, "authoring the changed file afresh");
    for k in 0..4 {
        let file = format!("frame_{k:05}.glb");
        assert_eq!(
            std::fs::read(dir.join("first").join(&file)).unwrap(),
            std::fs::read(fresh.join(&file)).unwrap(),
            "frame {k}"
        );
        // And the change shows: the first export's frames differ from the changed one's.
        assert_ne!(
            std::fs::read(dir.join("again").join(&file)).unwrap(),
            std::fs::read(fresh.join(&file)).unwrap(),
            "frame {k}"
        );
    }
}

#[test]
fn the_extension_manifest_passes_blender_s_own_validation() {
    // Blender's extension tool (bl_pkg's blender_ext.py, as `blender --command extension
    // validate` runs it) on the add-on's folder: the 4.2+ manifest schema, strictly.
    let dir = scratch("manifest");
    let mut c = bpy(0, &dir);
    c.args([
        "-c",
        "import bpy, os; print(os.path.join(bpy.utils.system_resource('SCRIPTS'), \
         'addons_core', 'bl_pkg', 'cli', 'blender_ext.py'))",
    ]);
    let tool = run(c, "finding blender_ext.py");
    let tool = tool.lines().last().unwrap().trim().to_string();
    let out = std::process::Command::new(blender_python())
        .arg(&tool)
        .arg("validate")
        .arg(repo().join("exporters/blender/relexport_blender"))
        .output()
        .unwrap();
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(out.status.success(), "{text}");
    assert!(
        !text.contains("invalid") && !text.contains("Error"),
        "{text}"
    );
    // The same tool refuses a manifest that breaks its rules (the test can fail).
    let bad = dir.join("bad");
    std::fs::create_dir_all(&bad).unwrap();
    let manifest = std::fs::read_to_string(
        repo().join("exporters/blender/relexport_blender/blender_manifest.toml"),
    )
    .unwrap()
    .replace("version = \"0.1.0\"", "version = \"zero\"");
    std::fs::write(bad.join("blender_manifest.toml"), manifest).unwrap();
    let out = std::process::Command::new(blender_python())
        .arg(&tool)
        .arg("validate")
        .arg(&bad)
        .output()
        .unwrap();
    assert!(!out.status.success());
}

/// An 8×8 PNG: a pattern of `colour` and its complement.
fn pattern_png(colour: [u8; 3]) -> Vec<u8> {
    let img = image::RgbImage::from_fn(8, 8, |x, y| {
        if (x / 2 + y / 2) % 2 == 0 {
            image::Rgb(colour)
        } else {
            image::Rgb(colour.map(|c| 255 - c))
        }
    });
    let mut bytes = std::io::Cursor::new(Vec::new());
    img.write_to(&mut bytes, image::ImageFormat::Png).unwrap();
    bytes.into_inner()
}

#[test]
fn a_mesh_file_s_own_textures_reach_build_and_come_back_from_author() {
    // A quad whose glTF material has a base colour texture and an emissive texture (the scene
    // names neither): build shows both in Blender, author writes them back as `texture` and
    // `emission_texture` beside its meshes, and the frames are the original scene's.
    let dir = scratch("mesh-textures");
    let home = dir.join("blender-home");
    let mut bin: Vec<u8> = Vec::new();
    for p in [
        [-1.0f32, -1.0, 0.0],
        [1.0, -1.0, 0.0],
        [1.0, 1.0, 0.0],
        [-1.0, 1.0, 0.0],
    ] {
        bin.extend(p.iter().flat_map(|c| c.to_le_bytes()));
    }
    for uv in [[0.0f32, 1.0], [1.0, 1.0], [1.0, 0.0], [0.0, 0.0]] {
        bin.extend(uv.iter().flat_map(|c| c.to_le_bytes()));
    }
    for i in [0u16, 1, 2, 0, 2, 3] {
        bin.extend(i.to_le_bytes());
    }
    let uri = |png: Vec<u8>| format!("data:image/png;base64,{}", base64(&png));
    let gltf = format!(
        r#"{{"asset":{{"version":"2.0"}},"scene":0,"scenes":[{{"nodes":[0]}}],"nodes":[{{"mesh":0}}],
        "meshes":[{{"primitives":[{{"attributes":{{"POSITION":0,"TEXCOORD_0":1}},"indices":2,"material":0}}]}}],
        "materials":[{{"pbrMetallicRoughness":{{"baseColorTexture":{{"index":0}}}},
            "emissiveTexture":{{"index":1}},"emissiveFactor":[1.0,1.0,1.0]}}],
        "textures":[{{"source":0}},{{"source":1}}],
        "images":[{{"uri":"{}"}},{{"uri":"{}"}}],
        "accessors":[
            {{"bufferView":0,"componentType":5126,"count":4,"type":"VEC3","min":[-1,-1,0],"max":[1,1,0]}},
            {{"bufferView":1,"componentType":5126,"count":4,"type":"VEC2"}},
            {{"bufferView":2,"componentType":5123,"count":6,"type":"SCALAR"}}],
        "bufferViews":[{{"buffer":0,"byteLength":48}},{{"buffer":0,"byteOffset":48,"byteLength":32}},
            {{"buffer":0,"byteOffset":80,"byteLength":12}}],
        "buffers":[{{"byteLength":92,"uri":"data:application/octet-stream;base64,{}"}}]}}"#,
        uri(pattern_png([200, 60, 20])),
        uri(pattern_png([30, 30, 90])),
        base64(&bin)
    );
    std::fs::write(dir.join("quad.gltf"), gltf).unwrap();
    let scene = dir.join("quad.toml");
    std::fs::write(
        &scene,
        "name = \"quad\"\n[time]\nstart = 0.0\nend = 2.0\nframes = 3\n[accuracy]\nsubdivide = false\n\
         [[light]]\ndirection = [0.0, 0.5, 1.0]\n\
         [[object]]\nname = \"quad\"\nmesh = \"quad.gltf\"\nposition = [0.0, 0.0, -6.0]\n\
         velocity = [0.3, 0.0, 0.0]\n",
    )
    .unwrap();
    let blend = dir.join("quad.blend");
    build_in_blender(0, &home, &scene, &blend, "building the quad");
    let out = dir.join("authored");
    run(
        author_cmd(0, &home, &blend, &out, &["--no-import"]),
        "authoring the quad",
    );
    let authored = std::fs::read_to_string(out.join("scene/scene.toml")).unwrap();
    assert!(
        authored.contains("texture = \"meshes/quad.png\""),
        "{authored}"
    );
    assert!(
        authored.contains("emission_texture = \"meshes/quad.emission.png\""),
        "{authored}"
    );
    let reference = dir.join("exported");
    let o = relexport()
        .args(["export", "--quiet"])
        .arg(&scene)
        .arg("-o")
        .arg(&reference)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    for k in 0..3 {
        let file = format!("frame_{k:05}.glb");
        // The baked textures: the same texels (8-bit sRGB; Blender keeps the velocity in single
        // precision, so a texel may round the other way).
        let (_, a) = crate::texture::frame_image(&out.join(&file));
        let (_, b) = crate::texture::frame_image(&reference.join(&file));
        assert_eq!(a.dimensions(), b.dimensions(), "frame {k}");
        let worst = a
            .as_raw()
            .iter()
            .zip(b.as_raw())
            .map(|(x, y)| x.abs_diff(*y))
            .max()
            .unwrap();
        assert!(worst <= 1, "frame {k}: texels differ by {worst}");
        // And the picture is not empty: the emissive texture shows in it.
        assert!(a.as_raw().iter().any(|&c| c > 40), "frame {k}");
    }
}

#[test]
fn the_panels_limits_defaults_and_descriptions_are_the_schemas() {
    // Every panel field that sets a scene key takes only values relexport accepts and allows the
    // whole range relexport does (within single precision), starts at relexport's default, and
    // says what the key means; every other number the panels hold is named as the panel's own.
    let dir = scratch("panel-limits");
    let script = r#"
import bpy
from relexport_blender import author
author.register_properties()
OWN = {"RelexportSceneSettings": {"time_scale", "time_offset"},
       "RelexportObjectSettings": set(), "RelexportPattern": set()}
checked, problems = 0, []
def close(a, b):
    return abs(a - b) <= 1e-6 * max(1.0, abs(b))
for group, fields in author.PANEL_FIELDS.items():
    rna = {cls.__name__: cls for cls in author._registered}[group].bl_rna.properties
    numeric = {p.identifier for p in rna if p.type in ("FLOAT", "INT")}
    for extra in sorted(numeric - set(fields) - OWN[group]):
        problems.append(f"{group}.{extra}: a number the panel holds, neither a scene key nor its own")
    for field, (label, path) in fields.items():
        p, node = rna[field], author.schema_property(path)
        target = author._resolved(node)
        where = f"{group}.{field} ({path})"
        if p.name != label:
            problems.append(f"{where}: label {p.name!r}")
        text = " ".join(node.get("description", "").split())
        if not text or not p.description.startswith(text):
            problems.append(f"{where}: description {p.description!r}")
        if p.type in ("FLOAT", "INT"):
            b = target.get("items", target) if target.get("type") == "array" else target
            lo, hi = p.hard_min, p.hard_max
            if (group, field) in author.PANEL_ZERO_MEANS_NONE:
                if lo != 0.0:
                    problems.append(f"{where}: 0 means none, but min {lo}")
            elif "minimum" in b and not (lo >= b["minimum"] and close(lo, b["minimum"])):
                problems.append(f"{where}: min {lo!r}, relexport's {b['minimum']!r}")
            elif "exclusiveMinimum" in b and not (lo > b["exclusiveMinimum"] and lo < b["exclusiveMinimum"] + 1e-5):
                problems.append(f"{where}: min {lo!r}, relexport's > {b['exclusiveMinimum']!r}")
            if "maximum" in b and not (hi <= b["maximum"] and close(hi, b["maximum"])):
                problems.append(f"{where}: max {hi!r}, relexport's {b['maximum']!r}")
            if "exclusiveMaximum" in b and not (hi < b["exclusiveMaximum"]):
                problems.append(f"{where}: max {hi!r}, relexport's < {b['exclusiveMaximum']!r}")
            default = node.get("default")
            if default is not None:
                got = list(p.default_array) if p.is_array else [p.default]
                want = default if isinstance(default, list) else [default]
                if (group, field) in author.PANEL_BLENDER_AXES:
                    want = list(author.to_blender(want))
                if len(got) != len(want) or not all(close(g, w) for g, w in zip(got, want)):
                    problems.append(f"{where}: default {got}, relexport's {want}")
        elif p.type == "BOOLEAN" and isinstance(node.get("default"), bool) and p.default != node["default"]:
            problems.append(f"{where}: default {p.default}, relexport's {node['default']}")
        elif p.type == "ENUM":
            values = author.choices(node)
            ids = {i.identifier.lower().replace("_", "-") for i in p.enum_items} - {"blackbody"}
            if ids != set(values):
                problems.append(f"{where}: choices {sorted(ids)}, relexport's {values}")
        checked += 1
print("CHECKED", checked)
for line in problems:
    print("PROBLEM", line)
"#;
    let mut c = bpy(0, &dir);
    c.args(["-c", script]);
    let stdout = run(c, "panel limits");
    let problems: Vec<&str> = stdout
        .lines()
        .filter(|l| l.starts_with("PROBLEM"))
        .collect();
    assert!(problems.is_empty(), "{}", problems.join("\n"));
    let checked: usize = stdout
        .lines()
        .find_map(|l| l.strip_prefix("CHECKED "))
        .unwrap()
        .trim()
        .parse()
        .unwrap();
    assert!(checked >= 35, "{stdout}");
}

#[test]
fn the_readme_s_panel_table_is_the_one_the_schema_gives() {
    let out = std::process::Command::new(blender_python())
        .env("PYTHONPATH", repo().join("exporters/blender"))
        .args(["-m", "relexport_blender", "panel-table"])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let table = String::from_utf8(out.stdout).unwrap();
    assert!(table.lines().count() > 30, "{table}");
    let readme = std::fs::read_to_string(repo().join("README.md")).unwrap();
    let begin = "<!-- panel table: `python -m relexport_blender panel-table` -->\n";
    let end = "<!-- end of panel table -->";
    let start = readme
        .find(begin)
        .expect("README lacks the panel table's opening marker")
        + begin.len();
    let stop = start
        + readme[start..]
            .find(end)
            .expect("README lacks the panel table's end marker");
    assert!(
        readme[start..stop] == table,
        "the README's panel table differs from `python -m relexport_blender panel-table`: \
         paste its output between the markers"
    );
}
