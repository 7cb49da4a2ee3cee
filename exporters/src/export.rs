//! Loading a scene with its meshes, and writing a frame sequence.

use crate::files::{self, write_atomic, write_atomic_with};
use crate::gltf_writer::{EncodedFrame, StreamWriter};
use crate::manifest::{self, FrameEntry, Manifest};
use crate::{gltf_writer, mesh_import, texture_import, ExportError};
use relexport::mesh::Mesh;
use relexport::scene::{self, MeshSource};
use relexport::FrameOutputs;
use relexport::Plan;
use std::collections::HashMap;
use std::path::{Path, PathBuf};

/// A scene read from disk, meshes loaded and validated, ready to export.
#[derive(Debug)]
pub struct LoadedScene {
    /// The scene file.
    pub path: PathBuf,
    /// The plan.
    pub plan: Plan,
    /// Things fixed on the way in (degenerate triangles dropped, fans), one line each.
    pub warnings: Vec<String>,
    /// Time spent reading, parsing and validating the scene and building its meshes.
    pub load_time: std::time::Duration,
    /// Time spent planning (per object, once).
    pub plan_time: std::time::Duration,
}

/// Largest scene file read, bytes (16 MiB).
pub const SCENE_FILE_LIMIT: u64 = 16 << 20;

/// The text of a scene file: a regular file (never a pipe or device, which could block) of at
/// most [`SCENE_FILE_LIMIT`] bytes, in UTF-8.
///
/// # Errors
/// [`ExportError::File`] naming the file and what is wrong with it.
pub fn read_scene_text(path: &Path) -> Result<String, ExportError> {
    let file = |message: String| ExportError::File {
        path: path.to_path_buf(),
        message,
    };
    let bytes = files::read_regular(path, SCENE_FILE_LIMIT).map_err(file)?;
    String::from_utf8(bytes).map_err(|e| {
        file(format!(
            "not UTF-8 text (byte {})",
            e.utf8_error().valid_up_to()
        ))
    })
}

/// Reads and validates a scene file and every mesh it names.
///
/// # Errors
/// The first problem found, naming the file, line, object or mesh path.
pub fn load_scene(path: &Path) -> Result<LoadedScene, ExportError> {
    let started = std::time::Instant::now();
    let text = read_scene_text(path)?;
    let desc = scene::parse(&text, &path.display().to_string())?;
    let mut warnings = Vec::new();
    let (meshes, sources) = load_meshes(&desc, path, &mut warnings)?;
    let loaded = std::time::Instant::now();
    // Validation, crease normals (faces meeting at more than 45° flat, smooth elsewhere) and the
    // motion checks happen in the core; here they only gain the mesh's file.
    let plan = Plan::try_new(desc, meshes).map_err(|e| match e.object() {
        Some((i, name)) => ExportError::Mesh {
            object: name.to_string(),
            path: sources[i].clone(),
            message: e.detail(),
        },
        None => ExportError::Usage(e.to_string()),
    })?;
    for ((spec, report), source) in plan
        .scene
        .objects
        .iter()
        .zip(plan.mesh_reports())
        .zip(&sources)
    {
        if report.dropped_degenerate > 0 {
            warnings.push(format!(
                "object {}: dropped {} degenerate triangle(s) of {}",
                relexport::scene::quoted(&spec.name),
                report.dropped_degenerate,
                source.display()
            ));
        }
    }
    Ok(LoadedScene {
        path: path.to_path_buf(),
        plan,
        warnings,
        load_time: loaded - started,
        plan_time: loaded.elapsed(),
    })
}

/// Every object's mesh as its scene gives it (a builtin built, a file read; a file used twice is
/// read once), before validation, scale and rotation, with where each came from. Warnings about
/// the files go to `warnings`.
fn load_meshes(
    desc: &scene::SceneDescription,
    scene_path: &Path,
    warnings: &mut Vec<String>,
) -> Result<(Vec<Mesh>, Vec<PathBuf>), ExportError> {
    let dir = scene_path.parent().unwrap_or(Path::new("."));
    let mut cache: HashMap<(PathBuf, bool), Mesh> = HashMap::new();
    let mut textures: HashMap<PathBuf, std::sync::Arc<relexport::mesh::Texture>> = HashMap::new();
    let mut meshes = Vec::with_capacity(desc.objects.len());
    let mut sources = Vec::with_capacity(desc.objects.len());
    for obj in &desc.objects {
        let (mesh, source) = match &obj.mesh {
            MeshSource::Builtin { shape, segments } => (
                if obj.texture.is_some() {
                    shape.textured_mesh(*segments)
                } else {
                    shape.mesh(*segments)
                }
                .map_err(|e| ExportError::Mesh {
                    object: obj.name.clone(),
                    path: PathBuf::from(format!("builtin:{}", shape.name())),
                    message: e.to_string(),
                })?,
                PathBuf::from(format!("builtin:{}", shape.name())),
            ),
            MeshSource::File(rel) => {
                let p = dir.join(rel);
                let key = (p.clone(), obj.texture.is_some());
                let mesh = match cache.get(&key) {
                    Some(m) => m.clone(),
                    None => {
                        let (m, report) = mesh_import::load_with(&p, key.1).map_err(|message| {
                            ExportError::Mesh {
                                object: obj.name.clone(),
                                path: p.clone(),
                                message,
                            }
                        })?;
                        if report.fan_polygons > 0 {
                            warnings.push(format!(
                                "{}: {} self-intersecting polygon(s) triangulated as fans",
                                p.display(),
                                report.fan_polygons
                            ));
                        }
                        if report.skipped_primitives > 0 {
                            warnings.push(format!(
                                "{}: {} non-triangle primitive(s) skipped",
                                p.display(),
                                report.skipped_primitives
                            ));
                        }
                        cache.insert(key, m.clone());
                        m
                    }
                };
                (mesh, p)
            }
        };
        let mut mesh = mesh;
        if let Some(rel) = &obj.texture {
            let p = dir.join(rel);
            let texture = match textures.get(&p) {
                Some(t) => std::sync::Arc::clone(t),
                None => {
                    let t = std::sync::Arc::new(texture_import::load(&p).map_err(|message| {
                        ExportError::Mesh {
                            object: obj.name.clone(),
                            path: p.clone(),
                            message: format!("texture: {message}"),
                        }
                    })?);
                    textures.insert(p.clone(), t.clone());
                    t
                }
            };
            if mesh.uvs.is_none() {
                return Err(ExportError::Mesh {
                    object: obj.name.clone(),
                    path: source,
                    message: format!(
                        "the scene gives it the texture {} but the mesh has no texture coordinates (OBJ vt, glTF TEXCOORD_0)",
                        p.display()
                    ),
                });
            }
            mesh.texture = Some(texture);
        }
        meshes.push(mesh);
        sources.push(source);
    }
    Ok((meshes, sources))
}

/// The file [`write_meshes`] writes for object `index`.
pub fn mesh_file_name(index: usize) -> String {
    format!("object_{index:03}.obj")
}

/// Writes every object's mesh of the scene at `scene_path` into `out` as OBJ
/// ([`mesh_file_name`]): the mesh as the scene gives it (builtins built), before scale and
/// rotation, in relexport's axes, vertex colours as `v x y z r g b` where the mesh has them, and
/// its normals as `vn` where it carries its own. Returns each object's name and file.
///
/// # Errors
/// The scene's and the meshes' errors; I/O errors with the path.
pub fn write_meshes(scene_path: &Path, out: &Path) -> Result<Vec<(String, PathBuf)>, ExportError> {
    use std::fmt::Write as _;
    let text = read_scene_text(scene_path)?;
    let desc = scene::parse(&text, &scene_path.display().to_string())?;
    let (meshes, sources) = load_meshes(&desc, scene_path, &mut Vec::new())?;
    std::fs::create_dir_all(out).map_err(|e| ExportError::io(out, e))?;
    let mut written = Vec::with_capacity(meshes.len());
    for (i, ((obj, mesh), source)) in desc.objects.iter().zip(&meshes).zip(&sources).enumerate() {
        let mut t = String::new();
        let _ = writeln!(
            t,
            "# object {} of {}: {}, before scale and rotation, relexport axes (+Y up)",
            scene::quoted(&obj.name),
            scene_path.display(),
            source.display()
        );
        for (v, p) in mesh.positions.iter().enumerate() {
            let _ = write!(t, "v {} {} {}", p.x, p.y, p.z);
            if let Some(c) = &mesh.colors {
                let _ = write!(t, " {} {} {}", c[v].x, c[v].y, c[v].z);
            }
            t.push('\n');
        }
        for n in mesh.normals.iter().flatten() {
            let _ = writeln!(t, "vn {} {} {}", n.x, n.y, n.z);
        }
        // Texture coordinates one per vertex, OBJ's v running up the image.
        for uv in mesh.uvs.iter().flatten() {
            let _ = writeln!(t, "vt {} {}", uv.x, 1.0 - uv.y);
        }
        let uv = mesh.uvs.is_some();
        for f in mesh.triangles.iter() {
            let [a, b, c] = f.map(|v| v + 1);
            let _ = match (uv, mesh.normals.is_some()) {
                (true, true) => writeln!(t, "f {a}/{a}/{a} {b}/{b}/{b} {c}/{c}/{c}"),
                (true, false) => writeln!(t, "f {a}/{a} {b}/{b} {c}/{c}"),
                (false, true) => writeln!(t, "f {a}//{a} {b}//{b} {c}//{c}"),
                (false, false) => writeln!(t, "f {a} {b} {c}"),
            };
        }
        let path = out.join(mesh_file_name(i));
        write_atomic(&path, t.as_bytes())?;
        written.push((obj.name.clone(), path));
    }
    Ok(written)
}

/// Splits frames `0..frames` into `count` consecutive ranges (inclusive) of sizes that differ by
/// at most one, the larger first: what `relexport shards` prints, one shard per cluster task.
///
/// # Errors
/// [`ExportError::Usage`] when `count` is 0 or more than the frames.
pub fn shard_ranges(frames: u32, count: u32) -> Result<Vec<(u32, u32)>, ExportError> {
    if count == 0 || count > frames {
        return Err(ExportError::Usage(format!(
            "--count {count}: must be between 1 and the scene's {frames} frame(s)"
        )));
    }
    let (base, extra) = (frames / count, frames % count);
    let mut start = 0;
    Ok((0..count)
        .map(|i| {
            let len = base + u32::from(i < extra);
            let range = (start, start + len - 1);
            start += len;
            range
        })
        .collect())
}

/// Parses a frame range `A..B` (inclusive), `A..=B` or a single `K`, checked against `frames`.
///
/// # Errors
/// [`ExportError::Usage`] for malformed or out-of-range ranges.
pub fn parse_frame_range(text: &str, frames: u32) -> Result<(u32, u32), ExportError> {
    let bad = || {
        ExportError::Usage(format!(
            "--frames {text}: expected A..B (inclusive) or a single frame K, with 0 <= A <= B < {frames}"
        ))
    };
    let (a, b) = match text.split_once("..") {
        Some((a, b)) => (a, b.strip_prefix('=').unwrap_or(b)),
        None => (text, text),
    };
    let a: u32 = a.trim().parse().map_err(|_| bad())?;
    let b: u32 = b.trim().parse().map_err(|_| bad())?;
    if a > b || b >= frames {
        return Err(bad());
    }
    Ok((a, b))
}

/// What an export wrote.
#[derive(Debug, Clone)]
pub struct ExportSummary {
    /// The manifest as written.
    pub manifest: Manifest,
    /// Frames written by this run.
    pub written: usize,
    /// Whether an existing manifest's frames were kept.
    pub merged: bool,
    /// Frames whose subdivision tolerance had to be loosened to fit `max_triangles`, with the
    /// largest factor.
    pub coarsened: (usize, f64),
    /// Where the time of the frames went.
    pub timings: ExportTimings,
}

/// Time per stage of an export, summed over its frames (wall time of each worker: with several
/// workers the sum exceeds the elapsed time).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct ExportTimings {
    /// The core's stages.
    pub stages: relexport::frame::StageTimes,
    /// Conversion to the written buffers (f32, bounds, finiteness checks).
    pub encode: std::time::Duration,
    /// Writing the files (frames, bundle, manifest).
    pub write: std::time::Duration,
}

/// What `export` writes per frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    /// Binary glTF, `frame_NNNNN.glb`.
    Gltf,
    /// POV-Ray scenes, `frame_NNNNN.pov`, plus `sequence.pov` and `sequence.ini`.
    Pov,
}

/// Options of [`export`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ExportOptions {
    /// What is written per frame. Default value: [`Format::Gltf`].
    pub format: Format,
    /// Also write the frames into one animated file, `sequence.glb` (glTF only), split into
    /// `sequence_NNN.glb` files of at most [`ExportOptions::bundle_max_bytes`] each.
    /// Default value: false.
    pub bundle: bool,
    /// Largest binary chunk of one bundle file, in bytes (a frame larger than this gets a file
    /// of its own). Default value: 1 GiB, well below the 4 GiB a .glb can address and the 2 GiB
    /// some readers handle.
    pub bundle_max_bytes: usize,
    /// When the folder holds a sequence of another scene (or other settings, meshes or relexport
    /// version), discard it — its manifest and the frame and bundle files it lists — instead of
    /// refusing. Default value: false.
    pub replace: bool,
}

impl ExportOptions {
    /// The defaults.
    pub const DEFAULT: ExportOptions = ExportOptions {
        format: Format::Gltf,
        bundle: false,
        bundle_max_bytes: 1 << 30,
        replace: false,
    };
}

impl Default for ExportOptions {
    fn default() -> Self {
        ExportOptions::DEFAULT
    }
}

/// Collects bundle frames and writes a chunk when it is full. Chunks are first written under
/// temporary names and renamed when the chunk count is known.
struct Bundler<'a> {
    out: &'a Path,
    /// The frames of this export and of the whole scene (for the file names).
    range: (u32, u32),
    frames: u32,
    max_bytes: usize,
    current: gltf_writer::BundleWriter,
    written: Vec<(PathBuf, [u32; 2])>,
}

impl Bundler<'_> {
    fn push(&mut self, plan: &Plan, frame: EncodedFrame) -> Result<(), ExportError> {
        if self.current.range().is_some()
            && self.current.byte_size() + frame.byte_size() > self.max_bytes
        {
            self.flush(plan)?;
        }
        self.current.push(frame);
        Ok(())
    }

    fn flush(&mut self, plan: &Plan) -> Result<(), ExportError> {
        let Some((a, b)) = self.current.range() else {
            return Ok(());
        };
        let bundle = std::mem::take(&mut self.current);
        let path = self
            .out
            .join(files::bundle_part_name(self.range, self.written.len()));
        write_atomic_with(&path, |w| bundle.write(plan, w))?;
        self.written.push((path, [a, b]));
        Ok(())
    }

    fn finish(mut self, plan: &Plan) -> Result<Vec<manifest::BundleFile>, ExportError> {
        self.flush(plan)?;
        let n = self.written.len();
        let files: Vec<manifest::BundleFile> = self
            .written
            .into_iter()
            .enumerate()
            .map(|(i, (tmp, frames))| {
                let file = manifest::bundle_file_name(i, n, self.range, self.frames);
                let path = self.out.join(&file);
                std::fs::rename(&tmp, &path).map_err(|e| ExportError::io(&path, e))?;
                Ok(manifest::BundleFile { file, frames })
            })
            .collect::<Result<_, ExportError>>()?;
        Ok(files)
    }
}

/// How one worker writes its frames: one way per output format, each with its own buffers.
#[derive(Clone)]
enum FrameWriter {
    /// Frame files streamed from the frame ([`StreamWriter`]).
    Stream(StreamWriter),
    /// Frame files of a bundle export: converted frames, which the bundle keeps.
    Bundle {
        /// The buffers of the next frame.
        buffers: EncodedFrame,
        /// What every frame shares, converted once: a kept frame's buffers are replaced by it.
        shared: EncodedFrame,
    },
    /// POV-Ray scenes and their texture images.
    Pov,
}

impl FrameWriter {
    fn new(plan: &Plan, first: u32, options: ExportOptions) -> Result<FrameWriter, ExportError> {
        Ok(match (options.format, options.bundle) {
            (Format::Gltf, false) => FrameWriter::Stream(StreamWriter::new(plan, first)?),
            (Format::Gltf, true) => {
                let shared = EncodedFrame::shared_with_frames(plan, first)?;
                FrameWriter::Bundle {
                    buffers: shared.clone(),
                    shared,
                }
            }
            (Format::Pov, _) => FrameWriter::Pov,
        })
    }

    /// What the frames it writes must carry.
    fn outputs(&self) -> FrameOutputs {
        match self {
            FrameWriter::Stream(_) => FrameOutputs::FILE,
            FrameWriter::Bundle { .. } => FrameOutputs::DEFAULT,
            FrameWriter::Pov => FrameOutputs::IMAGE,
        }
    }

    /// Writes frame `frame` into `out`; returns the manifest's list of the files written (the
    /// frame's file first) and, for a bundle, the converted frame. `encode` receives the time
    /// spent converting before the first byte is written.
    fn write(
        &mut self,
        plan: &Plan,
        frame: &relexport::Frame,
        out: &Path,
        encode: &mut std::time::Duration,
    ) -> Result<(WrittenFrame, Option<EncodedFrame>), ExportError> {
        let started = std::time::Instant::now();
        let k = frame.index;
        match self {
            FrameWriter::Stream(writer) => {
                let prepared = writer.prepare(plan, frame)?;
                *encode = started.elapsed();
                let file = manifest::frame_file_name(k);
                write_atomic_with(&out.join(&file), |w| prepared.write(w))?;
                Ok((WrittenFrame::file(file), None))
            }
            FrameWriter::Bundle { buffers, shared } => {
                gltf_writer::encode_into(plan, frame, buffers)?;
                *encode = started.elapsed();
                let file = manifest::frame_file_name(k);
                write_atomic_with(&out.join(&file), |w| buffers.write(plan, w))?;
                // The bundle keeps the frame's buffers; the worker starts new ones.
                Ok((
                    WrittenFrame::file(file),
                    Some(std::mem::replace(buffers, shared.clone())),
                ))
            }
            FrameWriter::Pov => {
                let file = manifest::frame_file_name(k).replace(".glb", ".pov");
                let pov = crate::pov_writer::frame_pov(plan, frame)?;
                *encode = started.elapsed();
                // The images first: a scene on disk finds what it reads.
                let textures = pov.write(out)?;
                write_atomic(&out.join(&file), pov.scene.as_bytes())?;
                Ok((WrittenFrame { file, textures }, None))
            }
        }
    }
}

/// The files one frame was written to.
struct WrittenFrame {
    /// The frame's file.
    file: String,
    /// The texture images it reads (POV-Ray), in object order.
    textures: Vec<String>,
}

impl WrittenFrame {
    fn file(file: String) -> WrittenFrame {
        WrittenFrame {
            file,
            textures: Vec::new(),
        }
    }
}

/// How often an export records its completed frames in the manifest.
const MANIFEST_INTERVAL: std::time::Duration = std::time::Duration::from_millis(250);

/// Exports frames `range` (inclusive) of `scene` into `out`, calling `on_frame` after each.
/// Frames are computed in parallel on the current rayon pool and each is written atomically;
/// the manifest lists them as they complete (see [`manifest::update`]: shards into one folder,
/// also concurrent ones, merge), the bundle files, when asked for, at the end. A folder holding
/// another scene's sequence, or a `sequence.json` that is not a relexport manifest, is refused
/// before any frame is written (with [`ExportOptions::replace`], another scene's sequence is
/// discarded instead). A failed export into a folder it created removes the folder when nothing
/// was written there.
///
/// # Errors
/// I/O errors (with the path) and non-finite results (with frame, object and vertex);
/// [`ExportError::Usage`] for a bundle in POV-Ray format.
pub fn export(
    scene: &LoadedScene,
    out: &Path,
    range: (u32, u32),
    options: ExportOptions,
    on_frame: &(dyn Fn() + Sync),
) -> Result<ExportSummary, ExportError> {
    if options.bundle && options.format != Format::Gltf {
        return Err(ExportError::Usage(
            "--bundle writes glTF; it cannot be combined with --format pov".to_string(),
        ));
    }
    // Refuse what cannot fit in memory before anything is written.
    MemoryEstimate::of(&scene.plan, rayon::current_num_threads()).check()?;
    let created = !out.exists();
    std::fs::create_dir_all(out).map_err(|e| ExportError::io(out, e))?;
    let result = export_into(scene, out, range, options, on_frame);
    if result.is_err() && created {
        // Leave no folder behind that holds nothing but the manifest lock.
        let lock = out.join(manifest::LOCK_FILE_NAME);
        let only_lock = std::fs::read_dir(out)
            .map(|d| d.flatten().all(|e| e.path() == lock))
            .unwrap_or(false);
        if only_lock {
            let _ = std::fs::remove_dir_all(out);
        }
    }
    result
}

fn export_into(
    scene: &LoadedScene,
    out: &Path,
    range: (u32, u32),
    options: ExportOptions,
    on_frame: &(dyn Fn() + Sync),
) -> Result<ExportSummary, ExportError> {
    use rayon::prelude::*;
    let plan = &scene.plan;
    files::remove_stale_temporaries(out);
    // A folder where a file of this export should go would fail midway: refuse it now.
    let ext = match options.format {
        Format::Gltf => "glb",
        Format::Pov => "pov",
    };
    let targets = (range.0..=range.1).map(|k| manifest::frame_file_name(k).replace("glb", ext));
    for name in targets.chain([manifest::FILE_NAME.to_string()]) {
        let path = out.join(&name);
        if path.is_dir() {
            return Err(ExportError::Folder {
                path,
                message: "is a folder where this export writes a file".to_string(),
            });
        }
    }
    // Refuse a folder of another scene (or a foreign sequence.json) before any frame is written.
    let header = Manifest::new(plan, Vec::new());
    let merged = manifest::update(out, &header, &[], None, options.replace)?.merged;
    if options.format == Format::Pov {
        write_atomic(
            &out.join("sequence.pov"),
            crate::pov_writer::sequence_pov().as_bytes(),
        )?;
        write_atomic(
            &out.join("sequence.ini"),
            crate::pov_writer::sequence_ini(plan, range.0, range.1).as_bytes(),
        )?;
    }
    let mut bundler = options.bundle.then(|| Bundler {
        out,
        range,
        frames: plan.scene.time.frames,
        max_bytes: options.bundle_max_bytes,
        current: gltf_writer::BundleWriter::new(),
        written: Vec::new(),
    });
    // Frames go in batches so that a bundle receives them in order without holding them all,
    // and so that the manifest lists finished frames as they come. Frame files need no order:
    // their batches grow to last about one manifest interval (up to eight frames per thread),
    // leaving the workers idle at a batch's end less often.
    let threads = rayon::current_num_threads() as u32;
    let mut batch = 2 * threads;
    let mut entries: Vec<FrameEntry> = Vec::with_capacity((range.1 - range.0 + 1) as usize);
    let mut timings = ExportTimings::default();
    let pool: std::sync::Mutex<Vec<(relexport::Frame, FrameWriter)>> =
        std::sync::Mutex::new(Vec::new());
    // What every frame shares, converted once for all workers.
    let writer = FrameWriter::new(plan, range.0, options)?;
    let mut start = range.0;
    let mut recorded = 0;
    let mut last_update = std::time::Instant::now();
    while start <= range.1 {
        let end = range.1.min(start.saturating_add(batch - 1));
        let batch_started = std::time::Instant::now();
        let done: Vec<(FrameEntry, Option<EncodedFrame>, ExportTimings)> = (start..=end)
            .into_par_iter()
            .map(|k| {
                // A frame and its converted buffers from the pool, reused frame after frame
                // (rayon's own per-split state would last one batch at most).
                let mut state = pool
                    .lock()
                    .map(|mut p| p.pop())
                    .ok()
                    .flatten()
                    .unwrap_or_else(|| (relexport::Frame::default(), writer.clone()));
                let result = (|| {
                    let (frame, writer) = (&mut state.0, &mut state.1);
                    let mut times = ExportTimings {
                        stages: plan.frame_with(k, frame, writer.outputs()),
                        ..Default::default()
                    };
                    let started = std::time::Instant::now();
                    let (written, encoded) = writer.write(plan, frame, out, &mut times.encode)?;
                    times.write = started.elapsed() - times.encode;
                    on_frame();
                    let entry = FrameEntry {
                        index: k,
                        observer_time: frame.observer_time,
                        file: written.file,
                        textures: written.textures,
                        vertices: frame.vertex_count(),
                        triangles: frame.triangle_count(plan),
                        subdivision: manifest::Subdivision {
                            added_vertices: frame.subdivision.added_vertices,
                            coarsened: frame.subdivision.coarsened,
                        },
                        unconverged: frame.unconverged,
                    };
                    Ok((entry, encoded, times))
                })();
                if let Ok(mut p) = pool.lock() {
                    p.push(state);
                }
                result
            })
            .collect::<Result<_, ExportError>>()?;
        for (entry, encoded, times) in done {
            if let (Some(bundler), Some(encoded)) = (bundler.as_mut(), encoded) {
                let started = std::time::Instant::now();
                bundler.push(plan, encoded)?;
                timings.write += started.elapsed();
            }
            timings.stages += times.stages;
            timings.encode += times.encode;
            timings.write += times.write;
            entries.push(entry);
        }
        if end == range.1 {
            break;
        }
        if !options.bundle {
            let per_frame = batch_started.elapsed().as_secs_f64() / f64::from(end - start + 1);
            let fit = (MANIFEST_INTERVAL.as_secs_f64() / per_frame.max(1e-6)) as u32;
            batch = fit.clamp(2 * threads, 8 * threads) / threads * threads;
        }
        // Record the frames done so far, at most four times a second: a killed export leaves
        // them listed.
        if last_update.elapsed() >= MANIFEST_INTERVAL {
            let started = std::time::Instant::now();
            manifest::update(out, &header, &entries[recorded..], None, false)?;
            recorded = entries.len();
            last_update = std::time::Instant::now();
            timings.write += started.elapsed();
        }
        start = end + 1;
    }
    let started = std::time::Instant::now();
    let bundle = match bundler {
        Some(b) => b.finish(plan)?,
        None => Vec::new(),
    };
    let written = entries.len();
    let coarsened = entries
        .iter()
        .filter(|e| e.subdivision.coarsened > 1.0)
        .fold((0, 1.0f64), |(n, m), e| {
            (n + 1, m.max(e.subdivision.coarsened))
        });
    let bundle = options.bundle.then_some((range, bundle.as_slice()));
    let m = manifest::update(out, &header, &entries[recorded..], bundle, false)?.manifest;
    timings.write += started.elapsed();
    Ok(ExportSummary {
        manifest: m,
        written,
        merged,
        coarsened,
        timings,
    })
}

/// The `export --timings` table: the stages' times (summed over frames, per frame and as a
/// share of the frames' total) under the whole command's elapsed time.
pub fn timings_table(
    loaded: &LoadedScene,
    summary: &ExportSummary,
    threads: usize,
    whole: std::time::Duration,
) -> String {
    use std::fmt::Write;
    let t = &summary.timings;
    let s = &t.stages;
    let frames = summary.written.max(1) as f64;
    let rows = [
        ("solve", s.solve),
        ("colour", s.colour),
        ("subdivision decisions", s.decisions),
        ("refinement", s.refinement),
        ("texture bake", s.bake),
        ("encode", t.encode),
        ("write", t.write),
    ];
    let sum: f64 = rows.iter().map(|(_, d)| d.as_secs_f64()).sum();
    let mut out = String::new();
    let _ = writeln!(
        out,
        "timings: whole command {:.3} s ({} frame(s), {threads} worker thread(s))",
        whole.as_secs_f64(),
        summary.written
    );
    let _ = writeln!(
        out,
        "  load scene and meshes   {:9.3} s",
        loaded.load_time.as_secs_f64()
    );
    let _ = writeln!(
        out,
        "  plan                    {:9.3} s",
        loaded.plan_time.as_secs_f64()
    );
    let _ = writeln!(
        out,
        "  per frame (worker time summed over frames; {:.3} s in all):",
        sum
    );
    for (name, d) in rows {
        let d = d.as_secs_f64();
        let _ = writeln!(
            out,
            "    {name:<22}{d:9.3} s {:9.2} ms/frame {:5.1} %",
            1e3 * d / frames,
            if sum > 0.0 { 100.0 * d / sum } else { 0.0 }
        );
    }
    out
}

fn on_off(b: bool) -> &'static str {
    if b {
        "on"
    } else {
        "off"
    }
}

/// What `relexport check` prints: the scene's settings and, per object, γ and the stages that
/// run.
pub fn describe_plan(loaded: &LoadedScene) -> String {
    use std::fmt::Write;
    let mut w = String::new();
    let s = &loaded.plan.scene;
    writeln!(w, "scene \"{}\" ({})", s.name, loaded.path.display()).unwrap();
    writeln!(
        w,
        "  c = {}   frames = {}   observer time {} .. {}   fps = {}",
        s.c, s.time.frames, s.time.start, s.time.end, s.time.fps
    )
    .unwrap();
    let e = &s.effects;
    writeln!(
        w,
        "  effects: contraction {}, light delay {}, doppler {}, searchlight {}, illumination aberration {}",
        on_off(e.contraction),
        on_off(e.light_delay),
        on_off(e.doppler),
        on_off(e.searchlight),
        on_off(e.illumination_aberration)
    ).unwrap();
    let o = &s.observer;
    let motion = match &o.motion {
        None => String::new(),
        Some(m) => {
            let kind = if matches!(m, relexport::kinematics::Motion::Accelerated(_)) {
                "accelerated"
            } else {
                "keyframed"
            };
            let speed = |k: u32| {
                loaded
                    .plan
                    .observation(s.time.observer_time(k))
                    .beta
                    .speed()
            };
            format!(
                "  ({kind}; position and β at world time 0; |β| {:.6} at the first frame, {:.6} at the last)",
                speed(0),
                speed(s.time.frames - 1)
            )
        }
    };
    writeln!(
        w,
        "  observer: position {:?}  β = {:?}  |β| = {}  γ = {:.6}{motion}",
        o.position.to_array(),
        o.beta.vector().to_array(),
        o.beta.speed(),
        o.beta.lorentz_factor()
    )
    .unwrap();
    writeln!(
        w,
        "  camera: look {:?}  up {:?}  fov {}°  {}×{}",
        o.look.to_array(),
        o.up.to_array(),
        o.fov_deg,
        o.resolution[0],
        o.resolution[1]
    )
    .unwrap();
    let a = &s.accuracy;
    if a.subdivide {
        writeln!(
            w,
            "  subdivision: tolerance {}, {} topology, max_depth {}, max_triangles {} per frame",
            match a.tolerance {
                relexport::scene::ToleranceSpec::Pixels(px) => format!("{px} px"),
                relexport::scene::ToleranceSpec::Arcmin(am) => format!("{am} arcmin"),
            },
            match a.topology {
                relexport::scene::Topology::Adaptive => "adaptive",
                relexport::scene::Topology::Fixed => "fixed",
            },
            a.max_depth,
            a.max_triangles
        )
        .unwrap();
    } else {
        writeln!(w, "  subdivision: off").unwrap();
    }
    writeln!(
        w,
        "  colour: {} model, exposure {}, shift_compress {}, {} light(s), ambient {}",
        match s.colour.model {
            relexport::scene::ColourModel::Spectral => "spectral",
            relexport::scene::ColourModel::Bands => "five-band",
        },
        s.colour.exposure,
        s.colour.shift_compress,
        s.lighting.lights.len(),
        s.lighting.ambient
    )
    .unwrap();
    writeln!(w, "  objects:").unwrap();
    for obj in &loaded.plan.objects {
        let st = obj.stages;
        let per_frame = if st.static_relative {
            "static relative to observer: geometry computed once, clock advanced per frame"
                .to_string()
        } else {
            let mut v = Vec::new();
            let motion = obj.motion();
            match motion {
                relexport::kinematics::Motion::Inertial(_) => {
                    if st.contraction {
                        v.push("contraction (once)");
                    }
                    v.push(if st.light_delay {
                        "light-cone solve (closed form)"
                    } else {
                        "simultaneous picture"
                    });
                }
                relexport::kinematics::Motion::Accelerated(_) => {
                    v.push("uniform proper acceleration (Born-rigid)");
                }
                relexport::kinematics::Motion::Keyframes(_) => v.push("keyframed path"),
            }
            if !motion.is_inertial() {
                v.push(if st.light_delay {
                    "light-cone solve (bracketed Newton per vertex)"
                } else {
                    "simultaneous picture (bracketed Newton per vertex)"
                });
            }
            v.push("boost to observer");
            v.push("Doppler factor");
            v.push("clock");
            v.push(if obj.colour().is_constant() {
                "colour (once)"
            } else {
                "colour from D"
            });
            if obj.has_patterns() {
                v.push("clock patterns");
            }
            if s.accuracy.subdivide {
                v.push("adaptive subdivision");
            }
            format!("per frame: {}", v.join(", "))
        };
        writeln!(
            w,
            "    {:<20} {:>7} vertices {:>7} triangles  |β| = {:<10.6} γ = {:<10.6} {}{}",
            format!("\"{}\"", obj.name),
            obj.vertex_count(),
            obj.triangle_count(),
            obj.beta.speed(),
            obj.gamma,
            per_frame,
            if obj.motion().is_inertial() {
                ""
            } else {
                " (β and γ at world time 0)"
            }
        )
        .unwrap();
        if let Some((texture, _, _)) = obj.texture() {
            writeln!(
                w,
                "      texture {} × {}{}: the observed texture baked per texel {}",
                texture.width(),
                texture.height(),
                obj.emission_texture()
                    .map_or(String::new(), |(t, _)| format!(
                        " with an emissive texture {} × {}",
                        t.width(),
                        t.height()
                    )),
                if obj.colour().is_constant() {
                    "once"
                } else {
                    "every frame"
                }
            )
            .unwrap();
        }
    }
    let workers = rayon::current_num_threads();
    let memory = MemoryEstimate::of(&loaded.plan, workers);
    writeln!(w, "  memory: {}", memory.describe()).unwrap();
    w
}

/// Peak memory of an export, from a linear model measured on this project's bench machine
/// (tests/bench/RESULTS.md, "Memory"): a fixed part (program, spectral tables), a part per
/// vertex of the scene's meshes (the plan: source meshes, rest-frame data, constant colours), and
/// a part per vertex for each worker thread (one frame in f64, converted as it is written).
/// Vertices added by subdivision come on top (at most what `accuracy.max_triangles` allows per frame).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MemoryEstimate {
    /// Vertices of the scene's meshes.
    pub vertices: usize,
    /// Worker threads.
    pub workers: usize,
    /// The estimated peak, bytes.
    pub bytes: u64,
    /// Memory the export may use: `RELEXPORT_MEMORY_BYTES`, else the smaller of the system's
    /// available memory and the cgroup's limit (as Slurm sets it), when known.
    pub available: Option<u64>,
}

impl MemoryEstimate {
    /// Fixed memory of an export, bytes.
    pub const FIXED_BYTES: u64 = 80 << 20;
    /// Bytes per vertex of the scene for the plan.
    pub const PLAN_BYTES_PER_VERTEX: u64 = 160;
    /// Bytes per vertex of the scene for each worker's frame.
    pub const FRAME_BYTES_PER_VERTEX: u64 = 80;

    /// Bytes per texel of a textured object's albedo texture, held by the plan.
    pub const PLAN_BYTES_PER_TEXEL: u64 = 12;
    /// Bytes per texel for each worker's bake: the observed texture (f32 RGB), its coverage
    /// flags and their copies while dilating, the 8-bit image and its PNG (counted from the
    /// buffers, not measured).
    pub const FRAME_BYTES_PER_TEXEL: u64 = 40;

    /// The estimate for `plan` exported with `workers` threads.
    pub fn of(plan: &Plan, workers: usize) -> MemoryEstimate {
        let vertices: usize = plan.objects.iter().map(|o| o.vertex_count()).sum();
        let texels: u64 = plan
            .objects
            .iter()
            .filter_map(|o| o.texture())
            .map(|(t, _, _)| u64::from(t.width()) * u64::from(t.height()))
            .sum();
        let texture_bytes = texels
            * (Self::PLAN_BYTES_PER_TEXEL + workers.max(1) as u64 * Self::FRAME_BYTES_PER_TEXEL);
        MemoryEstimate {
            vertices,
            workers,
            bytes: Self::peak(vertices as u64, workers as u64) + texture_bytes,
            available: available_memory(),
        }
    }

    fn peak(vertices: u64, workers: u64) -> u64 {
        Self::FIXED_BYTES
            + vertices
                * (Self::PLAN_BYTES_PER_VERTEX + workers.max(1) * Self::FRAME_BYTES_PER_VERTEX)
    }

    /// The largest scene (in vertices) that fits in `bytes` with `workers` threads.
    pub fn largest_scene(bytes: u64, workers: u64) -> u64 {
        bytes.saturating_sub(Self::FIXED_BYTES)
            / (Self::PLAN_BYTES_PER_VERTEX + workers.max(1) * Self::FRAME_BYTES_PER_VERTEX)
    }

    /// One line for `check`.
    pub fn describe(&self) -> String {
        let gb = |b: u64| b as f64 / 1e9;
        let mut line = format!(
            "about {:.2} GB peak for {} vertices with {} worker thread(s) (plus what subdivision adds)",
            gb(self.bytes),
            self.vertices,
            self.workers
        );
        if let Some(a) = self.available {
            line += &format!(
                "; {:.1} GB available, enough for about {:.1} M vertices",
                gb(a),
                Self::largest_scene(a, self.workers as u64) as f64 / 1e6
            );
        }
        line
    }

    /// Refuses, before any frame, an export whose estimate exceeds the memory available, with
    /// the number of worker threads that would fit, if any.
    ///
    /// # Errors
    /// [`ExportError::Usage`] naming the estimate, what is available and what to change.
    pub fn check(&self) -> Result<(), ExportError> {
        let Some(available) = self.available else {
            return Ok(());
        };
        if self.bytes <= available {
            return Ok(());
        }
        let fits = (1..self.workers as u64)
            .rev()
            .find(|&w| Self::peak(self.vertices as u64, w) <= available);
        let advice = match fits {
            Some(w) => format!("use --jobs {w} (each worker holds one frame)"),
            None => format!(
                "even one worker needs more; this machine fits about {:.1} M vertices: use a \
                 coarser mesh or a machine with more memory",
                Self::largest_scene(available, 1) as f64 / 1e6
            ),
        };
        Err(ExportError::Usage(format!(
            "this export needs about {:.2} GB ({} vertices, {} worker thread(s)) but {:.2} GB \
             is available (RELEXPORT_MEMORY_BYTES overrides): {advice}",
            self.bytes as f64 / 1e9,
            self.vertices,
            self.workers,
            available as f64 / 1e9
        )))
    }
}

/// What an export may use: `RELEXPORT_MEMORY_BYTES` when set, else the smaller of
/// `MemAvailable` (/proc/meminfo) and the cgroup v2 limit left (`memory.max − memory.current`).
pub fn available_memory() -> Option<u64> {
    if let Some(v) = std::env::var_os("RELEXPORT_MEMORY_BYTES") {
        return v.to_str().and_then(|s| s.trim().parse().ok());
    }
    let meminfo = std::fs::read_to_string("/proc/meminfo").ok().and_then(|t| {
        t.lines()
            .find_map(|l| l.strip_prefix("MemAvailable:"))
            .and_then(|v| v.trim().trim_end_matches("kB").trim().parse::<u64>().ok())
            .map(|kb| kb * 1024)
    });
    let read = |name: &str| {
        std::fs::read_to_string(Path::new("/sys/fs/cgroup").join(name))
            .ok()
            .and_then(|t| t.trim().parse::<u64>().ok())
    };
    let cgroup =
        read("memory.max").map(|max| max.saturating_sub(read("memory.current").unwrap_or(0)));
    match (meminfo, cgroup) {
        (Some(a), Some(b)) => Some(a.min(b)),
        (a, b) => a.or(b),
    }
}
