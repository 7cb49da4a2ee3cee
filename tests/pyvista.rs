//! The pyvista renderer (exporters/pyvista/relexport_pyvista.py) on exported frames, with the
//! real pyvista/VTK off-screen, compared with the preview rasterizer.

use crate::common::*;
use std::path::PathBuf;

fn python() -> PathBuf {
    installed(
        "RELEXPORT_PYTHON",
        "venv-py/bin/python",
        "Python with pyvista",
    )
}

fn script() -> PathBuf {
    repo().join("exporters/pyvista/relexport_pyvista.py")
}

fn export_frames(name: &str, frames: &str) -> PathBuf {
    export_scene(
        &repo().join("examples").join(name),
        frames,
        scratch("pyvista"),
    )
}

/// `relexport export` of `frames` of `scene` into `out`.
fn export_scene(scene: &std::path::Path, frames: &str, out: PathBuf) -> PathBuf {
    let o = relexport()
        .args(["export", "--quiet", "--frames", frames])
        .arg(scene)
        .arg("-o")
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    out
}

/// `relexport_pyvista.py render` of frame `k` in `out` at `size` (WxH), read back.
fn render_frame(out: &std::path::Path, k: u32, size: &str) -> image::RgbImage {
    let png = out.join("pyvista.png");
    let o = std::process::Command::new(python())
        .arg(script())
        .arg("render")
        .arg(out.join(format!("frame_{k:05}.glb")))
        .arg("-o")
        .arg(&png)
        .args(["--size", size])
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "pyvista render failed: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    image::open(&png).unwrap().to_rgb8()
}

#[test]
fn pyvista_silhouette_agrees_with_the_preview() {
    // Rigid, turning (keyed and spinning) and shape-animated bodies.
    for (name, k) in [
        ("plate6_board.toml", 60u32),
        ("terrell_cube.toml", 40),
        ("tumbling_cube.toml", 60),
        ("rolling_wheel.toml", 6),
        ("pulsing_star.toml", 16),
    ] {
        let out = export_frames(name, &k.to_string());
        let rendered = render_frame(&out, k, "160x90");
        assert_eq!((rendered.width(), rendered.height()), (160, 90));
        let preview = small_preview(&repo().join("examples").join(name), k);
        let srgb = preview.to_srgb8(1.0);
        let (mut both, mut either) = (0usize, 0usize);
        for i in 0..160 * 90 {
            let a = rendered.as_raw()[3 * i..3 * i + 3].iter().any(|&c| c > 8);
            let b = srgb[3 * i..3 * i + 3].iter().any(|&c| c > 8);
            both += usize::from(a && b);
            either += usize::from(a || b);
        }
        let iou = both as f64 / either.max(1) as f64;
        assert!(either > 50, "{name}: something in view");
        assert!(iou >= 0.95, "{name}: silhouette IoU {iou}");
    }
}

#[test]
fn pyvista_shows_the_shadows_the_preview_draws() {
    // The box crossing the sunlight at 0.6c, its shadow refined into the mesh's colours.
    let (scene, preview) = crate::lamps::crossing_box_scene("pyvista-shadow");
    let out = export_scene(&scene, "0", scene.parent().unwrap().join("frames"));
    let rendered = render_frame(&out, 0, "320x180");
    let (iou, dark) = crate::lamps::shadow_iou(&preview, &rendered);
    assert!(dark > 300, "the preview draws a shadow: {dark} pixels");
    // Measured: IoU 0.991 of 817 dark floor pixels.
    assert!(
        iou > 0.9,
        "pyvista's shadow against the preview's: IoU {iou:.3}"
    );
}

#[test]
fn pyvista_renders_a_sequence_to_a_gif() {
    let out = export_frames("terrell_cube.toml", "39..41");
    let gif = out.join("seq.gif");
    let o = std::process::Command::new(python())
        .arg(script())
        .arg("sequence")
        .arg(&out)
        .arg("-o")
        .arg(&gif)
        .args(["--size", "80x45", "--hdr"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    use image::AnimationDecoder;
    let decoder = image::codecs::gif::GifDecoder::new(std::io::BufReader::new(
        std::fs::File::open(&gif).unwrap(),
    ))
    .unwrap();
    assert_eq!(decoder.into_frames().count(), 3);
    // Bad input: a clear message, non-zero exit.
    let o = std::process::Command::new(python())
        .arg(script())
        .args(["render", "missing.glb", "-o", "x.png"])
        .current_dir(&out)
        .output()
        .unwrap();
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("missing.glb"));
}

#[test]
fn pyvista_turntable_orbits_the_apparent_geometry() {
    let out = export_frames("terrell_cube.toml", "40");
    let gif = out.join("turn.gif");
    let o = std::process::Command::new(python())
        .arg(script())
        .arg("turntable")
        .arg(out.join("frame_00040.glb"))
        .arg("-o")
        .arg(&gif)
        .args(["--size", "96x96", "--steps", "8"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    use image::AnimationDecoder;
    let frames: Vec<image::RgbaImage> = image::codecs::gif::GifDecoder::new(
        std::io::BufReader::new(std::fs::File::open(&gif).unwrap()),
    )
    .unwrap()
    .into_frames()
    .map(|f| f.unwrap().into_buffer())
    .collect();
    assert_eq!(frames.len(), 8, "one GIF frame per step");
    let masks: Vec<Vec<bool>> = frames
        .iter()
        .map(|f| {
            f.pixels()
                .map(|p| p.0[..3].iter().any(|&c| c > 8))
                .collect()
        })
        .collect();
    for (i, m) in masks.iter().enumerate() {
        // The bounding sphere spans 1/1.2 of the view: the cube is big in every view.
        let covered = m.iter().filter(|&&b| b).count();
        assert!(covered > 96 * 96 / 10, "view {i}: {covered} pixels");
    }
    // The camera really moves: a quarter turn later the picture differs in many pixels.
    let differ = frames[0]
        .pixels()
        .zip(frames[2].pixels())
        .filter(|(a, b)| (0..3).any(|c| a.0[c].abs_diff(b.0[c]) > 16))
        .count();
    assert!(
        differ > 96 * 96 / 20,
        "views 0 and 2 differ in {differ} pixels"
    );
}

#[test]
fn pyvista_writes_an_mp4_that_reads_back() {
    let out = export_frames("terrell_cube.toml", "38..42");
    let mp4 = out.join("seq.mp4");
    let o = std::process::Command::new(python())
        .arg(script())
        .arg("sequence")
        .arg(&out)
        .arg("-o")
        .arg(&mp4)
        .args(["--size", "96x54"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let o = std::process::Command::new(python())
        .args([
            "-c",
            "import sys, imageio.v2 as iio; r = iio.get_reader(sys.argv[1]); m = r.get_meta_data(); \
             print(r.count_frames(), m['fps'], *m['size'])",
        ])
        .arg(&mp4)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = String::from_utf8_lossy(&o.stdout);
    assert_eq!(
        text.split_whitespace().collect::<Vec<_>>(),
        ["5", "24.0", "96", "54"],
        "{text}"
    );
}

/// A textured object: pyvista shows the baked texture through TEXCOORD_0 as the preview does.
#[test]
fn pyvista_shows_a_textured_globe_as_the_preview_draws_it() {
    let k = 6u32;
    let out = export_frames("textured_globe.toml", &k.to_string());
    let rendered = render_frame(&out, k, "320x180");
    let loaded =
        relexport_exporters::export::load_scene(&repo().join("examples/textured_globe.toml"))
            .unwrap();
    let preview = relexport_exporters::preview::render(
        &loaded.plan,
        None,
        k,
        &relexport_exporters::preview::PreviewOptions {
            size: Some([320, 180]),
            ..Default::default()
        },
    )
    .to_srgb8(1.0);
    let (mut sum, mut n) = (0u64, 0u64);
    for (a, b) in rendered.as_raw().chunks(3).zip(preview.chunks(3)) {
        let lit = |p: &[u8]| p.iter().map(|&c| u32::from(c)).sum::<u32>() > 10;
        if lit(a) && lit(b) {
            sum += a
                .iter()
                .zip(b)
                .map(|(x, y)| u64::from(x.abs_diff(*y)))
                .sum::<u64>();
            n += 3;
        }
    }
    assert!(n > 3 * 1500, "the globe in both images: {n} values");
    let mean = sum as f64 / n as f64;
    // Measured 0.7 levels at 480 × 270; the texture upside down gives 8.1.
    assert!(mean < 2.5, "mean difference {mean} of 255");
}
