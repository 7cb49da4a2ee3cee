//! Mesh files: Wavefront OBJ (with MTL diffuse colours and vertex colours, `vt` with `map_Kd`
//! and `map_Ke` textures) and glTF 2.0 (.gltf with external or embedded buffers, .glb;
//! `TEXCOORD_0` with the base colour and emissive textures). Each becomes one [`Mesh`] in the object's
//! rest frame; glTF node transforms are applied.
//!
//! OBJ polygons with more than three corners are triangulated with a constrained Delaunay
//! triangulation in their own plane ([`relexport::mesh::triangulate_polygon`]), so non-convex
//! faces are right; a polygon that intersects itself falls back to a fan and is counted.

use crate::files::read_regular;
use crate::ImportError;
use glam::{DMat4, DVec3};
use relexport::mesh::{triangulate_polygon, Mesh};
use std::path::Path;
use std::sync::Arc;

/// Largest mesh or buffer file read, bytes (2 GiB).
pub const MESH_FILE_LIMIT: u64 = 2 << 30;
/// Largest material (MTL) file read, bytes (64 MiB).
pub const MTL_FILE_LIMIT: u64 = 64 << 20;

/// What an import had to change or could not represent.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct ImportReport {
    /// Self-intersecting or degenerate polygons triangulated as fans.
    pub fan_polygons: usize,
    /// glTF primitives skipped because they are not triangles (points, lines).
    pub skipped_primitives: usize,
}

/// Loads a mesh file (.obj, .gltf or .glb, by extension).
///
/// # Errors
/// [`ImportError`]: the file, the line for an OBJ statement relexport cannot read, and what is
/// wrong.
pub fn load(path: &Path) -> Result<(Mesh, ImportReport), ImportError> {
    load_with(path, false)
}

/// [`load`], reading texture coordinates also when the file names no texture of its own
/// (`uvs`: a scene gives the object a texture).
///
/// # Errors
/// As [`load`].
pub fn load_with(path: &Path, uvs: bool) -> Result<(Mesh, ImportReport), ImportError> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .unwrap_or("")
        .to_ascii_lowercase();
    let at = |message: String| ImportError::new(path, message);
    let bytes = read_regular(path, MESH_FILE_LIMIT).map_err(at)?;
    match ext.as_str() {
        "obj" => {
            if let Some(line) = non_surface_line(&bytes) {
                return Err(ImportError {
                    path: path.to_path_buf(),
                    line: Some(line),
                    message: "polyline (l) and point (p) elements are not surfaces; relexport \
                              reads faces (f) only"
                        .to_string(),
                });
            }
            load_obj(&bytes, path, uvs).map_err(at)
        }
        "gltf" | "glb" => load_gltf(&bytes, path, uvs).map_err(at),
        _ => Err(at(
            "unsupported mesh file type (use .obj, .gltf or .glb)".to_string()
        )),
    }
}

/// The 1-based line of the first OBJ polyline (`l`) or point (`p`) statement, if any: tobj
/// reads them as faces, relexport refuses them.
fn non_surface_line(bytes: &[u8]) -> Option<usize> {
    bytes
        .split(|&b| b == b'\n')
        .position(|l| {
            let l = l.trim_ascii_start();
            l.starts_with(b"l ")
                || l.starts_with(b"p ")
                || l.starts_with(b"l\t")
                || l.starts_with(b"p\t")
        })
        .map(|i| i + 1)
}

fn load_obj(bytes: &[u8], path: &Path, want_uvs: bool) -> Result<(Mesh, ImportReport), String> {
    let dir = path.parent().unwrap_or(Path::new(".")).to_path_buf();
    let options = tobj::LoadOptions {
        triangulate: false,
        single_index: false,
        ..Default::default()
    };
    let mut reader = std::io::BufReader::new(bytes);
    let mtl_error = std::cell::RefCell::new(None);
    let (models, materials) = tobj::load_obj_buf(&mut reader, &options, |mtl| {
        let p = dir.join(mtl);
        if !p.exists() {
            // A missing material library leaves the faces without colours, as before.
            return Err(tobj::LoadError::OpenFileFailed);
        }
        let bytes = read_regular(&p, MTL_FILE_LIMIT).map_err(|e| {
            mtl_error
                .borrow_mut()
                .get_or_insert(format!("mtllib {}: {e}", p.display()));
            tobj::LoadError::OpenFileFailed
        })?;
        tobj::load_mtl_buf(&mut std::io::BufReader::new(bytes.as_slice()))
    })
    .map_err(|e| match mtl_error.borrow_mut().take() {
        Some(m) => m,
        None => format!("not a valid OBJ file: {e}"),
    })?;
    if let Some(m) = mtl_error.borrow_mut().take() {
        return Err(m);
    }
    let materials = materials.unwrap_or_default();
    // One diffuse texture (map_Kd) and one emissive texture (map_Ke) for the mesh, if its
    // materials give them.
    let one_texture = |key: &str, of: &dyn Fn(&tobj::Material) -> Option<&str>| {
        let mut found: Option<&str> = None;
        for model in &models {
            let Some(file) = model
                .mesh
                .material_id
                .and_then(|i| materials.get(i))
                .and_then(of)
            else {
                continue;
            };
            match found {
                Some(f) if f != file => {
                    return Err(format!(
                        "its materials use two textures {key} ({f} and {file}); relexport reads one per mesh"
                    ))
                }
                _ => found = Some(file),
            }
        }
        Ok(found)
    };
    let texture_file = one_texture("map_Kd", &|m| m.diffuse_texture.as_deref())?;
    let emission_file = one_texture("map_Ke", &|m| {
        m.unknown_param.get("map_Ke").map(|s| s.as_str())
    })?;
    let mut mesh = Mesh::default();
    let mut uvs: Vec<glam::DVec2> = Vec::new();
    let mut report = ImportReport::default();
    let mut any_color = false;
    let mut colors: Vec<Option<DVec3>> = Vec::new();
    for model in &models {
        let m = &model.mesh;
        let offset = mesh.positions.len() as u32;
        let mut positions: Vec<DVec3> = m
            .positions
            .chunks_exact(3)
            .map(|p| DVec3::new(p[0] as f64, p[1] as f64, p[2] as f64))
            .collect();
        // With a texture, one vertex per (position, texture coordinate) pair met in the faces.
        let mut indices = std::borrow::Cow::Borrowed(&m.indices);
        let mut source: Vec<usize> = (0..positions.len()).collect();
        if texture_file.is_some() || emission_file.is_some() || want_uvs {
            if m.texcoord_indices.len() != m.indices.len() {
                return Err(format!(
                    "object {}: faces without texture coordinates (vt), but the mesh has a texture",
                    model.name
                ));
            }
            // The pairs numbered in order of position, then of texture coordinate: a mesh whose
            // every position has one texture coordinate keeps its vertex order.
            let mut pairs: std::collections::BTreeMap<(u32, u32), u32> = m
                .indices
                .iter()
                .zip(&m.texcoord_indices)
                .map(|(&v, &t)| ((v, t), 0))
                .collect();
            let mut split = Vec::with_capacity(pairs.len());
            source.clear();
            for (next, ((v, t), id)) in pairs.iter_mut().enumerate() {
                *id = next as u32;
                source.push(*v as usize);
                let uv = m
                    .texcoords
                    .get(2 * *t as usize..2 * *t as usize + 2)
                    .map_or(glam::DVec2::ZERO, |c| {
                        // OBJ's v runs up the image, glTF's down.
                        glam::DVec2::new(f64::from(c[0]), 1.0 - f64::from(c[1]))
                    });
                split.push(uv);
            }
            let remapped: Vec<u32> = m
                .indices
                .iter()
                .zip(&m.texcoord_indices)
                .map(|(&v, &t)| pairs[&(v, t)])
                .collect();
            positions = source.iter().map(|&v| positions[v]).collect();
            uvs.extend(split);
            indices = std::borrow::Cow::Owned(remapped);
        }
        let indices: &[u32] = &indices;
        let material_color = m
            .material_id
            .and_then(|i| materials.get(i))
            .and_then(|mat| mat.diffuse)
            .map(|d| DVec3::new(d[0] as f64, d[1] as f64, d[2] as f64));
        let vertex_colors: Option<Vec<DVec3>> =
            (m.vertex_color.len() == m.positions.len() && !m.vertex_color.is_empty()).then(|| {
                m.vertex_color
                    .chunks_exact(3)
                    .map(|c| DVec3::new(c[0] as f64, c[1] as f64, c[2] as f64))
                    .collect()
            });
        for &i in &source {
            let c = vertex_colors.as_ref().map(|v| v[i]).or(material_color);
            any_color |= c.is_some();
            colors.push(c);
        }
        mesh.positions.extend_from_slice(&positions);
        let arities: Vec<usize> = if m.face_arities.is_empty() {
            vec![3; m.indices.len() / 3]
        } else {
            m.face_arities.iter().map(|&a| a as usize).collect()
        };
        let mut start = 0usize;
        for arity in arities {
            let face = &indices[start..start + arity];
            start += arity;
            let triangles = Arc::make_mut(&mut mesh.triangles);
            if arity == 3 {
                triangles.push([face[0] + offset, face[1] + offset, face[2] + offset]);
                continue;
            }
            let corners: Vec<DVec3> = face.iter().map(|&i| positions[i as usize]).collect();
            match triangulate_polygon(&corners) {
                Some(tris) => triangles.extend(tris.iter().map(|t| t.map(|k| face[k] + offset))),
                None => {
                    report.fan_polygons += 1;
                    for k in 1..arity.saturating_sub(1) {
                        triangles.push([face[0] + offset, face[k] + offset, face[k + 1] + offset]);
                    }
                }
            }
        }
    }
    if want_uvs || texture_file.is_some() || emission_file.is_some() {
        mesh.uvs = Some(std::mem::take(&mut uvs));
    }
    if let Some(file) = emission_file {
        let p = dir.join(file);
        let texture = crate::texture_import::load(&p).map_err(|e| format!("map_Ke {e}"))?;
        mesh.emission_texture = Some(std::sync::Arc::new(texture));
    }
    if let Some(file) = texture_file {
        let p = dir.join(file);
        let texture = crate::texture_import::load(&p).map_err(|e| format!("map_Kd {e}"))?;
        mesh.texture = Some(std::sync::Arc::new(texture));
    }
    if any_color {
        mesh.colors = Some(
            colors
                .into_iter()
                .map(|c| c.unwrap_or(relexport::shading::DEFAULT_ALBEDO))
                .collect(),
        );
    }
    Ok((mesh, report))
}

/// The JSON and binary chunks of a .glb, or the whole of a .gltf as JSON.
fn split_glb(bytes: &[u8]) -> Result<(&[u8], Option<&[u8]>), String> {
    if !bytes.starts_with(b"glTF") {
        return Ok((bytes, None));
    }
    let word = |at: usize| -> Option<usize> {
        let b = bytes.get(at..at + 4)?;
        Some(u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as usize)
    };
    let bad = |why: &str| format!("not a valid glTF file: {why}");
    if word(4) != Some(2) {
        return Err(bad("only binary glTF version 2 is supported"));
    }
    let total = word(8).ok_or_else(|| bad("truncated header"))?;
    if total > bytes.len() {
        return Err(bad(&format!(
            "the header says {total} bytes, the file has {}",
            bytes.len()
        )));
    }
    let mut at = 12;
    let (mut json, mut bin) = (None, None);
    while at + 8 <= total {
        let (len, kind) = (word(at).unwrap_or(0), word(at + 4).unwrap_or(0));
        let start = at + 8;
        let end = start
            .checked_add(len)
            .filter(|&e| e <= total)
            .ok_or_else(|| bad("a chunk runs past the end of the file"))?;
        match kind {
            0x4E4F_534A if json.is_none() => json = Some(&bytes[start..end]),
            0x004E_4942 if bin.is_none() => bin = Some(&bytes[start..end]),
            _ => {}
        }
        at = end.next_multiple_of(4);
    }
    Ok((json.ok_or_else(|| bad("no JSON chunk"))?, bin))
}

/// One accessor's elements, checked to lie inside its buffer.
struct Elements<'a> {
    data: &'a [u8],
    count: usize,
    stride: usize,
    component: ComponentType,
    normalized: bool,
}

use gltf_json::accessor::{ComponentType, GenericComponentType, Type};
use gltf_json::validation::Checked;

impl Elements<'_> {
    fn component_size(c: ComponentType) -> usize {
        match c {
            ComponentType::I8 | ComponentType::U8 => 1,
            ComponentType::I16 | ComponentType::U16 => 2,
            ComponentType::U32 | ComponentType::F32 => 4,
        }
    }

    /// Component `j` of element `i` as f64 (normalized integers mapped to [0, 1] or [−1, 1]).
    fn get(&self, i: usize, j: usize) -> f64 {
        let size = Self::component_size(self.component);
        let at = i * self.stride + j * size;
        let b = &self.data[at..at + size];
        let raw = match self.component {
            ComponentType::I8 => f64::from(b[0] as i8),
            ComponentType::U8 => f64::from(b[0]),
            ComponentType::I16 => f64::from(i16::from_le_bytes([b[0], b[1]])),
            ComponentType::U16 => f64::from(u16::from_le_bytes([b[0], b[1]])),
            ComponentType::U32 => f64::from(u32::from_le_bytes([b[0], b[1], b[2], b[3]])),
            ComponentType::F32 => f64::from(f32::from_le_bytes([b[0], b[1], b[2], b[3]])),
        };
        if !self.normalized {
            return raw;
        }
        match self.component {
            ComponentType::U8 => raw / 255.0,
            ComponentType::U16 => raw / 65535.0,
            ComponentType::I8 => (raw / 127.0).max(-1.0),
            ComponentType::I16 => (raw / 32767.0).max(-1.0),
            _ => raw,
        }
    }

    /// Element `i` as an integer index (unsigned integer accessors only).
    fn index(&self, i: usize) -> u32 {
        self.get(i, 0) as u32
    }
}

/// Checks accessor `index` (what it is for: `what`) against the document and the buffers:
/// component type and type among `allowed`, no sparse storage, buffer view and buffer exist,
/// the view lies inside its buffer, the stride holds an element, and every element lies inside
/// the view — with overflow-free arithmetic.
fn elements<'a>(
    root: &gltf_json::Root,
    buffers: &'a [Vec<u8>],
    index: usize,
    what: &str,
    allowed: &[(ComponentType, Type, bool)],
) -> Result<Elements<'a>, String> {
    let acc = root
        .accessors
        .get(index)
        .ok_or_else(|| format!("{what}: accessor {index} does not exist"))?;
    let here = |why: String| format!("{what} (accessor {index}): {why}");
    if acc.sparse.is_some() {
        return Err(here("sparse accessors are not supported".to_string()));
    }
    let (Checked::Valid(GenericComponentType(component)), Checked::Valid(ty)) =
        (&acc.component_type, &acc.type_)
    else {
        return Err(here("invalid componentType or type".to_string()));
    };
    let (component, ty) = (*component, *ty);
    if !allowed
        .iter()
        .any(|&(c, t, n)| c == component && t == ty && n == acc.normalized)
    {
        return Err(here(format!(
            "{ty:?} of {component:?}{} is not supported here (expected {})",
            if acc.normalized { ", normalized" } else { "" },
            allowed
                .iter()
                .map(|(c, t, n)| format!("{t:?} of {c:?}{}", if *n { ", normalized" } else { "" }))
                .collect::<Vec<_>>()
                .join(" or ")
        )));
    }
    let components = match ty {
        Type::Scalar => 1,
        Type::Vec2 => 2,
        Type::Vec3 => 3,
        Type::Vec4 => 4,
        Type::Mat2 => 4,
        Type::Mat3 => 9,
        Type::Mat4 => 16,
    };
    let elem = Elements::component_size(component) * components;
    let count = usize::try_from(acc.count.0).map_err(|_| here("count too large".to_string()))?;
    let empty = Elements {
        data: &[],
        count: 0,
        stride: elem,
        component,
        normalized: acc.normalized,
    };
    if count == 0 {
        return Ok(empty);
    }
    let vi = acc
        .buffer_view
        .ok_or_else(|| here("no bufferView".to_string()))?
        .value();
    let view = root
        .buffer_views
        .get(vi)
        .ok_or_else(|| here(format!("bufferView {vi} does not exist")))?;
    let bi = view.buffer.value();
    let buffer = buffers
        .get(bi)
        .ok_or_else(|| here(format!("buffer {bi} does not exist")))?;
    let as_usize = |v: u64| usize::try_from(v).unwrap_or(usize::MAX);
    let view_start = as_usize(view.byte_offset.map_or(0, |o| o.0));
    let view_len = as_usize(view.byte_length.0);
    view_start
        .checked_add(view_len)
        .filter(|&e| e <= buffer.len())
        .ok_or_else(|| {
            here(format!(
                "bufferView {vi} (bytes {view_start} + {view_len}) runs past the end of buffer \
                 {bi} ({} bytes)",
                buffer.len()
            ))
        })?;
    let stride = view.byte_stride.map_or(elem, |s| s.0);
    if stride < elem || stride > 252 {
        return Err(here(format!(
            "byteStride {stride} must be between the element size {elem} and 252"
        )));
    }
    let start = as_usize(acc.byte_offset.map_or(0, |o| o.0));
    let need = (count - 1)
        .checked_mul(stride)
        .and_then(|n| n.checked_add(elem))
        .and_then(|n| n.checked_add(start))
        .filter(|&n| n <= view_len)
        .ok_or_else(|| {
            here(format!(
                "{count} elements of {elem} bytes (stride {stride}, offset {start}) do not fit \
                 in bufferView {vi} ({view_len} bytes)"
            ))
        })?;
    Ok(Elements {
        data: &buffer[view_start + start..view_start + need],
        count,
        ..empty
    })
}

fn node_matrix(node: &gltf_json::Node) -> DMat4 {
    if let Some(m) = node.matrix {
        return DMat4::from_cols_array(&m.map(f64::from));
    }
    let t = node.translation.unwrap_or([0.0; 3]).map(f64::from);
    let r = node
        .rotation
        .map_or([0.0, 0.0, 0.0, 1.0], |q| q.0)
        .map(f64::from);
    let s = node.scale.unwrap_or([1.0; 3]).map(f64::from);
    DMat4::from_scale_rotation_translation(
        DVec3::from_array(s),
        glam::DQuat::from_array(r).normalize(),
        DVec3::from_array(t),
    )
}

fn load_gltf(bytes: &[u8], path: &Path, want_uvs: bool) -> Result<(Mesh, ImportReport), String> {
    use ComponentType::{F32, U16, U32, U8};
    let (json, blob) = split_glb(bytes)?;
    let root: gltf_json::Root =
        serde_json::from_slice(json).map_err(|e| format!("not a valid glTF file: {e}"))?;
    if let Some(ext) = root.extensions_required.first() {
        return Err(format!(
            "requires the glTF extension {ext}, which relexport cannot read"
        ));
    }
    let dir = path.parent().unwrap_or(Path::new("."));
    let mut buffers: Vec<Vec<u8>> = Vec::with_capacity(root.buffers.len());
    for (i, buffer) in root.buffers.iter().enumerate() {
        let data = match buffer.uri.as_deref() {
            None => blob
                .filter(|_| i == 0)
                .ok_or_else(|| format!("buffer {i} has no uri and the file no binary chunk"))?
                .to_vec(),
            Some(uri) => {
                if let Some(rest) = uri.strip_prefix("data:") {
                    let (_, b64) = rest
                        .split_once(";base64,")
                        .ok_or("buffer data URI is not base64")?;
                    decode_base64(b64).ok_or("buffer data URI is not valid base64")?
                } else {
                    let p = dir.join(uri);
                    read_regular(&p, MESH_FILE_LIMIT)
                        .map_err(|e| format!("buffer {}: {e}", p.display()))?
                }
            }
        };
        let declared = usize::try_from(buffer.byte_length.0).unwrap_or(usize::MAX);
        if data.len() < declared {
            return Err(format!(
                "buffer {i} has {} bytes, the file says {declared}",
                data.len()
            ));
        }
        buffers.push(data);
    }
    let mut mesh = Mesh::default();
    let mut report = ImportReport::default();
    let mut colors: Vec<DVec3> = Vec::new();
    let mut any_color = false;
    // The base colour texture (one per mesh), and every primitive's texture coordinates.
    let mut texture: Option<(usize, relexport::mesh::Texture)> = None;
    let mut uvs: Vec<glam::DVec2> = Vec::new();
    let mut emission: Option<(usize, relexport::mesh::Texture)> = None;
    let textured = want_uvs
        || root.materials.iter().any(|m| {
            m.pbr_metallic_roughness.base_color_texture.is_some() || m.emissive_texture.is_some()
        });
    let scene = root
        .scene
        .map(|s| s.value())
        .or((!root.scenes.is_empty()).then_some(0));
    let roots: Vec<usize> = match scene {
        Some(s) => root
            .scenes
            .get(s)
            .ok_or_else(|| format!("scene {s} does not exist"))?
            .nodes
            .iter()
            .map(|n| n.value())
            .collect(),
        None => (0..root.nodes.len()).collect(),
    };
    // Shape animation: the one mesh with morph targets (its node, its mesh index) and every
    // vertex's displacement per target (zero on the other meshes).
    let mut morph_node: Option<(usize, usize)> = None;
    let mut displacements: Vec<Vec<DVec3>> = Vec::new();
    let mut visited = vec![false; root.nodes.len()];
    let mut stack: Vec<(usize, DMat4)> = roots.into_iter().map(|n| (n, DMat4::IDENTITY)).collect();
    while let Some((ni, parent)) = stack.pop() {
        let node = root
            .nodes
            .get(ni)
            .ok_or_else(|| format!("node {ni} does not exist"))?;
        if std::mem::replace(&mut visited[ni], true) {
            return Err(format!(
                "node {ni} is reached twice (the node hierarchy must be a tree)"
            ));
        }
        let world = parent * node_matrix(node);
        if !world.is_finite() {
            return Err(format!("node {ni} has a non-finite transform"));
        }
        if let Some(mi) = node.mesh.map(|m| m.value()) {
            let m = root
                .meshes
                .get(mi)
                .ok_or_else(|| format!("node {ni}: mesh {mi} does not exist"))?;
            for (pi, prim) in m.primitives.iter().enumerate() {
                let what = format!("mesh {mi} primitive {pi}");
                if prim.mode != Checked::Valid(gltf_json::mesh::Mode::Triangles) {
                    report.skipped_primitives += 1;
                    continue;
                }
                let Some(pos) = prim
                    .attributes
                    .get(&Checked::Valid(gltf_json::mesh::Semantic::Positions))
                else {
                    continue;
                };
                let pos = elements(
                    &root,
                    &buffers,
                    pos.value(),
                    &format!("{what} POSITION"),
                    &[(F32, Type::Vec3, false)],
                )?;
                let offset = mesh.positions.len();
                let n = pos.count;
                mesh.positions.extend((0..n).map(|i| {
                    world.transform_point3(DVec3::new(pos.get(i, 0), pos.get(i, 1), pos.get(i, 2)))
                }));
                if let Some(targets) = prim.targets.as_ref().filter(|t| !t.is_empty()) {
                    match morph_node {
                        Some((node, mesh)) if (node, mesh) != (ni, mi) => {
                            return Err(format!(
                                "{what}: a second mesh with morph targets (node {ni}, after node \
                                 {node}); relexport reads one shape-animated mesh per file"
                            ))
                        }
                        Some(_) if targets.len() != displacements.len() => {
                            return Err(format!(
                                "{what}: {} morph targets, but the mesh's other primitives have {}",
                                targets.len(),
                                displacements.len()
                            ))
                        }
                        Some(_) => {}
                        None => {
                            morph_node = Some((ni, mi));
                            displacements = vec![vec![DVec3::ZERO; offset]; targets.len()];
                        }
                    }
                    for (ti, (target, d)) in targets.iter().zip(&mut displacements).enumerate() {
                        d.resize(offset, DVec3::ZERO);
                        let Some(acc) = target.positions else {
                            d.resize(offset + n, DVec3::ZERO);
                            continue;
                        };
                        let t = elements(
                            &root,
                            &buffers,
                            acc.value(),
                            &format!("{what} morph target {ti} POSITION"),
                            &[(F32, Type::Vec3, false)],
                        )?;
                        if t.count != n {
                            return Err(format!(
                                "{what}: morph target {ti} has {} displacements for {n} positions",
                                t.count
                            ));
                        }
                        d.extend((0..n).map(|i| {
                            world.transform_vector3(DVec3::new(
                                t.get(i, 0),
                                t.get(i, 1),
                                t.get(i, 2),
                            ))
                        }));
                    }
                }
                let base = prim
                    .material
                    .and_then(|m| root.materials.get(m.value()))
                    .map_or([1.0; 4], |m| m.pbr_metallic_roughness.base_color_factor.0);
                let base = DVec3::new(base[0].into(), base[1].into(), base[2].into());
                match prim
                    .attributes
                    .get(&Checked::Valid(gltf_json::mesh::Semantic::Colors(0)))
                {
                    Some(c) => {
                        let mut allowed = Vec::new();
                        for t in [Type::Vec3, Type::Vec4] {
                            allowed.extend([(F32, t, false), (U8, t, true), (U16, t, true)]);
                        }
                        let c = elements(
                            &root,
                            &buffers,
                            c.value(),
                            &format!("{what} COLOR_0"),
                            &allowed,
                        )?;
                        if c.count != n {
                            return Err(format!(
                                "{what}: COLOR_0 has {} elements for {n} positions",
                                c.count
                            ));
                        }
                        any_color = true;
                        colors.extend(
                            (0..n)
                                .map(|i| DVec3::new(c.get(i, 0), c.get(i, 1), c.get(i, 2)) * base),
                        );
                    }
                    None => {
                        any_color |= prim.material.is_some();
                        colors.extend(std::iter::repeat_n(base, n));
                    }
                }
                let material = prim.material.and_then(|m| root.materials.get(m.value()));
                if let Some(info) =
                    material.and_then(|m| m.pbr_metallic_roughness.base_color_texture.as_ref())
                {
                    let ti = info.index.value();
                    match &texture {
                        Some((t, _)) if *t != ti => {
                            return Err(format!(
                                "{what}: a second base colour texture ({ti}, after {t}); relexport reads one texture per mesh"
                            ))
                        }
                        Some(_) => {}
                        None => {
                            texture = Some((ti, gltf_texture(&root, &buffers, dir, ti)?));
                        }
                    }
                }
                if let Some((info, factor)) = material.and_then(|m| {
                    m.emissive_texture
                        .as_ref()
                        .map(|t| (t, m.emissive_factor.0))
                }) {
                    let ti = info.index.value();
                    match &emission {
                        Some((t, _)) if *t != ti => {
                            return Err(format!(
                                "{what}: a second emissive texture ({ti}, after {t}); relexport reads one per mesh"
                            ))
                        }
                        Some(_) => {}
                        None => {
                            // The texture times the material's emissive factor.
                            let t = gltf_texture(&root, &buffers, dir, ti)?;
                            let texels = t
                                .texels()
                                .iter()
                                .map(|c| [0, 1, 2].map(|k| c[k] * factor[k].max(0.0)))
                                .collect();
                            let t = relexport::mesh::Texture::new(t.width(), t.height(), texels)
                                .map_err(|e| format!("{what}: emissive texture: {e}"))?;
                            emission = Some((ti, t));
                        }
                    }
                }
                if textured {
                    let Some(tc) = prim
                        .attributes
                        .get(&Checked::Valid(gltf_json::mesh::Semantic::TexCoords(0)))
                    else {
                        return Err(format!("{what}: no TEXCOORD_0, but the mesh has a texture"));
                    };
                    let tc = elements(
                        &root,
                        &buffers,
                        tc.value(),
                        &format!("{what} TEXCOORD_0"),
                        &[
                            (F32, Type::Vec2, false),
                            (U8, Type::Vec2, true),
                            (U16, Type::Vec2, true),
                        ],
                    )?;
                    if tc.count != n {
                        return Err(format!(
                            "{what}: TEXCOORD_0 has {} elements for {n} positions",
                            tc.count
                        ));
                    }
                    uvs.extend((0..n).map(|i| glam::DVec2::new(tc.get(i, 0), tc.get(i, 1))));
                }
                let indices: Vec<u32> = match prim.indices {
                    Some(ix) => {
                        let ix = elements(
                            &root,
                            &buffers,
                            ix.value(),
                            &format!("{what} indices"),
                            &[
                                (U8, Type::Scalar, false),
                                (U16, Type::Scalar, false),
                                (U32, Type::Scalar, false),
                            ],
                        )?;
                        (0..ix.count).map(|i| ix.index(i)).collect()
                    }
                    None => (0..n as u32).collect(),
                };
                if !indices.len().is_multiple_of(3) {
                    return Err(format!(
                        "{what}: {} indices do not make whole triangles",
                        indices.len()
                    ));
                }
                if let Some(&bad) = indices.iter().find(|&&i| i as usize >= n) {
                    return Err(format!("{what}: index {bad} refers past its {n} positions"));
                }
                let flip = world.determinant() < 0.0;
                let offset = u32::try_from(offset).map_err(|_| "too many vertices".to_string())?;
                let triangles = Arc::make_mut(&mut mesh.triangles);
                for t in indices.chunks_exact(3) {
                    let t = [t[0] + offset, t[1] + offset, t[2] + offset];
                    triangles.push(if flip { [t[0], t[2], t[1]] } else { t });
                }
            }
        }
        for child in node.children.iter().flatten() {
            stack.push((child.value(), world));
        }
    }
    if any_color {
        colors.resize(mesh.positions.len(), relexport::shading::DEFAULT_ALBEDO);
        mesh.colors = Some(colors);
    }
    if let Some((node, mi)) = morph_node {
        for d in &mut displacements {
            d.resize(mesh.positions.len(), DVec3::ZERO);
        }
        let morph = morph_targets(&root, &buffers, node, mi, displacements)?;
        if morph.times.len() > 1 {
            mesh.morph = Some(Arc::new(morph));
        } else {
            // One set of weights: a fixed shape.
            mesh.positions = morph.displaced(&mesh.positions, &morph.weights[0]);
        }
    }
    if textured {
        mesh.uvs = Some(uvs);
    }
    mesh.texture = texture.map(|(_, t)| std::sync::Arc::new(t));
    mesh.emission_texture = emission.map(|(_, t)| std::sync::Arc::new(t));
    Ok((mesh, report))
}

/// The morph targets of mesh `mi` on node `node` with their weights: the keys of the one
/// `weights` animation channel on that node (`LINEAR`; times in seconds, read as the object's
/// proper time in scene time units), or else the node's (or the mesh's) fixed weights as one key.
fn morph_targets(
    root: &gltf_json::Root,
    buffers: &[Vec<u8>],
    node: usize,
    mi: usize,
    displacements: Vec<Vec<DVec3>>,
) -> Result<relexport::mesh::MorphTargets, String> {
    use gltf_json::animation::{Interpolation, Property};
    let targets = displacements.len();
    let channels: Vec<(usize, &gltf_json::animation::Animation, usize)> = root
        .animations
        .iter()
        .enumerate()
        .flat_map(|(ai, a)| a.channels.iter().map(move |c| (ai, a, c)))
        .filter(|(_, _, c)| {
            c.target.node.value() == node
                && c.target.path == Checked::Valid(Property::MorphTargetWeights)
        })
        .map(|(ai, a, c)| (ai, a, c.sampler.value()))
        .collect();
    let fixed = root.nodes[node]
        .weights
        .clone()
        .or_else(|| root.meshes[mi].weights.clone())
        .unwrap_or_default();
    let Some(&(ai, animation, si)) = channels.first() else {
        let mut w: Vec<f64> = fixed.iter().map(|&x| f64::from(x)).collect();
        w.resize(targets, 0.0);
        return Ok(relexport::mesh::MorphTargets {
            displacements,
            times: vec![0.0],
            weights: vec![w],
        });
    };
    if channels.len() > 1 {
        return Err(format!(
            "node {node}: {} animation channels drive its morph weights; relexport reads one",
            channels.len()
        ));
    }
    let what = format!("animation {ai} sampler {si}");
    let sampler = animation
        .samplers
        .get(si)
        .ok_or_else(|| format!("{what} does not exist"))?;
    match sampler.interpolation {
        Checked::Valid(Interpolation::Linear) => {}
        Checked::Valid(Interpolation::Step) => {
            return Err(format!(
                "{what}: STEP weights change the shape in no time, faster than any body can \
                 move; key the weights with LINEAR interpolation"
            ))
        }
        _ => {
            return Err(format!(
                "{what}: only LINEAR interpolation of morph weights is supported (re-export \
                 with linear keys)"
            ))
        }
    }
    let input = elements(
        root,
        buffers,
        sampler.input.value(),
        &format!("{what} input"),
        &[(ComponentType::F32, Type::Scalar, false)],
    )?;
    let mut allowed = vec![(ComponentType::F32, Type::Scalar, false)];
    for c in [
        ComponentType::I8,
        ComponentType::U8,
        ComponentType::I16,
        ComponentType::U16,
    ] {
        allowed.push((c, Type::Scalar, true));
    }
    let output = elements(
        root,
        buffers,
        sampler.output.value(),
        &format!("{what} output"),
        &allowed,
    )?;
    if output.count != input.count * targets || input.count == 0 {
        return Err(format!(
            "{what}: {} weights for {} keys of {targets} targets",
            output.count, input.count
        ));
    }
    let times: Vec<f64> = (0..input.count).map(|k| input.get(k, 0)).collect();
    if let Some(k) = (1..times.len())
        .find(|&k| times[k].partial_cmp(&times[k - 1]) != Some(std::cmp::Ordering::Greater))
    {
        return Err(format!(
            "{what}: key {k} at {} s is not after key {} at {} s",
            times[k],
            k - 1,
            times[k - 1]
        ));
    }
    let weights = (0..input.count)
        .map(|k| {
            (0..targets)
                .map(|i| output.get(k * targets + i, 0))
                .collect()
        })
        .collect();
    Ok(relexport::mesh::MorphTargets {
        displacements,
        times,
        weights,
    })
}

/// Texture `index`'s image: from a buffer view, a data: URI or a file beside the glTF file.
fn gltf_texture(
    root: &gltf_json::Root,
    buffers: &[Vec<u8>],
    dir: &Path,
    index: usize,
) -> Result<relexport::mesh::Texture, String> {
    let what = format!("texture {index}");
    let t = root
        .textures
        .get(index)
        .ok_or_else(|| format!("{what} does not exist"))?;
    let ii = t.source.value();
    let image = root
        .images
        .get(ii)
        .ok_or_else(|| format!("{what}: image {ii} does not exist"))?;
    let what = format!("{what} (image {ii})");
    let owned;
    let bytes: &[u8] = match (&image.buffer_view, &image.uri) {
        (Some(v), _) => {
            let view = root
                .buffer_views
                .get(v.value())
                .ok_or_else(|| format!("{what}: buffer view {} does not exist", v.value()))?;
            let data = buffers
                .get(view.buffer.value())
                .ok_or_else(|| format!("{what}: buffer {} does not exist", view.buffer.value()))?;
            let start = view.byte_offset.map_or(0, |o| o.0) as usize;
            let end = start.saturating_add(view.byte_length.0 as usize);
            data.get(start..end)
                .ok_or_else(|| format!("{what}: its buffer view runs past its buffer"))?
        }
        (None, Some(uri)) => {
            owned = if let Some(rest) = uri.strip_prefix("data:") {
                let (_, b64) = rest
                    .split_once(";base64,")
                    .ok_or_else(|| format!("{what}: data URI is not base64"))?;
                decode_base64(b64).ok_or_else(|| format!("{what}: data URI is not valid base64"))?
            } else {
                let p = dir.join(uri);
                read_regular(&p, crate::texture_import::TEXTURE_FILE_LIMIT)
                    .map_err(|e| format!("{what} {}: {e}", p.display()))?
            };
            &owned
        }
        (None, None) => return Err(format!("{what} has neither a buffer view nor a uri")),
    };
    crate::texture_import::decode(bytes).map_err(|e| format!("{what}: {e}"))
}

/// Standard base64 (RFC 4648) with optional padding; `None` on any invalid character.
fn decode_base64(s: &str) -> Option<Vec<u8>> {
    let mut out = Vec::with_capacity(s.len() * 3 / 4);
    let mut acc = 0u32;
    let mut bits = 0;
    for ch in s.bytes().filter(|c| !c.is_ascii_whitespace()) {
        let v = match ch {
            b'A'..=b'Z' => ch - b'A',
            b'a'..=b'z' => ch - b'a' + 26,
            b'0'..=b'9' => ch - b'0' + 52,
            b'+' => 62,
            b'/' => 63,
            b'=' => break,
            _ => return None,
        };
        acc = (acc << 6) | u32::from(v);
        bits += 6;
        if bits >= 8 {
            bits -= 8;
            out.push((acc >> bits) as u8);
        }
    }
    Some(out)
}

#[cfg(test)]
mod tests {
    use super::decode_base64;

    #[test]
    fn base64_round_trip_of_known_text() {
        assert_eq!(decode_base64("aGVsbG8gd29ybGQ=").unwrap(), b"hello world");
        assert!(decode_base64("a$b").is_none());
    }
}
