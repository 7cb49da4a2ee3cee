//! Writing a frame sequence: frames computed in parallel, each written atomically and listed in
//! the manifest as it completes; loading, job planning, bundles and the per-format writers in
//! their own modules.

mod bundle;
mod describe;
mod jobs;
mod load;
mod writer;

use bundle::Bundler;
pub use describe::{describe_plan, timings_table};
pub use jobs::{available_memory, parse_frame_range, shard_ranges, MemoryEstimate};
pub use load::{
    load_scene, mesh_file_name, morph_file_name, read_scene_text, texture_file_name, write_meshes,
    LoadedScene, SCENE_FILE_LIMIT,
};
use writer::FrameWriter;

use crate::files::{self, write_atomic};
use crate::gltf_writer::EncodedFrame;
use crate::manifest::{self, FrameEntry, Manifest};
use crate::{gltf_writer, ExportError};
use std::path::Path;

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
