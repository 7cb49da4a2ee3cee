//! One frame as a binary glTF 2.0 (.glb).
//!
//! Layout: one node per object (named as the object, identity transform, positions already in the
//! observer frame; extras carry β and γ), a camera node `observer` oriented by look/up, one
//! `KHR_materials_unlit` material whose colour comes from COLOR_0, and per vertex
//!
//! | attribute     | type        | content |
//! |---------------|-------------|---------|
//! | `POSITION`    | f32 VEC3    | apparent position, exact min/max |
//! | `COLOR_0`     | f32 VEC3    | display colour, linear, in [0, 1] |
//! | `_RGB_HDR`    | f32 VEC3    | unclamped linear sRGB |
//! | `_RELATIVITY` | f32 VEC3    | (D = ν_obs/ν_emit, clock reading at emission, light travel time) |
//!
//! Every custom attribute is float VEC3: Blender's importer crashes, depending on Python's hash
//! seed, when one primitive's custom attributes differ in type. The output is deterministic: the
//! same frame gives the same bytes.

use crate::ExportError;
use gltf_json as json;
use json::validation::{Checked::Valid, USize64};
use relexport::frame::camera_rotation;
use relexport::{Frame, Plan};
use serde_json::value::RawValue;
use std::collections::BTreeMap;

/// The generator string written into every file.
pub const GENERATOR: &str = concat!("relexport ", env!("CARGO_PKG_VERSION"));

/// Near clipping distance of the exported camera, in scene length units.
pub const CAMERA_ZNEAR: f32 = 0.01;

struct Builder {
    root: json::Root,
    bin: Vec<u8>,
}

impl Builder {
    fn view(
        &mut self,
        bytes: &[u8],
        target: json::buffer::Target,
    ) -> json::Index<json::buffer::View> {
        debug_assert_eq!(self.bin.len() % 4, 0);
        let offset = self.bin.len();
        self.bin.extend_from_slice(bytes);
        self.root.push(json::buffer::View {
            buffer: json::Index::new(0),
            byte_length: USize64::from(bytes.len()),
            byte_offset: Some(USize64::from(offset)),
            byte_stride: None,
            name: None,
            target: Some(Valid(target)),
            extensions: None,
            extras: None,
        })
    }

    fn accessor(
        &mut self,
        data: &[u8],
        count: usize,
        component: json::accessor::ComponentType,
        type_: json::accessor::Type,
        target: json::buffer::Target,
        bounds: Option<([f32; 3], [f32; 3])>,
    ) -> json::Index<json::Accessor> {
        let view = self.view(data, target);
        self.root.push(json::Accessor {
            buffer_view: Some(view),
            byte_offset: None,
            count: USize64::from(count),
            component_type: Valid(json::accessor::GenericComponentType(component)),
            extensions: None,
            extras: None,
            type_: Valid(type_),
            min: bounds.map(|b| json::Value::from(b.0.to_vec())),
            max: bounds.map(|b| json::Value::from(b.1.to_vec())),
            name: None,
            normalized: false,
            sparse: None,
        })
    }

    fn vec3(&mut self, values: &[[f32; 3]], bounds: bool) -> json::Index<json::Accessor> {
        let b = bounds.then(|| {
            let mut lo = [f32::INFINITY; 3];
            let mut hi = [f32::NEG_INFINITY; 3];
            for v in values {
                for k in 0..3 {
                    lo[k] = lo[k].min(v[k]);
                    hi[k] = hi[k].max(v[k]);
                }
            }
            (lo, hi)
        });
        let bytes: Vec<u8> = values
            .iter()
            .flatten()
            .flat_map(|x| x.to_le_bytes())
            .collect();
        self.accessor(
            &bytes,
            values.len(),
            json::accessor::ComponentType::F32,
            json::accessor::Type::Vec3,
            json::buffer::Target::ArrayBuffer,
            b,
        )
    }
}

fn raw(value: serde_json::Value) -> Option<Box<RawValue>> {
    RawValue::from_string(value.to_string()).ok()
}

fn to_f32(
    frame: u32,
    object: &str,
    what: &'static str,
    v: &[f64],
) -> Result<Vec<f32>, ExportError> {
    v.iter()
        .enumerate()
        .map(|(i, &x)| {
            let y = x as f32;
            if y.is_finite() {
                Ok(y)
            } else {
                Err(ExportError::NonFinite {
                    frame,
                    object: object.to_string(),
                    vertex: i / 3,
                    what,
                    value: x,
                })
            }
        })
        .collect()
}

fn vec3_f32(
    frame: u32,
    object: &str,
    what: &'static str,
    v: impl Iterator<Item = [f64; 3]>,
) -> Result<Vec<[f32; 3]>, ExportError> {
    let flat: Vec<f64> = v.flatten().collect();
    let f = to_f32(frame, object, what, &flat)?;
    Ok(f.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect())
}

/// Encodes a computed frame as .glb bytes.
///
/// # Errors
/// [`ExportError::NonFinite`] when a value would not be finite in f32 (nothing is written).
pub fn frame_glb(plan: &Plan, frame: &Frame) -> Result<Vec<u8>, ExportError> {
    let mut b = Builder {
        root: json::Root {
            asset: json::Asset {
                generator: Some(GENERATOR.to_string()),
                ..Default::default()
            },
            extensions_used: vec!["KHR_materials_unlit".to_string()],
            ..Default::default()
        },
        bin: Vec::new(),
    };
    let material = b.root.push(json::Material {
        name: Some("relexport unlit vertex colour".to_string()),
        pbr_metallic_roughness: json::material::PbrMetallicRoughness {
            base_color_factor: json::material::PbrBaseColorFactor([1.0, 1.0, 1.0, 1.0]),
            metallic_factor: json::material::StrengthFactor(0.0),
            roughness_factor: json::material::StrengthFactor(1.0),
            ..Default::default()
        },
        double_sided: true,
        extensions: Some(json::extensions::material::Material {
            unlit: Some(json::extensions::material::Unlit {}),
            ..Default::default()
        }),
        ..Default::default()
    });
    let mut nodes = Vec::new();
    for (obj, data) in plan.objects.iter().zip(&frame.objects) {
        let name = obj.name.as_str();
        let k = frame.index;
        let pos = vec3_f32(
            k,
            name,
            "position",
            data.positions.iter().map(|p| p.to_array()),
        )?;
        let col = vec3_f32(k, name, "COLOR_0", data.color.iter().map(|p| p.to_array()))?;
        let hdr = vec3_f32(
            k,
            name,
            "_RGB_HDR",
            data.rgb_hdr.iter().map(|p| p.to_array()),
        )?;
        let rel = vec3_f32(
            k,
            name,
            "_RELATIVITY",
            (0..data.positions.len()).map(|i| [data.doppler[i], data.clock[i], data.light_time[i]]),
        )?;
        let mut attributes = BTreeMap::new();
        attributes.insert(Valid(json::mesh::Semantic::Positions), b.vec3(&pos, true));
        attributes.insert(Valid(json::mesh::Semantic::Colors(0)), b.vec3(&col, false));
        attributes.insert(
            Valid(json::mesh::Semantic::Extras("RGB_HDR".to_string())),
            b.vec3(&hdr, false),
        );
        attributes.insert(
            Valid(json::mesh::Semantic::Extras("RELATIVITY".to_string())),
            b.vec3(&rel, false),
        );
        let triangles = data.triangles(obj);
        let idx: Vec<u8> = triangles
            .iter()
            .flatten()
            .flat_map(|i| i.to_le_bytes())
            .collect();
        let indices = b.accessor(
            &idx,
            triangles.len() * 3,
            json::accessor::ComponentType::U32,
            json::accessor::Type::Scalar,
            json::buffer::Target::ElementArrayBuffer,
            None,
        );
        let mesh = b.root.push(json::Mesh {
            name: Some(obj.name.clone()),
            primitives: vec![json::mesh::Primitive {
                attributes,
                indices: Some(indices),
                material: Some(material),
                mode: Valid(json::mesh::Mode::Triangles),
                extensions: None,
                extras: None,
                targets: None,
            }],
            extensions: None,
            extras: None,
            weights: None,
        });
        nodes.push(b.root.push(json::Node {
            name: Some(obj.name.clone()),
            mesh: Some(mesh),
            extras: raw(serde_json::json!({
                "beta": obj.beta.vector().to_array(),
                "gamma": obj.gamma,
            })),
            ..Default::default()
        }));
    }
    let o = &plan.scene.observer;
    let camera = b.root.push(json::Camera {
        name: Some("observer".to_string()),
        orthographic: None,
        perspective: Some(json::camera::Perspective {
            aspect_ratio: Some(o.resolution[0] as f32 / o.resolution[1] as f32),
            yfov: o.fov_deg.to_radians() as f32,
            zfar: None,
            znear: CAMERA_ZNEAR,
            extensions: None,
            extras: None,
        }),
        type_: Valid(json::camera::Type::Perspective),
        extensions: None,
        extras: None,
    });
    let q = camera_rotation(o.look, o.up);
    nodes.push(b.root.push(json::Node {
        name: Some("observer".to_string()),
        camera: Some(camera),
        rotation: Some(json::scene::UnitQuaternion([
            q.x as f32, q.y as f32, q.z as f32, q.w as f32,
        ])),
        extras: raw(serde_json::json!({
            "beta": o.beta.vector().to_array(),
            "gamma": o.beta.lorentz_factor(),
            "observer_time": frame.observer_time,
        })),
        ..Default::default()
    }));
    let scene = b.root.push(json::Scene {
        name: Some(plan.scene.name.clone()),
        nodes,
        extensions: None,
        extras: raw(serde_json::json!({
            "frame": frame.index,
            "observer_time": frame.observer_time,
        })),
    });
    b.root.scene = Some(scene);
    b.root.push(json::Buffer {
        byte_length: USize64::from(b.bin.len()),
        name: None,
        uri: None,
        extensions: None,
        extras: None,
    });
    let json_bytes = json::serialize::to_vec(&b.root).expect("glTF JSON serialises");
    let glb = gltf::binary::Glb {
        header: gltf::binary::Header {
            magic: *b"glTF",
            version: 2,
            length: 0,
        },
        json: std::borrow::Cow::Owned(json_bytes),
        bin: Some(std::borrow::Cow::Owned(b.bin)),
    };
    Ok(glb.to_vec().expect("glb encodes"))
}
