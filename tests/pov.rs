//! `relexport export --format pov`, rendered by the real POV-Ray and compared with the preview
//! rasterizer.

use crate::common::*;

fn povray() -> std::process::Command {
    let found = std::process::Command::new("povray")
        .arg("--version")
        .output()
        .is_ok();
    assert!(
        found,
        "POV-Ray is not installed: run scripts/setup.sh (Debian package povray)"
    );
    std::process::Command::new("povray")
}

/// `relexport export --format pov` of frame `k` of `scene` into `out`, rendered by POV-Ray at
/// `w` × `h` (no antialiasing) and read back.
fn export_and_render(
    scene: &std::path::Path,
    k: u32,
    out: &std::path::Path,
    (w, h): (u32, u32),
) -> image::RgbImage {
    let o = relexport()
        .args([
            "export",
            "--format",
            "pov",
            "--quiet",
            "--frames",
            &k.to_string(),
        ])
        .arg(scene)
        .arg("-o")
        .arg(out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let r = povray()
        .current_dir(out)
        .args([
            "-D",
            &format!("+W{w}"),
            &format!("+H{h}"),
            "-A",
            "+Orender.png",
        ])
        .arg(format!("frame_{k:05}.pov"))
        .output()
        .unwrap();
    assert!(
        r.status.success(),
        "povray failed: {}",
        String::from_utf8_lossy(&r.stderr)
    );
    image::open(out.join("render.png")).unwrap().to_rgb8()
}

#[test]
fn povray_renders_the_same_silhouette_and_colour_as_the_preview() {
    for (name, k) in [
        ("terrell_cube.toml", 40u32),
        ("plate6_board.toml", 60),
        ("plate2_two_ships.toml", 220),
        // A textured object: its baked texture as an image map beside the scene.
        ("textured_globe.toml", 6),
    ] {
        let scene = repo().join("examples").join(name);
        let out = scratch("pov");
        let rendered = export_and_render(&scene, k, &out, (160, 90));
        let preview = small_preview(&scene, k);
        let srgb = preview.to_srgb8(1.0);
        let (mut both, mut either, mut worst) = (0usize, 0usize, 0i32);
        for i in 0..160 * 90 {
            let a = rendered.as_raw()[3 * i..3 * i + 3].iter().any(|&c| c > 0);
            let b = preview.coverage[i] != 0 && srgb[3 * i..3 * i + 3].iter().any(|&c| c > 0);
            both += usize::from(a && b);
            either += usize::from(a || b);
        }
        // Colour where both cover the pixel and its 3×3 neighbourhood (away from edges).
        for y in 1..89usize {
            for x in 1..159usize {
                let inside =
                    (0..9).all(|n| preview.coverage[(y + n / 3 - 1) * 160 + x + n % 3 - 1] != 0);
                if inside {
                    for c in 0..3 {
                        let i = 3 * (y * 160 + x) + c;
                        worst =
                            worst.max((i32::from(rendered.as_raw()[i]) - i32::from(srgb[i])).abs());
                    }
                }
            }
        }
        let iou = both as f64 / either.max(1) as f64;
        assert!(either > 50, "{name}: something is in view");
        assert!(iou >= 0.97, "{name}: silhouette IoU {iou}");
        assert!(worst <= 3, "{name}: interior colour differs by {worst} LSB");
    }
}

#[test]
fn povray_shows_the_shadows_the_preview_draws() {
    // The box crossing the sunlight at 0.6c: POV-Ray draws the frame's vertex colours, so the
    // shadow refined into the mesh is where the preview has it.
    let (scene, preview) = crate::lamps::crossing_box_scene("pov-shadow");
    let out = scene.parent().unwrap().join("pov");
    let rendered = export_and_render(&scene, 0, &out, (320, 180));
    let (iou, dark) = crate::lamps::shadow_iou(&preview, &rendered);
    assert!(dark > 300, "the preview draws a shadow: {dark} pixels");
    // Measured: IoU 1.000 of 817 dark floor pixels.
    assert!(
        iou > 0.9,
        "POV-Ray's shadow against the preview's: IoU {iou:.3}"
    );
}

#[test]
fn the_sequence_ini_renders_every_frame() {
    let out = scratch("pov-seq");
    let scene = repo().join("examples/terrell_cube.toml");
    let o = relexport()
        .args(["export", "--format", "pov", "--quiet", "--frames", "39..41"])
        .arg(&scene)
        .arg("-o")
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success());
    let r = povray()
        .current_dir(&out)
        .args(["-D", "sequence.ini", "+W32", "+H18"])
        .output()
        .unwrap();
    assert!(r.status.success(), "{}", String::from_utf8_lossy(&r.stderr));
    let pngs = std::fs::read_dir(&out)
        .unwrap()
        .filter(|e| {
            e.as_ref()
                .unwrap()
                .file_name()
                .to_string_lossy()
                .starts_with("render_")
        })
        .count();
    assert_eq!(pngs, 3);
}

/// A textured object's POV-Ray frame reads its baked texture beside it: `verify` checks the image
/// is there, and replacing the folder's sequence removes it with its frame.
#[test]
fn pov_texture_images_are_verified_and_replaced_with_their_frames() {
    let out = scratch("pov-texture");
    let export = |scene: &str, extra: &[&str]| {
        let o = relexport()
            .args(["export", "--format", "pov", "--quiet", "--frames", "5..6"])
            .args(extra)
            .arg(repo().join("examples").join(scene))
            .arg("-o")
            .arg(&out)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    };
    export("textured_globe.toml", &[]);
    let verify = || {
        relexport()
            .args(["verify", "--partial"])
            .arg(&out)
            .output()
            .unwrap()
    };
    assert!(verify().status.success());
    let image = out.join("frame_00005_texture_000.png");
    let pov = std::fs::read_to_string(out.join("frame_00005.pov")).unwrap();
    assert!(
        pov.contains("image_map { png \"frame_00005_texture_000.png\""),
        "{pov}"
    );
    std::fs::remove_file(&image).unwrap();
    let v = verify();
    let e = String::from_utf8_lossy(&v.stderr);
    assert!(!v.status.success(), "verified without its texture");
    assert!(
        e.contains("frame_00005.pov") && e.contains("frame_00005_texture_000.png"),
        "{e}"
    );
    // Another scene replaces the sequence: the old frames go, and the textures they read.
    export("terrell_cube.toml", &["--replace"]);
    assert!(!out.join("frame_00006_texture_000.png").exists());
    assert!(out.join("frame_00006.pov").exists());
}
