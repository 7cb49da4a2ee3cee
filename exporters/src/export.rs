//! Loading a scene with its meshes, and writing a frame sequence.

use crate::manifest::{self, FrameEntry, Manifest};
use crate::{gltf_writer, mesh_import, ExportError};
use relexport::mesh::Mesh;
use relexport::scene::{self, MeshSource};
use relexport::Plan;
use std::collections::HashMap;
use std::path::{Path, PathBuf};

/// Faces meeting at more than this angle (degrees) are shaded flat; see
/// [`relexport::mesh::Mesh::with_crease_normals`].
pub const CREASE_DEG: f64 = 45.0;

/// A scene read from disk, meshes loaded and validated, ready to export.
#[derive(Debug)]
pub struct LoadedScene {
    /// The scene file.
    pub path: PathBuf,
    /// The plan.
    pub plan: Plan,
    /// Things fixed on the way in (degenerate triangles dropped, fans), one line each.
    pub warnings: Vec<String>,
}

/// Reads and validates a scene file and every mesh it names.
///
/// # Errors
/// The first problem found, naming the file, line, object or mesh path.
pub fn load_scene(path: &Path) -> Result<LoadedScene, ExportError> {
    let text = std::fs::read_to_string(path).map_err(|e| ExportError::io(path, e))?;
    let desc = scene::parse(&text, &path.display().to_string())?;
    let dir = path.parent().unwrap_or(Path::new("."));
    let mut warnings = Vec::new();
    let mut cache: HashMap<PathBuf, Mesh> = HashMap::new();
    let mut meshes = Vec::with_capacity(desc.objects.len());
    for obj in &desc.objects {
        let (mut mesh, source) = match &obj.mesh {
            MeshSource::Builtin { shape, segments } => (
                shape.mesh(*segments).map_err(|e| ExportError::Mesh {
                    object: obj.name.clone(),
                    path: PathBuf::from(format!("builtin:{}", shape.name())),
                    message: e.to_string(),
                })?,
                PathBuf::from(format!("builtin:{}", shape.name())),
            ),
            MeshSource::File(rel) => {
                let p = dir.join(rel);
                let mesh = match cache.get(&p) {
                    Some(m) => m.clone(),
                    None => {
                        let (m, report) =
                            mesh_import::load(&p).map_err(|message| ExportError::Mesh {
                                object: obj.name.clone(),
                                path: p.clone(),
                                message,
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
                        cache.insert(p.clone(), m.clone());
                        m
                    }
                };
                (mesh, p)
            }
        };
        let report = mesh.validate().map_err(|e| ExportError::Mesh {
            object: obj.name.clone(),
            path: source.clone(),
            message: e.to_string(),
        })?;
        if report.dropped_degenerate > 0 {
            warnings.push(format!(
                "object \"{}\": dropped {} degenerate triangle(s) of {}",
                obj.name,
                report.dropped_degenerate,
                source.display()
            ));
        }
        // Flat faces where surfaces meet at more than 45°, smooth elsewhere (for shading).
        meshes.push(mesh.with_crease_normals(CREASE_DEG));
    }
    Ok(LoadedScene {
        path: path.to_path_buf(),
        plan: Plan::new(desc, meshes),
        warnings,
    })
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

/// Writes `bytes` to `path` through a temporary file in the same folder and a rename, so that
/// `path` is either absent, the old file, or complete.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), ExportError> {
    let mut tmp = path.as_os_str().to_owned();
    tmp.push(".tmp");
    let tmp = PathBuf::from(tmp);
    std::fs::write(&tmp, bytes).map_err(|e| ExportError::io(&tmp, e))?;
    std::fs::rename(&tmp, path).map_err(|e| ExportError::io(path, e))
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
}

/// What `export` writes per frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    /// Binary glTF, `frame_NNNNN.glb`.
    Gltf,
    /// POV-Ray scenes, `frame_NNNNN.pov`, plus `sequence.pov` and `sequence.ini`.
    Pov,
}

/// Exports frames `range` (inclusive) of `scene` into `out`, calling `on_frame` after each.
/// Frames are computed in parallel on the current rayon pool and each is written atomically;
/// the manifest is written last.
///
/// # Errors
/// I/O errors (with the path) and non-finite results (with frame, object and vertex).
pub fn export(
    scene: &LoadedScene,
    out: &Path,
    range: (u32, u32),
    format: Format,
    on_frame: &(dyn Fn() + Sync),
) -> Result<ExportSummary, ExportError> {
    use rayon::prelude::*;
    std::fs::create_dir_all(out).map_err(|e| ExportError::io(out, e))?;
    let plan = &scene.plan;
    if format == Format::Pov {
        write_atomic(
            &out.join("sequence.pov"),
            crate::pov_writer::sequence_pov().as_bytes(),
        )?;
        write_atomic(
            &out.join("sequence.ini"),
            crate::pov_writer::sequence_ini(plan, range.0, range.1).as_bytes(),
        )?;
    }
    let entries: Vec<FrameEntry> = (range.0..=range.1)
        .into_par_iter()
        .map_init(relexport::Frame::default, |frame, k| {
            plan.frame_into(k, frame);
            let (bytes, file) = match format {
                Format::Gltf => (
                    gltf_writer::frame_glb(plan, frame)?,
                    manifest::frame_file_name(k),
                ),
                Format::Pov => (
                    crate::pov_writer::frame_pov(plan, frame)?.into_bytes(),
                    manifest::frame_file_name(k).replace(".glb", ".pov"),
                ),
            };
            write_atomic(&out.join(&file), &bytes)?;
            on_frame();
            Ok(FrameEntry {
                index: k,
                observer_time: frame.observer_time,
                file,
                vertices: frame.vertex_count(),
                triangles: frame.triangle_count(plan),
                subdivision: manifest::Subdivision {
                    added_vertices: frame.subdivision.added_vertices,
                    coarsened: frame.subdivision.coarsened,
                },
            })
        })
        .collect::<Result<_, ExportError>>()?;
    let written = entries.len();
    let coarsened = entries
        .iter()
        .filter(|e| e.subdivision.coarsened > 1.0)
        .fold((0, 1.0f64), |(n, m), e| {
            (n + 1, m.max(e.subdivision.coarsened))
        });
    let mut m = Manifest::new(plan, entries);
    let mpath = out.join(manifest::FILE_NAME);
    let merged = match std::fs::read(&mpath) {
        Ok(bytes) => match serde_json::from_slice::<Manifest>(&bytes) {
            Ok(prev) => m.merge_previous(&prev),
            Err(_) => false,
        },
        Err(_) => false,
    };
    let mut text = serde_json::to_string_pretty(&m).expect("manifest serialises");
    text.push('\n');
    write_atomic(&mpath, text.as_bytes())?;
    Ok(ExportSummary {
        manifest: m,
        written,
        merged,
        coarsened,
    })
}
