//! The preview rasterizer and `relexport preview`.

use crate::common::*;
use glam::DVec3;
use relexport_exporters::export::load_scene;
use relexport_exporters::preview::{render, render_frame, render_meshes, PreviewOptions};

#[test]
fn sphere_at_rest_covers_the_analytic_disk() {
    // Radius 1 at distance 10 on the axis: its outline is the circle of angular radius
    // asin(1/10), i.e. tan(asin 0.1) / tan(fov/2) · H/2 pixels on the image.
    let text = "[observer]\nfov_deg = 40.0\nresolution = [400, 400]\n\
                [[object]]\nname = \"s\"\nmesh = \"builtin:sphere\"\nsegments = 512\nposition = [0.0, 0.0, -10.0]\n";
    let p = plan(text);
    let img = render_frame(&p, &p.frame(0), None);
    let r = (0.1f64.asin()).tan() / (20f64.to_radians()).tan() * 200.0;
    let area = std::f64::consts::PI * r * r;
    let covered = img.covered() as f64;
    assert!(rel(covered, area) < 0.01, "covered {covered} vs {area}");
}

#[test]
fn mesh_crossing_the_near_plane_renders_without_holes() {
    // A large floor the observer stands above: it passes under and behind the camera. Every
    // pixel below the horizon must be covered, none above, none NaN.
    let text = "[observer]\nposition = [0.0, 1.0, 0.0]\nfov_deg = 90.0\nresolution = [160, 90]\n\
                [[object]]\nname = \"floor\"\nmesh = \"builtin:plane\"\nsegments = 4\nscale = [1000.0, 1.0, 1000.0]\n";
    let p = plan(text);
    let img = render_frame(&p, &p.frame(0), None);
    for row in 0..90usize {
        for col in 0..160usize {
            let covered = img.coverage[row * 160 + col] != 0;
            // Pixel centre below the horizon (v > H/2) with some margin for the far edge.
            if row >= 46 {
                assert!(covered, "hole at ({col}, {row})");
            }
            if row < 44 {
                assert!(!covered, "sky covered at ({col}, {row})");
            }
        }
    }
    assert!(img.color.iter().flatten().all(|x| x.is_finite()));
}

#[test]
fn preview_is_the_image_of_the_exported_frame() {
    let scene = repo().join("examples/plate6_board.toml");
    let out = scratch("agree");
    let o = relexport()
        .args(["export", "--quiet", "--frames", "30"])
        .arg(&scene)
        .arg("-o")
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success());
    let loaded = load_scene(&scene).unwrap();
    let plan = &loaded.plan;
    // Rebuild the meshes from the .glb alone.
    let bytes = std::fs::read(out.join("frame_00030.glb")).unwrap();
    let doc = gltf::Gltf::from_slice(&bytes).unwrap();
    let blob = doc.blob.clone().unwrap();
    let mut meshes = Vec::new();
    let mut tris: Vec<Vec<[u32; 3]>> = Vec::new();
    for node in doc.nodes().filter(|n| n.mesh().is_some()) {
        let prim = node.mesh().unwrap().primitives().next().unwrap();
        let reader = prim.reader(|_| Some(&blob[..]));
        let pos: Vec<DVec3> = reader
            .read_positions()
            .unwrap()
            .map(|p| DVec3::from_array(p.map(f64::from)))
            .collect();
        let hdr_acc = prim
            .attributes()
            .find(|(s, _)| s.to_string() == "_RGB_HDR")
            .unwrap()
            .1;
        let view = hdr_acc.view().unwrap();
        let hdr: Vec<DVec3> = (0..hdr_acc.count())
            .map(|i| {
                let b = &blob[view.offset() + 12 * i..];
                DVec3::from_array([0, 1, 2].map(|k| {
                    f64::from(f32::from_le_bytes(b[4 * k..4 * k + 4].try_into().unwrap()))
                }))
            })
            .collect();
        let idx: Vec<u32> = reader.read_indices().unwrap().into_u32().collect();
        tris.push(idx.chunks_exact(3).map(|t| [t[0], t[1], t[2]]).collect());
        meshes.push((pos, hdr));
    }
    let t: Vec<&[[u32; 3]]> = tris.iter().map(|t| t.as_slice()).collect();
    let from_file = render_meshes(plan, &meshes, &t, Some([320, 180]));
    let preview = render(
        plan,
        None,
        30,
        &PreviewOptions {
            size: Some([320, 180]),
            ..Default::default()
        },
    );
    assert!(preview.covered() > 1000);
    assert_eq!(from_file, preview);
}

#[test]
fn preview_command_writes_png_exr_gif_and_is_deterministic() {
    let scene = repo().join("examples/terrell_cube.toml");
    let dir = scratch("preview");
    let run = |args: &[&str]| {
        let o = relexport()
            .arg("preview")
            .arg(&scene)
            .args(args)
            .arg("--quiet")
            .output()
            .unwrap();
        assert!(
            o.status.success(),
            "{args:?}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
    };
    let one = dir.join("one.png");
    let two = dir.join("two.png");
    run(&[
        "--frame",
        "40",
        "--size",
        "160x90",
        "--jobs",
        "1",
        "-o",
        one.to_str().unwrap(),
    ]);
    run(&[
        "--frame",
        "40",
        "--size",
        "160x90",
        "--jobs",
        "2",
        "-o",
        two.to_str().unwrap(),
    ]);
    assert_eq!(std::fs::read(&one).unwrap(), std::fs::read(&two).unwrap());
    let img = image::open(&one).unwrap();
    assert_eq!((img.width(), img.height()), (160, 90));
    let side = dir.join("side.png");
    run(&[
        "--frame",
        "40",
        "--size",
        "160x90",
        "--side-by-side",
        "-o",
        side.to_str().unwrap(),
    ]);
    assert_eq!(image::open(&side).unwrap().width(), 320);
    let frames = dir.join("frames");
    run(&[
        "--frames",
        "39..41",
        "--size",
        "80x45",
        "--exr",
        "-o",
        frames.to_str().unwrap(),
    ]);
    for k in 39..=41 {
        let exr = image::open(frames.join(format!("frame_{k:05}.exr")))
            .unwrap()
            .to_rgb32f();
        assert!(exr.pixels().all(|p| p.0.iter().all(|x| x.is_finite())));
        assert!(
            exr.pixels().any(|p| p.0[0] > 0.0),
            "the cube shows in linear EXR"
        );
    }
    let gif = dir.join("anim.gif");
    run(&[
        "--frames",
        "0..5",
        "--size",
        "80x45",
        "--gif",
        gif.to_str().unwrap(),
    ]);
    let bytes = std::fs::read(&gif).unwrap();
    assert!(bytes.starts_with(b"GIF89a"));
    let decoder = image::codecs::gif::GifDecoder::new(std::io::Cursor::new(bytes)).unwrap();
    use image::AnimationDecoder;
    assert_eq!(decoder.into_frames().count(), 6);
}

#[test]
fn preview_rejects_bad_arguments() {
    let scene = repo().join("examples/terrell_cube.toml");
    let dir = scratch("preview-bad");
    for (args, needle) in [
        (vec!["--frame", "999", "-o", "x.png"], "--frame 999"),
        (vec!["--size", "0x10", "-o", "x.png"], "--size"),
        (vec!["--exposure", "0", "-o", "x.png"], "--exposure"),
        (vec!["--frames", "0..3", "-o", "x.png"], "folder"),
    ] {
        let o = relexport()
            .current_dir(&dir)
            .arg("preview")
            .arg(&scene)
            .args(&args)
            .output()
            .unwrap();
        assert_eq!(o.status.code(), Some(1), "{args:?}");
        assert!(
            String::from_utf8_lossy(&o.stderr).contains(needle),
            "{args:?}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        assert!(!dir.join("x.png").exists());
    }
}

#[test]
fn golden_images_match() {
    // Regenerate with scripts/golden.sh (only for an intended change of the pictures).
    let g = repo().join("tests/golden");
    for (scene, k, name) in [
        (g.join("static_cube.toml"), 0, "static_cube"),
        (
            repo().join("examples/penrose_sphere.toml"),
            30,
            "penrose_sphere",
        ),
        (
            repo().join("examples/plate6_board.toml"),
            60,
            "plate6_board",
        ),
    ] {
        let img = small_preview(&scene, k);
        let golden = image::open(g.join(format!("{name}.png")))
            .unwrap()
            .to_rgb8();
        let mask = image::open(g.join(format!("{name}.coverage.png")))
            .unwrap()
            .to_luma8();
        assert_eq!((golden.width(), golden.height()), (160, 90));
        let srgb = img.to_srgb8(1.0);
        let mut worst = 0;
        for i in 0..160 * 90 {
            let covered = img.coverage[i] != 0;
            assert_eq!(
                covered,
                mask.as_raw()[i] == 255,
                "{name}: coverage differs at pixel {i}"
            );
            for c in 0..3 {
                worst = worst.max(
                    (i32::from(srgb[3 * i + c]) - i32::from(golden.as_raw()[3 * i + c])).abs(),
                );
            }
        }
        assert!(worst <= 1, "{name}: colour differs by {worst} LSB");
        assert!(img.covered() > 100, "{name}: the golden shows something");
    }
}
