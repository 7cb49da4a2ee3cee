//! `sequence.json`: the manifest of an exported frame sequence.
//!
//! It names the format and version, the scene, `c`, the effects, the camera, and per frame its
//! index, observer proper time, file and counts (exporters/OUTPUT_FORMAT.md).
//!
//! ## Shards
//!
//! Exports with `--frames` into one folder merge into one manifest, also when they run at the
//! same time, on one machine or on several sharing the folder: every change is a read, merge and
//! atomic rewrite of `sequence.json` under an exclusive lock on `.sequence.lock` beside it
//! ([`update`]; `flock`, which Linux also honours across NFS), and an export records its frames
//! as they complete, so a shard that is killed leaves every frame it finished listed (up to the
//! last quarter second) and none that it did not. Shards of different scenes, settings, meshes or
//! relexport versions are told apart by the manifest's `generator` and `fingerprint` and refused.

use crate::ExportError;
use relexport::scene::Effects;
use relexport::Plan;
use serde::{Deserialize, Serialize};
use std::path::Path;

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
    /// The texture images a POV-Ray frame reads (its textured objects' baked textures), as its
    /// writer reported them; empty for glTF frames.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub textures: Vec<String>,
}

impl FrameEntry {
    /// The files of this frame: its own, then the textures it reads.
    pub fn files(&self) -> impl Iterator<Item = &String> {
        std::iter::once(&self.file).chain(&self.textures)
    }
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
    /// What the frames were computed from: a hash of the scene's settings and meshes
    /// ([`fingerprint`]); shards into one folder must agree on it.
    #[serde(default)]
    pub fingerprint: String,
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
            fingerprint: fingerprint(plan),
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

    /// Whether `other` describes frames of the same computation (format, version, generator
    /// and fingerprint equal), so that the two can share a folder.
    pub fn same_source(&self, other: &Manifest) -> bool {
        self.format == other.format
            && self.version == other.version
            && self.generator == other.generator
            && self.fingerprint == other.fingerprint
    }

    /// How messages name the source of a manifest.
    fn source(&self) -> String {
        format!(
            "scene \"{}\" ({}, fingerprint {})",
            self.scene,
            self.generator,
            if self.fingerprint.is_empty() {
                "none"
            } else {
                &self.fingerprint
            }
        )
    }

    /// Adds `entries` (replacing those with the same index) and, when given, the bundle files
    /// of frames `range` (replacing listed bundle files that overlap it). Returns the names of
    /// the bundle files no longer listed.
    fn merge(
        &mut self,
        entries: &[FrameEntry],
        bundle: Option<((u32, u32), &[BundleFile])>,
    ) -> Vec<String> {
        for e in entries {
            match self.frames.binary_search_by_key(&e.index, |f| f.index) {
                Ok(i) => self.frames[i] = e.clone(),
                Err(i) => self.frames.insert(i, e.clone()),
            }
        }
        let Some(((a, b), files)) = bundle else {
            return Vec::new();
        };
        let (stale, kept): (Vec<BundleFile>, Vec<BundleFile>) = std::mem::take(&mut self.bundle)
            .into_iter()
            .partition(|f| f.frames[0] <= b && a <= f.frames[1]);
        self.bundle = kept;
        self.bundle.extend(files.iter().cloned());
        self.bundle.sort_by_key(|f| f.frames[0]);
        stale
            .into_iter()
            .map(|f| f.file)
            .filter(|name| !files.iter().any(|g| &g.file == name))
            .collect()
    }
}

/// A hash (hex) of everything a frame is computed from: the scene's settings (its [`Debug`]
/// form, without file locations, by 64-bit FNV-1a over bytes) and every mesh's positions,
/// triangles, colours and normals, bit for bit. The mesh arrays are hashed in fixed blocks of
/// [`FINGERPRINT_BLOCK`] items, each by FNV-1a's step over 64-bit words and in parallel, and the
/// blocks' hashes are hashed in order: equal inputs give equal fingerprints on every machine and
/// with any number of threads.
pub fn fingerprint(plan: &Plan) -> String {
    use rayon::prelude::*;
    const BASIS: u64 = 0xcbf2_9ce4_8422_2325;
    const PRIME: u64 = 0x0100_0000_01b3;
    fn words(h: u64, v: impl IntoIterator<Item = u64>) -> u64 {
        v.into_iter().fold(h, |h, x| (h ^ x).wrapping_mul(PRIME))
    }
    /// The hashes of `items`' blocks, each over the words `to_words` gives.
    fn blocks<T: Sync, const N: usize>(items: &[T], to_words: fn(&T) -> [u64; N]) -> Vec<u64> {
        items
            .par_chunks(FINGERPRINT_BLOCK)
            .map(|b| words(BASIS, b.iter().flat_map(to_words)))
            .collect()
    }
    let vectors = |v: &[glam::DVec3]| blocks(v, |p| p.to_array().map(f64::to_bits));
    let mut scene = plan.scene.clone();
    for o in &mut scene.objects {
        o.location = None;
    }
    let mut h = words(BASIS, format!("{scene:?}").bytes().map(u64::from));
    for i in 0..plan.objects.len() {
        let m = plan.mesh(i);
        h = words(h, [m.positions.len() as u64, m.triangles.len() as u64]);
        h = words(h, vectors(&m.positions));
        h = words(h, blocks(&m.triangles, |t| t.map(u64::from)));
        for extra in [&m.colors, &m.normals] {
            h = match extra {
                Some(v) => words(h, vectors(v)),
                None => words(h, [u64::from(b'-')]),
            };
        }
    }
    format!("{h:016x}")
}

/// Items (vertices, triangles) per block of [`fingerprint`].
pub const FINGERPRINT_BLOCK: usize = 1 << 14;

/// The lock file of an output folder's manifest.
pub const LOCK_FILE_NAME: &str = ".sequence.lock";

/// What [`update`] did.
#[derive(Debug, Clone)]
pub struct Updated {
    /// The manifest as written.
    pub manifest: Manifest,
    /// Whether the folder already held frames of the same scene that this update kept.
    pub merged: bool,
}

/// Reads `dir`'s manifest, checks that it may be merged with `header`, adds `entries` and the
/// bundle files of a range, and writes it back atomically — all under an exclusive lock on
/// `dir/.sequence.lock`, so that concurrent shards never lose each other's frames. Bundle files
/// that are no longer listed are deleted. With `replace`, a manifest of another scene (but not a
/// file that is not a relexport manifest) is discarded together with the frame and bundle files
/// it lists.
///
/// # Errors
/// [`ExportError::Folder`] for a `sequence.json` that is not a relexport manifest, or one of
/// another scene, settings or relexport version (naming both) without `replace`; I/O errors.
pub fn update(
    dir: &Path,
    header: &Manifest,
    entries: &[FrameEntry],
    bundle: Option<((u32, u32), &[BundleFile])>,
    replace: bool,
) -> Result<Updated, ExportError> {
    let lock = lock_folder(dir)?;
    let path = dir.join(FILE_NAME);
    let existing = match std::fs::read(&path) {
        Ok(bytes) => Some(parse_own(&path, &bytes)?),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => None,
        Err(e) => return Err(ExportError::io(&path, e)),
    };
    let mut discarded = false;
    let (mut m, merged) = match existing {
        Some(prev) if prev.same_source(header) => {
            let merged = !prev.frames.is_empty();
            (prev, merged)
        }
        Some(prev) if replace => {
            discarded = true;
            for name in prev.frames.iter().flat_map(FrameEntry::files) {
                remove_listed(dir, name)?;
            }
            for b in &prev.bundle {
                remove_listed(dir, &b.file)?;
            }
            (header.clone(), false)
        }
        Some(prev) => {
            return Err(ExportError::Folder {
                path,
                message: format!(
                    "holds frames of {} but this export is {}: export into another folder, or \
                     pass --replace to start this one anew",
                    prev.source(),
                    header.source()
                ),
            })
        }
        None => (header.clone(), false),
    };
    // The header of this export (e.g. a newer generator string of the same version) wins.
    let frames = std::mem::take(&mut m.frames);
    let old_bundle = std::mem::take(&mut m.bundle);
    m = Manifest {
        frames,
        bundle: old_bundle,
        ..header.clone()
    };
    let stale = m.merge(entries, bundle);
    if entries.is_empty() && bundle.is_none() && !discarded {
        // A check before any frame is written: nothing to record yet.
        return Ok(Updated {
            manifest: m,
            merged,
        });
    }
    let mut text = serde_json::to_string_pretty(&m).expect("manifest serialises");
    text.push('\n');
    crate::files::write_atomic(&path, text.as_bytes())?;
    for name in stale {
        remove_listed(dir, &name)?;
    }
    drop(lock);
    Ok(Updated {
        manifest: m,
        merged,
    })
}

/// What [`verify`] found in a sequence folder.
#[derive(Debug, Clone, PartialEq)]
pub struct Verified {
    /// The manifest.
    pub manifest: Manifest,
    /// Frames of the scene that the manifest does not list, as inclusive ranges.
    pub missing: Vec<(u32, u32)>,
    /// Listed files (frames and bundles) that are absent or incomplete, with what is wrong.
    pub broken: Vec<(String, String)>,
}

impl Verified {
    /// Every frame of the scene listed, every listed file complete.
    pub fn complete(&self) -> bool {
        self.missing.is_empty() && self.broken.is_empty()
    }
}

/// Checks a sequence folder, under its lock: `sequence.json` is a relexport manifest, every file
/// it lists is there and complete (a .glb whose header is glTF 2.0 and whose length is the
/// file's size, a non-empty .pov with the texture images it reads), and which frames of the
/// scene it does not list.
///
/// # Errors
/// [`ExportError::Folder`] for a missing or foreign manifest; I/O errors.
pub fn verify(dir: &Path) -> Result<Verified, ExportError> {
    let path = dir.join(FILE_NAME);
    if !path.is_file() {
        return Err(ExportError::Folder {
            path,
            message: "is not there: is this a relexport output folder?".to_string(),
        });
    }
    let lock = lock_folder(dir)?;
    let bytes = std::fs::read(&path).map_err(|e| ExportError::Folder {
        path: path.clone(),
        message: format!("cannot be read ({e}): is this a relexport output folder?"),
    })?;
    let manifest = parse_own(&path, &bytes)?;
    let mut missing = Vec::new();
    let mut next = 0;
    for f in &manifest.frames {
        if f.index > next {
            missing.push((next, f.index - 1));
        }
        next = next.max(f.index + 1);
    }
    if next < manifest.frame_count {
        missing.push((next, manifest.frame_count - 1));
    }
    let mut broken: Vec<(String, String)> = Vec::new();
    for f in &manifest.frames {
        if let Some(why) = file_problem(&dir.join(&f.file)) {
            broken.push((f.file.clone(), why));
            continue;
        }
        // A POV-Ray frame with the texture images its writer reported.
        if let Some((image, why)) = f
            .textures
            .iter()
            .find_map(|t| file_problem(&dir.join(t)).map(|why| (t, why)))
        {
            broken.push((
                f.file.clone(),
                format!("reads the texture {image}, which {why}"),
            ));
        }
    }
    broken.extend(
        manifest
            .bundle
            .iter()
            .filter_map(|b| file_problem(&dir.join(&b.file)).map(|why| (b.file.clone(), why))),
    );
    drop(lock);
    Ok(Verified {
        manifest,
        missing,
        broken,
    })
}

/// What is wrong with a listed output file, if anything.
fn file_problem(path: &Path) -> Option<String> {
    use std::io::Read;
    let meta = match std::fs::metadata(path) {
        Ok(m) => m,
        Err(e) => return Some(format!("cannot be read: {e}")),
    };
    if path.extension().is_some_and(|e| e == "glb") {
        let mut head = [0u8; 12];
        let read = std::fs::File::open(path).and_then(|mut f| f.read_exact(&mut head));
        if read.is_err() || &head[..4] != b"glTF" {
            return Some("is not a binary glTF file".to_string());
        }
        let version = u32::from_le_bytes([head[4], head[5], head[6], head[7]]);
        let length = u64::from(u32::from_le_bytes([head[8], head[9], head[10], head[11]]));
        if version != 2 || length != meta.len() {
            return Some(format!(
                "is incomplete: its header says glTF {version}, {length} bytes; the file has {}",
                meta.len()
            ));
        }
    } else if meta.len() == 0 {
        return Some("is empty".to_string());
    }
    None
}

/// Holds the exclusive lock on `dir/.sequence.lock` until the returned file is dropped (blocking
/// while another process holds it).
fn lock_folder(dir: &Path) -> Result<std::fs::File, ExportError> {
    let path = dir.join(LOCK_FILE_NAME);
    let lock = std::fs::OpenOptions::new()
        .create(true)
        .truncate(false)
        .write(true)
        .open(&path)
        .map_err(|e| ExportError::io(&path, e))?;
    lock.lock().map_err(|e| ExportError::io(&path, e))?;
    Ok(lock)
}

/// Parses a `sequence.json` that must be a relexport manifest.
fn parse_own(path: &Path, bytes: &[u8]) -> Result<Manifest, ExportError> {
    let foreign = |why: String| ExportError::Folder {
        path: path.to_path_buf(),
        message: format!(
            "{why}; refusing to replace it (export into another folder, or remove the file)"
        ),
    };
    let value: serde_json::Value = serde_json::from_slice(bytes)
        .map_err(|e| foreign(format!("is not a relexport manifest (not JSON: {e})")))?;
    match value.get("format").and_then(|f| f.as_str()) {
        Some(FORMAT) => {}
        other => {
            return Err(foreign(format!(
                "is not a relexport manifest (format {other:?}, expected \"{FORMAT}\")"
            )))
        }
    }
    match value.get("version").and_then(|v| v.as_u64()) {
        Some(v) if v == u64::from(VERSION) => {}
        other => {
            return Err(foreign(format!(
                "is a relexport manifest of version {other:?}, not {VERSION}"
            )))
        }
    }
    serde_json::from_value(value)
        .map_err(|e| foreign(format!("is not a complete relexport manifest ({e})")))
}

/// Deletes a file a manifest listed, if it is still there. Only plain file names (no path) of
/// the kinds relexport writes are touched.
fn remove_listed(dir: &Path, name: &str) -> Result<(), ExportError> {
    let plain = !name.contains(['/', '\\']) && !name.starts_with('.');
    let ours = name.ends_with(".glb") || name.ends_with(".pov") || name.ends_with(".png");
    if !(plain && ours) {
        return Ok(());
    }
    let path = dir.join(name);
    match std::fs::remove_file(&path) {
        Err(e) if e.kind() != std::io::ErrorKind::NotFound => Err(ExportError::io(&path, e)),
        _ => Ok(()),
    }
}

/// File name of bundle chunk `i` of `n` for frames `range` of a scene of `frames` frames:
/// `sequence.glb` (or `sequence_000.glb`, `sequence_001.glb`, … when split) for the whole scene;
/// `sequence_AAAAA-BBBBB.glb` (or `sequence_AAAAA-BBBBB_000.glb`, …) for a shard, so that shards
/// never write each other's bundles.
pub fn bundle_file_name(i: usize, n: usize, range: (u32, u32), frames: u32) -> String {
    let stem = if range == (0, frames.saturating_sub(1)) {
        "sequence".to_string()
    } else {
        format!("sequence_{:05}-{:05}", range.0, range.1)
    };
    if n == 1 {
        format!("{stem}.glb")
    } else {
        format!("{stem}_{i:03}.glb")
    }
}

/// File name of frame `k`: `frame_00000.glb` (zero-padded to five digits, more when needed).
pub fn frame_file_name(k: u32) -> String {
    format!("frame_{k:05}.glb")
}

#[cfg(test)]
mod tests {
    use super::*;
    use relexport::mesh::Mesh;

    /// A plan of one builtin sphere of more than two fingerprint blocks, its mesh changed by
    /// `edit` first.
    fn plan(edit: impl Fn(&mut Mesh)) -> Plan {
        let desc = relexport::scene::parse(
            "[[object]]\nname = \"ball\"\nmesh = \"builtin:sphere\"\nsegments = 400\n",
            "test",
        )
        .expect("scene");
        let mut mesh = relexport::mesh::Builtin::Sphere.mesh(400).expect("sphere");
        assert!(mesh.positions.len() > 2 * FINGERPRINT_BLOCK);
        edit(&mut mesh);
        Plan::try_new(desc, vec![mesh]).expect("plan")
    }

    /// The same hash computed the plain way: one block after another on one thread.
    fn sequential(plan: &Plan) -> String {
        const BASIS: u64 = 0xcbf2_9ce4_8422_2325;
        const PRIME: u64 = 0x0100_0000_01b3;
        let step = |h: u64, x: u64| (h ^ x).wrapping_mul(PRIME);
        let block_hashes = |words: Vec<Vec<u64>>| -> Vec<u64> {
            words
                .iter()
                .map(|b| b.iter().fold(BASIS, |h, &x| step(h, x)))
                .collect()
        };
        let vector_blocks = |v: &[glam::DVec3]| {
            block_hashes(
                v.chunks(FINGERPRINT_BLOCK)
                    .map(|c| {
                        c.iter()
                            .flat_map(|p| [p.x, p.y, p.z].map(f64::to_bits))
                            .collect()
                    })
                    .collect(),
            )
        };
        let mut scene = plan.scene.clone();
        for o in &mut scene.objects {
            o.location = None;
        }
        let mut h = format!("{scene:?}")
            .bytes()
            .fold(BASIS, |h, b| step(h, u64::from(b)));
        let m = plan.mesh(0);
        h = step(step(h, m.positions.len() as u64), m.triangles.len() as u64);
        h = vector_blocks(&m.positions).into_iter().fold(h, step);
        let triangles = block_hashes(
            m.triangles
                .chunks(FINGERPRINT_BLOCK)
                .map(|c| c.iter().flatten().map(|&v| u64::from(v)).collect())
                .collect(),
        );
        h = triangles.into_iter().fold(h, step);
        for extra in [&m.colors, &m.normals] {
            h = match extra {
                Some(v) => vector_blocks(v).into_iter().fold(h, step),
                None => step(h, u64::from(b'-')),
            };
        }
        format!("{h:016x}")
    }

    #[test]
    fn a_rewritten_manifest_keeps_every_number_bit_for_bit() {
        // Each batch of an export reads the manifest back and writes it again: a float that
        // did not parse to the value written would drift by an ulp with the batch count.
        let mut m = Manifest::new(&plan(|_| {}), Vec::new());
        let times = relexport::scene::TimeSpec::new(0.0, 22.3, 61);
        m.frames = (0..times.frames)
            .map(|k| FrameEntry {
                index: k,
                observer_time: times.observer_time(k),
                file: frame_file_name(k),
                vertices: 1,
                triangles: 1,
                subdivision: Subdivision {
                    added_vertices: 0,
                    coarsened: 1.0,
                },
                unconverged: 0,
                textures: Vec::new(),
            })
            .collect();
        let mut x = 0x9e37_79b9_7f4a_7c15u64;
        for (i, f) in m.frames.iter_mut().enumerate().skip(30) {
            // Pseudo-random doubles of every magnitude, the hard cases for a fast parser.
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            f.observer_time = f64::from_bits(x >> 2) * if i % 2 == 0 { 1.0 } else { 1e-300 };
        }
        let text = serde_json::to_string_pretty(&m).expect("manifest serialises");
        let back = parse_own(Path::new("sequence.json"), text.as_bytes()).expect("own manifest");
        for (a, b) in m.frames.iter().zip(&back.frames) {
            assert_eq!(
                a.observer_time.to_bits(),
                b.observer_time.to_bits(),
                "frame {}: {} read back as {}",
                a.index,
                a.observer_time,
                b.observer_time
            );
        }
    }

    #[test]
    fn fingerprint_is_the_sequential_block_hash_with_any_thread_count() {
        let p = plan(|_| {});
        let expected = sequential(&p);
        for threads in [1, 2, 3] {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .expect("pool");
            assert_eq!(
                pool.install(|| fingerprint(&p)),
                expected,
                "{threads} thread(s)"
            );
        }
    }

    #[test]
    fn fingerprint_sees_one_bit_of_one_vertex_and_the_order_of_triangles() {
        let base = fingerprint(&plan(|_| {}));
        let last = |m: &mut Mesh| {
            let p = m.positions.last_mut().expect("vertex");
            p.x = f64::from_bits(p.x.to_bits() ^ 1);
        };
        let swapped = |m: &mut Mesh| {
            std::sync::Arc::make_mut(&mut m.triangles).swap(0, FINGERPRINT_BLOCK + 1)
        };
        assert_ne!(fingerprint(&plan(last)), base);
        assert_ne!(fingerprint(&plan(swapped)), base);
        assert_eq!(fingerprint(&plan(|_| {})), base);
    }
}
