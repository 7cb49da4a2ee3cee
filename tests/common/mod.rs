//! Helpers shared by the test modules.

use glam::DVec3;
use relexport::frame::PlanOptions;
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
    plan_meshes(desc, meshes)
}

/// Plans a parsed scene with its meshes as given (smooth normals where a mesh has none), through
/// the validating constructor every caller uses.
pub fn plan_meshes(desc: scene::SceneDescription, meshes: Vec<Mesh>) -> Plan {
    Plan::try_with(desc, meshes, &PlanOptions { crease_deg: None })
        .unwrap_or_else(|e| panic!("{e}"))
}

/// Builds a plan from scene text and explicit meshes.
pub fn plan_with(text: &str, meshes: Vec<Mesh>) -> Plan {
    plan_meshes(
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
        triangles: vec![[0, 1, 2]].into(),
        ..Mesh::default()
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

/// The manifest (`sequence.json`) of an export folder.
pub fn manifest(dir: &Path) -> relexport_exporters::manifest::Manifest {
    serde_json::from_slice(&std::fs::read(dir.join("sequence.json")).unwrap()).unwrap()
}

/// Reads a float VEC3 accessor of a .glb back into f32 triples.
pub fn read_vec3(doc: &gltf::Gltf, accessor: &gltf::Accessor) -> Vec<[f32; 3]> {
    assert_eq!(accessor.data_type(), gltf::accessor::DataType::F32);
    assert_eq!(accessor.dimensions(), gltf::accessor::Dimensions::Vec3);
    let view = accessor.view().unwrap();
    let blob = doc.blob.as_ref().unwrap();
    let start = view.offset() + accessor.offset();
    (0..accessor.count())
        .map(|i| {
            let b = &blob[start + 12 * i..start + 12 * i + 12];
            [0, 1, 2].map(|k| f32::from_le_bytes(b[4 * k..4 * k + 4].try_into().unwrap()))
        })
        .collect()
}

/// A tool scripts/setup.sh installs: the path in environment variable `var` (set by
/// `scripts/setup.sh --env`), else `cache` below ~/.cache/relexport; panics naming it when absent.
pub fn installed(var: &str, cache: &str, what: &str) -> PathBuf {
    let p = std::env::var_os(var).map(PathBuf::from).unwrap_or_else(|| {
        PathBuf::from(std::env::var_os("HOME").unwrap())
            .join(".cache/relexport")
            .join(cache)
    });
    assert!(
        p.exists(),
        "{what} is not installed at {}: run scripts/setup.sh",
        p.display()
    );
    p
}

/// Where scripts/setup.sh installed the Khronos glTF-Validator.
pub fn validator_modules() -> PathBuf {
    let p = installed(
        "RELEXPORT_NODE_MODULES",
        "node/node_modules",
        "the Khronos glTF-Validator",
    );
    assert!(
        p.join("gltf-validator").exists(),
        "the Khronos glTF-Validator is not installed in {}: run scripts/setup.sh",
        p.display()
    );
    p
}

/// Runs glTF-Validator on `files`; panics with its report unless every file has 0 errors.
pub fn assert_valid_gltf(files: &[PathBuf]) {
    let o = std::process::Command::new("node")
        .arg(repo().join("scripts/validate_gltf.mjs"))
        .args(files)
        .env("RELEXPORT_NODE_MODULES", validator_modules())
        .output()
        .expect("node runs (scripts/setup.sh installs it)");
    let report = String::from_utf8_lossy(&o.stdout);
    assert!(
        o.status.success(),
        "glTF-Validator found errors:\n{report}{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert_eq!(
        report.matches(": 0 errors").count(),
        files.len(),
        "{report}"
    );
}

/// Standard base64 with padding (RFC 4648), for data: URIs.
pub fn base64(bytes: &[u8]) -> String {
    const A: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut out = String::new();
    for c in bytes.chunks(3) {
        let n = (u32::from(c[0]) << 16)
            | (u32::from(*c.get(1).unwrap_or(&0)) << 8)
            | u32::from(*c.get(2).unwrap_or(&0));
        for k in 0..4 {
            if k <= c.len() {
                out.push(A[(n >> (18 - 6 * k) & 63) as usize] as char);
            } else {
                out.push('=');
            }
        }
    }
    out
}

/// `DIR/heavy.toml`: a sphere of `segments` passing at 0.8c over `frames` frames, heavy enough
/// per frame that a process can be stopped while it exports.
pub fn heavy_scene(dir: &Path, frames: u32, segments: u32) -> PathBuf {
    let scene = dir.join("heavy.toml");
    std::fs::write(
        &scene,
        format!(
            "name = \"heavy\"\n[time]\nend = 10.0\nframes = {frames}\n[[object]]\nname = \"a\"\n\
             mesh = \"builtin:sphere\"\nsegments = {segments}\nposition = [-2.0, 0.0, -8.0]\n\
             velocity = [0.8, 0.0, 0.0]\n"
        ),
    )
    .unwrap();
    scene
}
