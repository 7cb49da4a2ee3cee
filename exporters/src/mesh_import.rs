//! Mesh files: Wavefront OBJ (with MTL diffuse colours and vertex colours) and glTF 2.0
//! (.gltf with external or embedded buffers, .glb). Each becomes one [`Mesh`] in the object's
//! rest frame; glTF node transforms are applied.
//!
//! OBJ polygons with more than three corners are triangulated with a constrained Delaunay
//! triangulation in their own plane ([`relexport::mesh::triangulate_polygon`]), so non-convex
//! faces are right; a polygon that intersects itself falls back to a fan and is counted.

use glam::{DMat4, DVec3};
use relexport::mesh::{triangulate_polygon, Mesh};
use std::path::Path;

/// What an import had to change or could not represent.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct ImportReport {
    /// Self-intersecting or degenerate polygons triangulated as fans.
    pub fan_polygons: usize,
    /// glTF primitives skipped because they are not triangles (points, lines).
    pub skipped_primitives: usize,
}

/// Loads a mesh file (.obj, .gltf or .glb, by extension). Errors are plain messages; the caller
/// adds the object and path.
pub fn load(path: &Path) -> Result<(Mesh, ImportReport), String> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .unwrap_or("")
        .to_ascii_lowercase();
    let bytes = std::fs::read(path).map_err(|e| format!("cannot read file: {e}"))?;
    match ext.as_str() {
        "obj" => load_obj(&bytes, path),
        "gltf" | "glb" => load_gltf(&bytes, path),
        _ => Err("unsupported mesh file type (use .obj, .gltf or .glb)".to_string()),
    }
}

fn load_obj(bytes: &[u8], path: &Path) -> Result<(Mesh, ImportReport), String> {
    let dir = path.parent().unwrap_or(Path::new(".")).to_path_buf();
    let options = tobj::LoadOptions {
        triangulate: false,
        single_index: false,
        ..Default::default()
    };
    let mut reader = std::io::BufReader::new(bytes);
    let (models, materials) = tobj::load_obj_buf(&mut reader, &options, |mtl| {
        let p = dir.join(mtl);
        let f = std::fs::File::open(&p).map_err(|_| tobj::LoadError::OpenFileFailed)?;
        tobj::load_mtl_buf(&mut std::io::BufReader::new(f))
    })
    .map_err(|e| format!("not a valid OBJ file: {e}"))?;
    let materials = materials.unwrap_or_default();
    let mut mesh = Mesh::default();
    let mut report = ImportReport::default();
    let mut any_color = false;
    let mut colors: Vec<Option<DVec3>> = Vec::new();
    for model in &models {
        let m = &model.mesh;
        let offset = mesh.positions.len() as u32;
        let positions: Vec<DVec3> = m
            .positions
            .chunks_exact(3)
            .map(|p| DVec3::new(p[0] as f64, p[1] as f64, p[2] as f64))
            .collect();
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
        for (i, _) in positions.iter().enumerate() {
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
            let face = &m.indices[start..start + arity];
            start += arity;
            if arity == 3 {
                mesh.triangles
                    .push([face[0] + offset, face[1] + offset, face[2] + offset]);
                continue;
            }
            let corners: Vec<DVec3> = face.iter().map(|&i| positions[i as usize]).collect();
            match triangulate_polygon(&corners) {
                Some(tris) => mesh
                    .triangles
                    .extend(tris.iter().map(|t| t.map(|k| face[k] + offset))),
                None => {
                    report.fan_polygons += 1;
                    for k in 1..arity.saturating_sub(1) {
                        mesh.triangles.push([
                            face[0] + offset,
                            face[k] + offset,
                            face[k + 1] + offset,
                        ]);
                    }
                }
            }
        }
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

fn load_gltf(bytes: &[u8], path: &Path) -> Result<(Mesh, ImportReport), String> {
    let gltf = gltf::Gltf::from_slice(bytes).map_err(|e| format!("not a valid glTF file: {e}"))?;
    let dir = path.parent().unwrap_or(Path::new("."));
    let mut buffers: Vec<Vec<u8>> = Vec::new();
    for buffer in gltf.buffers() {
        let data = match buffer.source() {
            gltf::buffer::Source::Bin => gltf
                .blob
                .clone()
                .ok_or("glb refers to a binary chunk it does not have")?,
            gltf::buffer::Source::Uri(uri) => {
                if let Some(rest) = uri.strip_prefix("data:") {
                    let (_, b64) = rest
                        .split_once(";base64,")
                        .ok_or("buffer data URI is not base64")?;
                    decode_base64(b64).ok_or("buffer data URI is not valid base64")?
                } else {
                    let p = dir.join(uri);
                    std::fs::read(&p).map_err(|e| format!("buffer {}: {e}", p.display()))?
                }
            }
        };
        if data.len() < buffer.length() {
            return Err(format!(
                "buffer {} has {} bytes, the file says {}",
                buffer.index(),
                data.len(),
                buffer.length()
            ));
        }
        buffers.push(data);
    }
    let mut mesh = Mesh::default();
    let mut report = ImportReport::default();
    let mut colors: Vec<DVec3> = Vec::new();
    let mut any_color = false;
    let roots: Vec<gltf::Node> = match gltf.default_scene().or_else(|| gltf.scenes().next()) {
        Some(s) => s.nodes().collect(),
        None => gltf.nodes().collect(),
    };
    let mut stack: Vec<(gltf::Node, DMat4)> =
        roots.into_iter().map(|n| (n, DMat4::IDENTITY)).collect();
    let mut guard = 0usize;
    while let Some((node, parent)) = stack.pop() {
        guard += 1;
        if guard > 1_000_000 {
            return Err("node hierarchy too deep or cyclic".to_string());
        }
        let local = DMat4::from_cols_array_2d(&node.transform().matrix().map(|c| c.map(f64::from)));
        let world = parent * local;
        if let Some(m) = node.mesh() {
            for prim in m.primitives() {
                if prim.mode() != gltf::mesh::Mode::Triangles {
                    report.skipped_primitives += 1;
                    continue;
                }
                let reader = prim.reader(|b| buffers.get(b.index()).map(|v| v.as_slice()));
                let Some(pos) = reader.read_positions() else {
                    continue;
                };
                let offset = mesh.positions.len() as u32;
                let before = mesh.positions.len();
                mesh.positions.extend(pos.map(|p| {
                    world.transform_point3(DVec3::new(p[0] as f64, p[1] as f64, p[2] as f64))
                }));
                let n = mesh.positions.len() - before;
                let base = prim.material().pbr_metallic_roughness().base_color_factor();
                let base = DVec3::new(base[0] as f64, base[1] as f64, base[2] as f64);
                match reader.read_colors(0) {
                    Some(c) => {
                        any_color = true;
                        colors.extend(
                            c.into_rgb_f32()
                                .map(|c| DVec3::new(c[0] as f64, c[1] as f64, c[2] as f64) * base),
                        );
                    }
                    None => {
                        any_color |= prim.material().index().is_some();
                        colors.extend(std::iter::repeat_n(base, n));
                    }
                }
                let idx: Vec<u32> = match reader.read_indices() {
                    Some(i) => i.into_u32().collect(),
                    None => (0..n as u32).collect(),
                };
                let flip = world.determinant() < 0.0;
                for t in idx.chunks_exact(3) {
                    let t = [t[0] + offset, t[1] + offset, t[2] + offset];
                    mesh.triangles
                        .push(if flip { [t[0], t[2], t[1]] } else { t });
                }
            }
        }
        for child in node.children() {
            stack.push((child, world));
        }
    }
    if any_color {
        colors.resize(mesh.positions.len(), relexport::shading::DEFAULT_ALBEDO);
        mesh.colors = Some(colors);
    }
    Ok((mesh, report))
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
