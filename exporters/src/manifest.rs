//! `sequence.json`: the manifest of an exported frame sequence.
//!
//! It names the format and version, the scene, `c`, the effects, the camera, and per frame its
//! index, observer proper time, file and counts. Shards exported with `--frames` into one folder
//! merge: a manifest already there for the same scene (same name and frame count) keeps its
//! frames, and the new ones replace entries with the same index.

use relexport::scene::Effects;
use relexport::Plan;
use serde::{Deserialize, Serialize};

/// The `format` field.
pub const FORMAT: &str = "relexport-sequence";
/// The `version` field. Bumped on any incompatible change.
pub const VERSION: u32 = 1;
/// The manifest's file name inside an output folder.
pub const FILE_NAME: &str = "sequence.json";

/// The exported camera.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Camera {
    /// Vertical field of view in degrees.
    pub fov_deg: f64,
    /// Image size (width, height) in pixels.
    pub resolution: [u32; 2],
    /// Viewing direction in the observer frame.
    pub look: [f64; 3],
    /// Up direction in the observer frame.
    pub up: [f64; 3],
}

/// One object of the scene.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Object {
    /// Node name in every frame.
    pub name: String,
    /// World-frame velocity (fraction of c).
    pub beta: [f64; 3],
    /// Lorentz factor.
    pub gamma: f64,
}

/// How subdivision ended for a frame.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Subdivision {
    /// Vertices added by subdivision.
    pub added_vertices: usize,
    /// Factor by which the tolerance was loosened to fit `max_triangles` (1: not at all).
    pub coarsened: f64,
}

/// One written frame.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FrameEntry {
    /// Index of the frame in the whole scene.
    pub index: u32,
    /// Observer proper time (scene time units).
    pub observer_time: f64,
    /// File name, relative to the manifest.
    pub file: String,
    /// Vertices in the frame.
    pub vertices: usize,
    /// Triangles in the frame.
    pub triangles: usize,
    /// How subdivision ended.
    pub subdivision: Subdivision,
    /// Vertices whose general light-cone solve did not converge (best estimates written).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub unconverged: usize,
}

fn is_zero(n: &usize) -> bool {
    *n == 0
}

/// The manifest.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Manifest {
    /// Always [`FORMAT`].
    pub format: String,
    /// Always [`VERSION`].
    pub version: u32,
    /// The program that wrote it.
    pub generator: String,
    /// Scene name.
    pub scene: String,
    /// Speed of light in scene length per scene time.
    pub c: f64,
    /// Playback frames per second.
    pub fps: f64,
    /// Frames in the whole scene (not only those written).
    pub frame_count: u32,
    /// Observer proper time of the first and last frame of the scene.
    pub time: [f64; 2],
    /// Effects the scene called for.
    pub effects: Effects,
    /// Subdivision tolerance: `{"px": 0.5}` or `{"arcmin": 1.0}`, or null when off.
    pub tolerance: Option<serde_json::Value>,
    /// The observer camera.
    pub camera: Camera,
    /// Observer velocity (world frame).
    pub observer_beta: [f64; 3],
    /// Objects, in scene order.
    pub objects: Vec<Object>,
    /// Written frames, by index.
    pub frames: Vec<FrameEntry>,
    /// The bundled single-file form (`export --bundle`), when written: files holding
    /// consecutive frames, each one node per frame animated by a STEP scale animation.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub bundle: Vec<BundleFile>,
}

/// One file of the bundled form.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BundleFile {
    /// File name, relative to the manifest.
    pub file: String,
    /// First and last frame index it holds (inclusive).
    pub frames: [u32; 2],
}

impl Manifest {
    /// A manifest for `plan` listing `frames` (sorted by index).
    pub fn new(plan: &Plan, mut frames: Vec<FrameEntry>) -> Manifest {
        frames.sort_by_key(|f| f.index);
        let s = &plan.scene;
        Manifest {
            format: FORMAT.to_string(),
            version: VERSION,
            generator: crate::gltf_writer::GENERATOR.to_string(),
            scene: s.name.clone(),
            c: s.c,
            fps: s.time.fps,
            frame_count: s.time.frames,
            time: [s.time.start, s.time.end],
            effects: s.effects,
            tolerance: s.accuracy.subdivide.then(|| match s.accuracy.tolerance {
                relexport::scene::ToleranceSpec::Pixels(px) => serde_json::json!({ "px": px }),
                relexport::scene::ToleranceSpec::Arcmin(a) => serde_json::json!({ "arcmin": a }),
            }),
            camera: Camera {
                fov_deg: s.observer.fov_deg,
                resolution: s.observer.resolution,
                look: s.observer.look.to_array(),
                up: s.observer.up.to_array(),
            },
            observer_beta: s.observer.beta.vector().to_array(),
            objects: plan
                .objects
                .iter()
                .map(|o| Object {
                    name: o.name.clone(),
                    beta: o.beta.vector().to_array(),
                    gamma: o.gamma,
                })
                .collect(),
            frames,
            bundle: Vec::new(),
        }
    }

    /// Keeps the frames of `previous` that this manifest does not replace, when `previous`
    /// describes the same scene (everything but the frame list equal). Returns whether it merged.
    pub fn merge_previous(&mut self, previous: &Manifest) -> bool {
        let same = Manifest {
            frames: Vec::new(),
            generator: String::new(),
            bundle: Vec::new(),
            ..previous.clone()
        } == Manifest {
            frames: Vec::new(),
            generator: String::new(),
            bundle: Vec::new(),
            ..self.clone()
        };
        if !same {
            return false;
        }
        for f in &previous.frames {
            if !self.frames.iter().any(|g| g.index == f.index) {
                self.frames.push(f.clone());
            }
        }
        self.frames.sort_by_key(|f| f.index);
        true
    }
}

/// File name of bundle chunk `i` of `n`: `sequence.glb` when there is one, else
/// `sequence_000.glb`, `sequence_001.glb`, ...
pub fn bundle_file_name(i: usize, n: usize) -> String {
    if n == 1 {
        "sequence.glb".to_string()
    } else {
        format!("sequence_{i:03}.glb")
    }
}

/// Whether `name` is one of the names [`bundle_file_name`] gives.
pub fn is_bundle_file_name(name: &str) -> bool {
    name == "sequence.glb"
        || name
            .strip_prefix("sequence_")
            .and_then(|r| r.strip_suffix(".glb"))
            .is_some_and(|d| d.len() >= 3 && d.bytes().all(|b| b.is_ascii_digit()))
}

/// File name of frame `k`: `frame_00000.glb` (zero-padded to five digits, more when needed).
pub fn frame_file_name(k: u32) -> String {
    format!("frame_{k:05}.glb")
}
