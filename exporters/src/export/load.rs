//! Loading: a scene file and its meshes read (regular files under size limits), validated and
//! planned; `relexport meshes`, every object's mesh written as OBJ.

use crate::files::{self, write_atomic};
use crate::{mesh_import, texture_import, ExportError};
use relexport::mesh::Mesh;
use relexport::scene::{self, MeshSource};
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
                let key = (
                    p.clone(),
                    obj.texture.is_some() || obj.emission_texture.is_some(),
                );
                let mesh = match cache.get(&key) {
                    Some(m) => m.clone(),
                    None => {
                        let (m, report) = mesh_import::load_with(&p, key.1).map_err(|error| {
                            ExportError::Import {
                                object: obj.name.clone(),
                                what: "mesh",
                                error,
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
        for (rel, emissive) in obj
            .texture
            .iter()
            .map(|t| (t, false))
            .chain(obj.emission_texture.iter().map(|t| (t, true)))
        {
            let p = dir.join(rel);
            let texture = match textures.get(&p) {
                Some(t) => std::sync::Arc::clone(t),
                None => {
                    let t = std::sync::Arc::new(texture_import::load(&p).map_err(|error| {
                        ExportError::Import {
                            object: obj.name.clone(),
                            what: "texture",
                            error,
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
            if emissive {
                mesh.emission_texture = Some(texture);
            } else {
                mesh.texture = Some(texture);
            }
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

/// The PNG beside object `index`'s OBJ holding its mesh's albedo texture (or, `emissive`, its
/// emissive texture), when it has one: the texels in 8-bit sRGB.
pub fn texture_file_name(index: usize, emissive: bool) -> String {
    if emissive {
        format!("object_{index:03}.emission.png")
    } else {
        format!("object_{index:03}.png")
    }
}

/// The JSON file beside object `index`'s OBJ holding its morph targets, when it has any:
/// `{"displacements": [[[x, y, z], ...] per target], "times": [...], "weights": [[...] per key]}`,
/// the displacements in the OBJ's vertex order and axes, the times in the object's proper time.
pub fn morph_file_name(index: usize) -> String {
    format!("object_{index:03}.morph.json")
}

/// Writes every object's mesh of the scene at `scene_path` into `out` as OBJ
/// ([`mesh_file_name`]): the mesh as the scene gives it (builtins built), before scale and
/// rotation, in relexport's axes, vertex colours as `v x y z r g b` where the mesh has them, and
/// its normals as `vn` where it carries its own; its textures beside it as PNG
/// ([`texture_file_name`]) and a shape-animated mesh's morph targets as JSON
/// ([`morph_file_name`]). Returns each object's name and file.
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
        // The mesh's own textures (from the mesh file or the scene) beside it, for `build`.
        for (texture, name) in [
            (&mesh.texture, texture_file_name(i, false)),
            (&mesh.emission_texture, texture_file_name(i, true)),
        ] {
            let path = out.join(name);
            match texture {
                Some(t) => write_atomic(&path, &crate::gltf_writer::texture_png(t))?,
                None if path.exists() => {
                    std::fs::remove_file(&path).map_err(|e| ExportError::io(&path, e))?
                }
                None => {}
            }
        }
        if let Some(morph) = &mesh.morph {
            let json = serde_json::json!({
                "displacements": morph.displacements.iter()
                    .map(|d| d.iter().map(|v| v.to_array()).collect::<Vec<_>>())
                    .collect::<Vec<_>>(),
                "times": morph.times,
                "weights": morph.weights,
            });
            write_atomic(&out.join(morph_file_name(i)), json.to_string().as_bytes())?;
        } else {
            // No morph file of an earlier scene's mesh left beside this one.
            let stale = out.join(morph_file_name(i));
            if stale.exists() {
                std::fs::remove_file(&stale).map_err(|e| ExportError::io(&stale, e))?;
            }
        }
        let path = out.join(mesh_file_name(i));
        write_atomic(&path, t.as_bytes())?;
        written.push((obj.name.clone(), path));
    }
    Ok(written)
}
