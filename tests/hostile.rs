//! Hostile mesh and scene files: every one is refused with a message naming the file and what is
//! wrong (exit 1, no output folder), never a panic, an abort or a hang.

use crate::common::*;
use serde_json::json;
use std::path::Path;
use std::time::{Duration, Instant};

/// A unit cube as glTF JSON with its buffer in a data URI: 8 f32 VEC3 positions (96 bytes),
/// then 36 u16 indices (72 bytes).
fn cube_gltf() -> serde_json::Value {
    let mut bytes = Vec::new();
    for i in 0..8u32 {
        for axis in 0..3 {
            let v = if i >> axis & 1 == 1 { 1.0f32 } else { -1.0 };
            bytes.extend_from_slice(&v.to_le_bytes());
        }
    }
    let faces: [[u16; 4]; 6] = [
        [0, 2, 3, 1],
        [4, 5, 7, 6],
        [0, 1, 5, 4],
        [2, 6, 7, 3],
        [0, 4, 6, 2],
        [1, 3, 7, 5],
    ];
    for [a, b, c, d] in faces {
        for i in [a, b, c, a, c, d] {
            bytes.extend_from_slice(&i.to_le_bytes());
        }
    }
    json!({
        "asset": {"version": "2.0"},
        "scene": 0,
        "scenes": [{"nodes": [0]}],
        "nodes": [{"mesh": 0, "translation": [0.0, 0.0, 0.0]}],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1}]}],
        "accessors": [
            {"bufferView": 0, "componentType": 5126, "count": 8, "type": "VEC3",
             "min": [-1.0, -1.0, -1.0], "max": [1.0, 1.0, 1.0]},
            {"bufferView": 1, "componentType": 5123, "count": 36, "type": "SCALAR"}
        ],
        "bufferViews": [
            {"buffer": 0, "byteOffset": 0, "byteLength": 96},
            {"buffer": 0, "byteOffset": 96, "byteLength": 72}
        ],
        "buffers": [{"byteLength": bytes.len(),
                     "uri": format!("data:application/octet-stream;base64,{}", base64(&bytes))}]
    })
}

const MESH_SCENE: &str = "[[object]]\nname = \"hull\"\nmesh = \"m.gltf\"\n";

fn run_mesh(name: &str, mesh_name: &str, bytes: &[u8]) -> (Option<i32>, String, bool) {
    let text = MESH_SCENE.replace("m.gltf", mesh_name);
    let (o, out) = export_text(name, &text, &[(mesh_name, bytes)]);
    (
        o.status.code(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
        out.exists(),
    )
}

fn refused(name: &str, mesh_name: &str, bytes: &[u8], needles: &[&str]) {
    let (code, err, out) = run_mesh(name, mesh_name, bytes);
    assert_eq!(code, Some(1), "{name}: {err}");
    assert!(!err.contains("panicked"), "{name}: {err}");
    assert!(
        err.contains(mesh_name) && err.contains("\"hull\""),
        "{name}: {err}"
    );
    for n in needles {
        assert!(err.contains(n), "{name}: stderr lacks {n:?}: {err}");
    }
    assert!(!out, "{name}: an output folder was made");
}

#[test]
fn a_valid_gltf_mesh_is_read_with_its_node_transform() {
    let mut g = cube_gltf();
    g["nodes"][0]["translation"] = json!([0.0, 0.0, -10.0]);
    g["nodes"][0]["scale"] = json!([2.0, 2.0, 2.0]);
    let (code, err, _) = run_mesh("gltf-ok", "m.gltf", g.to_string().as_bytes());
    assert_eq!(code, Some(0), "{err}");
    let dir = scratch("gltf-ok-check");
    std::fs::write(dir.join("m.gltf"), g.to_string()).unwrap();
    std::fs::write(dir.join("s.toml"), MESH_SCENE).unwrap();
    let loaded = relexport_exporters::export::load_scene(&dir.join("s.toml")).unwrap();
    let mesh = loaded.plan.mesh(0);
    assert_eq!(mesh.triangle_count(), 12);
    let zs: Vec<f64> = mesh.positions.iter().map(|p| p.z).collect();
    let (lo, hi) = zs
        .iter()
        .fold((f64::MAX, f64::MIN), |(a, b), &z| (a.min(z), b.max(z)));
    assert_eq!((lo, hi), (-12.0, -8.0), "translation after scale");
}

#[test]
fn an_exported_frame_reads_back_as_a_mesh_with_its_positions() {
    // relexport's own .glb as input: every POSITION value comes back as written (f32).
    let scene = repo().join("examples/terrell_cube.toml");
    let out = scratch("readback");
    let o = relexport()
        .args(["export", "--quiet", "--frames", "40"])
        .arg(&scene)
        .arg("-o")
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success());
    let frame = out.join("frame_00040.glb");
    let doc = gltf::Gltf::open(&frame).unwrap();
    let prim = doc.meshes().next().unwrap().primitives().next().unwrap();
    let written = read_vec3(&doc, &prim.get(&gltf::Semantic::Positions).unwrap());
    std::fs::write(
        out.join("s.toml"),
        "[[object]]\nname = \"again\"\nmesh = \"frame_00040.glb\"\n",
    )
    .unwrap();
    let loaded = relexport_exporters::export::load_scene(&out.join("s.toml")).unwrap();
    let mut read: Vec<[f32; 3]> = loaded
        .plan
        .mesh(0)
        .positions
        .iter()
        .map(|p| p.as_vec3().to_array())
        .collect();
    let mut written = written;
    let key = |p: &[f32; 3]| p.map(f32::to_bits);
    read.sort_by_key(key);
    read.dedup();
    written.sort_by_key(key);
    written.dedup();
    assert_eq!(read, written);
}

#[test]
fn malformed_gltf_accessors_are_refused_naming_the_problem() {
    type Edit = fn(&mut serde_json::Value);
    let cases: [(&str, Edit, &[&str]); 9] = [
        (
            "stride",
            |g| g["bufferViews"][0]["byteStride"] = json!(4),
            &["POSITION", "byteStride 4"],
        ),
        (
            "float-indices",
            |g| g["accessors"][1]["componentType"] = json!(5126),
            &["indices", "not supported"],
        ),
        (
            "no-accessors",
            |g| {
                g.as_object_mut().unwrap().remove("accessors");
            },
            &["accessor 0 does not exist"],
        ),
        (
            "view-past-buffer",
            |g| g["bufferViews"][1]["byteLength"] = json!(1_000_000_000u64),
            &["runs past the end of buffer 0"],
        ),
        (
            "huge-count",
            |g| g["accessors"][1]["count"] = json!(1u64 << 31),
            &["do not fit"],
        ),
        (
            "byte-positions",
            |g| g["accessors"][0]["componentType"] = json!(5121),
            &["POSITION", "not supported"],
        ),
        (
            "vec2-positions",
            |g| g["accessors"][0]["type"] = json!("VEC2"),
            &["POSITION", "Vec2"],
        ),
        (
            "mat4-positions",
            |g| g["accessors"][0]["type"] = json!("MAT4"),
            &["POSITION", "Mat4"],
        ),
        (
            "cycle",
            |g| g["nodes"][0]["children"] = json!([0]),
            &["node 0 is reached twice"],
        ),
    ];
    for (name, edit, needles) in cases {
        let mut g = cube_gltf();
        edit(&mut g);
        refused(name, "m.gltf", g.to_string().as_bytes(), needles);
    }
    // A .glb whose header claims more than the file holds, and one with no JSON chunk.
    refused(
        "glb-short",
        "m.glb",
        b"glTF\x02\x00\x00\x00\xff\xff\x00\x00",
        &["the header says"],
    );
    refused(
        "glb-empty",
        "m.glb",
        b"glTF\x02\x00\x00\x00\x0c\x00\x00\x00",
        &["no JSON chunk"],
    );
}

#[test]
fn obj_polylines_points_and_unreadable_material_libraries_are_refused() {
    let quad = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\n";
    refused(
        "obj-lines",
        "m.obj",
        format!("{quad}l 1 2 3\n").as_bytes(),
        &["m.obj:6: polyline"],
    );
    refused(
        "obj-points",
        "m.obj",
        format!("{quad}p 1\n").as_bytes(),
        &["m.obj:6: polyline (l) and point (p)"],
    );
    refused(
        "obj-devzero",
        "m.obj",
        format!("mtllib /dev/zero\n{quad}").as_bytes(),
        &["/dev/zero", "not a regular file"],
    );
    // A folder where the material library should be.
    let (code, err, _) = run_mesh(
        "obj-mtl-folder",
        "m.obj",
        format!("mtllib .\n{quad}").as_bytes(),
    );
    assert_eq!(code, Some(1), "{err}");
    assert!(err.contains("a folder"), "{err}");
}

/// Runs `relexport ARGS` and fails if it has not ended within `limit`.
fn bounded(args: &[&std::ffi::OsStr], limit: Duration) -> (Option<i32>, String) {
    let mut child = relexport()
        .args(args)
        .stderr(std::process::Stdio::piped())
        .stdout(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let t = Instant::now();
    loop {
        if let Some(status) = child.try_wait().unwrap() {
            let mut err = String::new();
            std::io::Read::read_to_string(&mut child.stderr.take().unwrap(), &mut err).unwrap();
            return (status.code(), err);
        }
        if t.elapsed() > limit {
            let _ = child.kill();
            panic!(
                "relexport {args:?} still running after {} s",
                limit.as_secs()
            );
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

fn mkfifo(path: &Path) {
    assert!(std::process::Command::new("mkfifo")
        .arg(path)
        .status()
        .unwrap()
        .success());
}

#[test]
fn pipes_in_place_of_files_are_refused_without_blocking() {
    let dir = scratch("fifo");
    let scene = dir.join("pipe.toml");
    mkfifo(&scene);
    for cmd in ["check", "export"] {
        let mut args = vec![std::ffi::OsStr::new(cmd), scene.as_os_str()];
        let out = dir.join("out");
        if cmd == "export" {
            args.extend([std::ffi::OsStr::new("-o"), out.as_os_str()]);
        }
        let (code, err) = bounded(&args, Duration::from_secs(20));
        assert_eq!(code, Some(1), "{err}");
        assert!(
            err.contains("pipe.toml") && err.contains("not a regular file"),
            "{err}"
        );
    }
    mkfifo(&dir.join("m.obj"));
    let ok_scene = dir.join("s.toml");
    std::fs::write(&ok_scene, "[[object]]\nname = \"hull\"\nmesh = \"m.obj\"\n").unwrap();
    let (code, err) = bounded(
        &[std::ffi::OsStr::new("check"), ok_scene.as_os_str()],
        Duration::from_secs(20),
    );
    assert_eq!(code, Some(1), "{err}");
    assert!(
        err.contains("m.obj") && err.contains("not a regular file"),
        "{err}"
    );
}

#[test]
fn a_polygon_of_a_hundred_thousand_corners_is_triangulated_in_bounded_time() {
    // A star-shaped (non-convex) polygon: n − 2 triangles, each inside it.
    let n = 100_000;
    let mut obj = String::new();
    for i in 0..n {
        let a = std::f64::consts::TAU * f64::from(i) / f64::from(n);
        let r = if i % 2 == 0 { 1.0 } else { 1.3 };
        obj += &format!("v {} {} 0\n", r * a.cos(), r * a.sin());
    }
    obj += "f";
    for i in 1..=n {
        obj += &format!(" {i}");
    }
    obj.push('\n');
    let dir = scratch("big-polygon");
    std::fs::write(dir.join("p.obj"), obj).unwrap();
    let scene = dir.join("s.toml");
    std::fs::write(&scene, "[[object]]\nname = \"p\"\nmesh = \"p.obj\"\n").unwrap();
    let (code, err) = bounded(
        &[std::ffi::OsStr::new("check"), scene.as_os_str()],
        Duration::from_secs(60),
    );
    assert_eq!(code, Some(0), "{err}");
    let loaded = relexport_exporters::export::load_scene(&scene).unwrap();
    assert_eq!(loaded.plan.mesh(0).triangle_count(), n as usize - 2);
}

/// `relexport check` of scene text (and files beside it): (exit code, stderr).
fn check_text(name: &str, text: &str, files: &[(&str, &[u8])]) -> (Option<i32>, String) {
    let dir = scratch(name);
    let scene = dir.join("scene.toml");
    std::fs::write(&scene, text).unwrap();
    for (f, bytes) in files {
        std::fs::write(dir.join(f), bytes).unwrap();
    }
    let o = relexport().arg("check").arg(&scene).output().unwrap();
    (
        o.status.code(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

#[test]
fn magnitudes_that_would_overflow_are_refused_by_check_with_their_location() {
    let obj = "[[object]]\nname = \"ship\"\nmesh = \"builtin:cube\"\n";
    let cases: [(&str, String, &[&str]); 14] = [
        ("position", format!("{obj}position = [1e308, 0.0, 0.0]\n"), &["scene.toml:4:", "position", "largest length"]),
        ("scale-big", format!("{obj}scale = 1e308\n"), &["scene.toml:4:", "scale must be between"]),
        ("scale-subnormal", format!("{obj}scale = 1e-320\n"), &["scene.toml:4:", "scale must be between"]),
        ("time", format!("[time]\nstart = -1e308\nend = 1e308\n{obj}"), &["scene.toml:2:", "time.start", "longest time"]),
        ("c-small", format!("c = 1e-320\n{obj}"), &["scene.toml:1:", "c (the speed of light) must be between"]),
        ("c-big", format!("c = 1e308\n{obj}"), &["scene.toml:1:", "c (the speed of light) must be between"]),
        ("exposure", format!("[colour]\nexposure = 1e308\n{obj}"), &["scene.toml:2:", "colour.exposure must be at most"]),
        ("albedo", format!("{obj}albedo = [1e308, 0.5, 0.5]\n"), &["scene.toml:4:", "albedo must be at most"]),
        ("intensity", format!("[[light]]\ndirection = [0.0, 1.0, 0.0]\nintensity = 1e308\n{obj}"), &["scene.toml:3:", "intensity must be at most"]),
        ("observer", format!("[observer]\nposition = [0.0, 1e300, 0.0]\n{obj}"), &["scene.toml:2:", "observer.position"]),
        ("tolerance-px", format!("[accuracy]\ntolerance_px = 1e-12\n{obj}"), &["scene.toml:2:", "tolerance_px must be at least 0.001"]),
        ("tolerance-arcmin", format!("[accuracy]\ntolerance_arcmin = 1e-12\n{obj}"), &["scene.toml:2:", "tolerance_arcmin must be at least 0.001"]),
        ("fov", format!("[observer]\nfov_deg = 2.2e-308\n{obj}"), &["scene.toml:2:", "fov_deg must be at least 0.01"]),
        ("keys", "[[object]]\nname = \"k\"\nmesh = \"builtin:cube\"\nmotion = { kind = \"keyframes\", keys = [[0.0, 0.0, 0.0, 0.0], [1e300, 0.0, 0.0, 0.0]] }\n".to_string(), &["scene.toml:4:", "motion.keys time"]),
    ];
    for (name, text, needles) in cases {
        let (code, err) = check_text(name, &text, &[]);
        assert_eq!(code, Some(1), "{name}: {err}");
        for n in needles {
            assert!(err.contains(n), "{name}: stderr lacks {n:?}: {err}");
        }
        assert_eq!(err.trim_end().lines().count(), 1, "{name}: one line: {err}");
    }
    // A mesh whose coordinates are too far out, from a file.
    let big = b"v 3e38 0 0\nv 3e38 3e38 0\nv 3e38 0 3e38\nf 1 2 3\n";
    let (code, err) = check_text(
        "obj-far",
        "[[object]]\nname = \"far\"\nmesh = \"far.obj\"\n",
        &[("far.obj", big)],
    );
    assert_eq!(code, Some(1), "{err}");
    assert!(
        err.contains("far.obj") && err.contains("largest length"),
        "{err}"
    );
}

#[test]
fn names_in_messages_are_escaped_and_shortened() {
    let long = "x".repeat(100_000);
    let text = format!(
        "[[object]]\nname = \"{long}\"\nmesh = \"builtin:cube\"\nvelocity = [2.0, 0.0, 0.0]\n"
    );
    let (code, err) = check_text("long-name", &text, &[]);
    assert_eq!(code, Some(1));
    assert!(err.len() < 1000, "a {} byte message", err.len());
    assert!(err.contains("…"), "{err}");
    let text =
        "[[object]]\nname = \"two\\nlines\"\nmesh = \"builtin:cube\"\nvelocity = [2.0, 0.0, 0.0]\n";
    let (code, err) = check_text("newline-name", text, &[]);
    assert_eq!(code, Some(1));
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    assert!(err.contains("two\\nlines"), "{err}");
}

#[test]
fn a_folder_where_an_output_file_goes_is_refused_before_anything_is_written() {
    for target in ["frame_00003.glb", "sequence.json"] {
        let dir = scratch("target-folder");
        let scene = dir.join("s.toml");
        std::fs::write(
            &scene,
            "[time]\nend = 1.0\nframes = 6\n[[object]]\nname = \"a\"\nmesh = \"builtin:cube\"\nvelocity = [0.5, 0.0, 0.0]\n",
        )
        .unwrap();
        let out = dir.join("out");
        std::fs::create_dir_all(out.join(target)).unwrap();
        let o = relexport()
            .args(["export", "--quiet"])
            .arg(&scene)
            .arg("-o")
            .arg(&out)
            .output()
            .unwrap();
        assert_eq!(o.status.code(), Some(1), "{target}");
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(err.contains(target), "{target}: {err}");
        let left: Vec<String> = std::fs::read_dir(&out)
            .unwrap()
            .flatten()
            .map(|e| e.file_name().to_string_lossy().into_owned())
            .filter(|n| n != target && n != ".sequence.lock")
            .collect();
        assert!(left.is_empty(), "{target}: left behind {left:?}");
    }
}

#[test]
fn too_many_threads_are_refused_at_once_and_a_bad_scene_first() {
    let dir = scratch("jobs");
    let scene = dir.join("s.toml");
    std::fs::write(
        &scene,
        "[[object]]\nname = \"a\"\nmesh = \"builtin:cube\"\n",
    )
    .unwrap();
    let out = dir.join("out");
    let args = [
        std::ffi::OsStr::new("export"),
        scene.as_os_str(),
        std::ffi::OsStr::new("-o"),
        out.as_os_str(),
        std::ffi::OsStr::new("--jobs"),
        std::ffi::OsStr::new("10000"),
    ];
    let (code, err) = bounded(&args, Duration::from_secs(10));
    assert_eq!(code, Some(1), "{err}");
    assert!(err.contains("--jobs 10000: at most"), "{err}");
    std::fs::write(
        &scene,
        "[[object]]\nname = \"a\"\nmesh = \"builtin:nope\"\n",
    )
    .unwrap();
    let (code, err) = bounded(&args, Duration::from_secs(10));
    assert_eq!(code, Some(1));
    assert!(
        err.contains("builtin:nope"),
        "the scene is reported first: {err}"
    );
}
