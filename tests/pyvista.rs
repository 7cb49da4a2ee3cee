//! The pyvista renderer (exporters/pyvista/relexport_pyvista.py) on exported frames, with the
//! real pyvista/VTK off-screen, compared with the preview rasterizer.

use crate::common::*;
use std::path::PathBuf;

fn python() -> PathBuf {
    let p = std::env::var_os("RELEXPORT_PYTHON")
        .map(PathBuf::from)
        .unwrap_or_else(|| {
            PathBuf::from(std::env::var_os("HOME").unwrap())
                .join(".cache/relexport/venv-py/bin/python")
        });
    assert!(
        p.exists(),
        "no Python with pyvista at {}: run scripts/setup.sh",
        p.display()
    );
    p
}

fn script() -> PathBuf {
    repo().join("exporters/pyvista/relexport_pyvista.py")
}

fn export_frames(name: &str, frames: &str) -> PathBuf {
    let out = scratch("pyvista");
    let o = relexport()
        .args(["export", "--quiet", "--frames", frames])
        .arg(repo().join("examples").join(name))
        .arg("-o")
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    out
}

#[test]
fn pyvista_silhouette_agrees_with_the_preview() {
    for (name, k) in [("plate6_board.toml", 60u32), ("terrell_cube.toml", 40)] {
        let out = export_frames(name, &k.to_string());
        let png = out.join("pyvista.png");
        let o = std::process::Command::new(python())
            .arg(script())
            .arg("render")
            .arg(out.join(format!("frame_{k:05}.glb")))
            .arg("-o")
            .arg(&png)
            .args(["--size", "160x90"])
            .output()
            .unwrap();
        assert!(
            o.status.success(),
            "pyvista render failed: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        let rendered = image::open(&png).unwrap().to_rgb8();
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
