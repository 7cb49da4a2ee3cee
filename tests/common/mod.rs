//! Helpers shared by the test modules.

use glam::DVec3;
use relexport::mesh::{Builtin, Mesh};
use relexport::scene::{self, MeshSource};
use relexport::Plan;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};

/// Builds a plan from scene text whose objects are all builtins.
pub fn plan(text: &str) -> Plan {
    let desc = scene::parse(text, "test.toml").unwrap_or_else(|e| panic!("{e}"));
    let meshes = desc
        .objects
        .iter()
        .map(|o| match &o.mesh {
            MeshSource::Builtin { shape, segments } => shape.mesh(*segments).unwrap(),
            MeshSource::File(f) => panic!("test scenes use builtins, not {f}"),
        })
        .collect();
    Plan::new(desc, meshes)
}

/// Builds a plan from scene text and explicit meshes.
pub fn plan_with(text: &str, meshes: Vec<Mesh>) -> Plan {
    Plan::new(
        scene::parse(text, "test.toml").unwrap_or_else(|e| panic!("{e}")),
        meshes,
    )
}

/// A one-triangle mesh with a corner at the origin, of size `s` (a "point" when `s` is tiny).
pub fn speck(s: f64) -> Mesh {
    Mesh {
        positions: vec![
            DVec3::ZERO,
            DVec3::new(s, 0.0, 0.0),
            DVec3::new(0.0, s, 0.0),
        ],
        colors: None,
        normals: None,
        triangles: vec![[0, 1, 2]],
    }
}

/// Index of the cube vertex at `p`.
pub fn vertex_at(mesh: &Mesh, p: DVec3) -> usize {
    mesh.positions
        .iter()
        .position(|q| (*q - p).length() < 1e-12)
        .unwrap_or_else(|| panic!("no vertex at {p:?}"))
}

/// The cube builtin (side 2), one quad per face.
pub fn cube() -> Mesh {
    Builtin::Cube.mesh(1).unwrap()
}

/// Relative difference |a − b| / |b|.
pub fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs().max(1e-300)
}

/// splitmix64: a tiny deterministic generator for property tests.
pub struct Rng(pub u64);

impl Rng {
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in [a, b).
    pub fn uniform(&mut self, a: f64, b: f64) -> f64 {
        a + (b - a) * ((self.next_u64() >> 11) as f64 / (1u64 << 53) as f64)
    }

    /// Uniform in the ball of radius r.
    pub fn ball(&mut self, r: f64) -> DVec3 {
        loop {
            let v = DVec3::new(
                self.uniform(-1.0, 1.0),
                self.uniform(-1.0, 1.0),
                self.uniform(-1.0, 1.0),
            );
            if v.length_squared() <= 1.0 {
                return v * r;
            }
        }
    }
}

/// A fresh, empty folder in the tests' scratch space.
pub fn scratch(name: &str) -> PathBuf {
    static N: AtomicUsize = AtomicUsize::new(0);
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!(
        "{name}-{}-{}",
        std::process::id(),
        N.fetch_add(1, Ordering::SeqCst)
    ));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// The repository root.
pub fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .unwrap()
        .to_path_buf()
}

/// The relexport binary built for these tests.
pub fn relexport() -> std::process::Command {
    std::process::Command::new(env!("CARGO_BIN_EXE_relexport"))
}

/// Writes `text` as `scene.toml` (and `files` beside it) into a fresh scratch folder and runs
/// `relexport export scene.toml -o out --quiet` there. Returns the output and the `out` folder.
pub fn export_text(
    name: &str,
    text: &str,
    files: &[(&str, &[u8])],
) -> (std::process::Output, PathBuf) {
    let dir = scratch(name);
    let scene = dir.join("scene.toml");
    std::fs::write(&scene, text).unwrap();
    for (f, bytes) in files {
        std::fs::write(dir.join(f), bytes).unwrap();
    }
    let out = dir.join("out");
    let o = relexport()
        .arg("export")
        .arg(&scene)
        .arg("-o")
        .arg(&out)
        .arg("--quiet")
        .output()
        .unwrap();
    (o, out)
}

/// The preview (160 × 90) of frame `k` of a scene file, through the loader.
pub fn small_preview(scene: &Path, k: u32) -> relexport::raster::Image {
    let loaded = relexport_exporters::export::load_scene(scene).unwrap();
    relexport_exporters::preview::render(
        &loaded.plan,
        None,
        k,
        &relexport_exporters::preview::PreviewOptions {
            size: Some([160, 90]),
            ..Default::default()
        },
    )
}
