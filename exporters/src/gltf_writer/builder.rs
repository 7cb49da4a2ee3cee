//! The glTF document of a frame or bundle: buffer views, accessors with exact bounds, object and
//! camera nodes, unlit materials, STEP animation channels, and the .glb container.

use super::encoded::ObjectView;
use super::pieces::Piece;
use super::{CAMERA_ZNEAR, GENERATOR};
use gltf_json as json;
use json::validation::{Checked::Valid, USize64};
use relexport::Plan;
use serde_json::value::RawValue;
use std::collections::BTreeMap;

/// A double-sided `KHR_materials_unlit` material of white base colour, showing `texture` when
/// given (else the vertex colours).
pub(super) fn unlit_material(name: String, texture: Option<json::texture::Info>) -> json::Material {
    json::Material {
        name: Some(name),
        pbr_metallic_roughness: json::material::PbrMetallicRoughness {
            base_color_factor: json::material::PbrBaseColorFactor([1.0, 1.0, 1.0, 1.0]),
            base_color_texture: texture,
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
    }
}

/// The glTF JSON and the pieces of its binary chunk, in order; encoded by [`Builder::finish`].
pub(super) struct Builder<'a> {
    pub(super) root: json::Root,
    pub(super) pieces: Vec<Piece<'a>>,
    /// Bytes of the binary chunk so far.
    pub(super) len: usize,
    pub(super) material: json::Index<json::Material>,
}

impl<'a> Builder<'a> {
    pub(super) fn new() -> Builder<'a> {
        let mut root = json::Root {
            asset: json::Asset {
                generator: Some(GENERATOR.to_string()),
                ..Default::default()
            },
            extensions_used: vec!["KHR_materials_unlit".to_string()],
            ..Default::default()
        };
        let material = root.push(unlit_material(
            "relexport unlit vertex colour".to_string(),
            None,
        ));
        Builder {
            root,
            pieces: Vec::new(),
            len: 0,
            material,
        }
    }

    pub(super) fn view(
        &mut self,
        piece: Piece<'a>,
        target: Option<json::buffer::Target>,
    ) -> json::Index<json::buffer::View> {
        let offset = self.len;
        let length = piece.byte_len();
        self.len += length;
        self.pieces.push(piece);
        self.root.push(json::buffer::View {
            buffer: json::Index::new(0),
            byte_length: USize64::from(length),
            byte_offset: Some(USize64::from(offset)),
            byte_stride: None,
            name: None,
            target: target.map(Valid),
            extensions: None,
            extras: None,
        })
    }

    #[allow(clippy::too_many_arguments)]
    pub(super) fn accessor(
        &mut self,
        data: Piece<'a>,
        count: usize,
        component: json::accessor::ComponentType,
        type_: json::accessor::Type,
        target: Option<json::buffer::Target>,
        bounds: Option<(Vec<f32>, Vec<f32>)>,
    ) -> json::Index<json::Accessor> {
        let view = self.view(data, target);
        let (min, max) = match bounds {
            Some((lo, hi)) => (Some(json::Value::from(lo)), Some(json::Value::from(hi))),
            None => (None, None),
        };
        self.root.push(json::Accessor {
            buffer_view: Some(view),
            byte_offset: None,
            count: USize64::from(count),
            component_type: Valid(json::accessor::GenericComponentType(component)),
            extensions: None,
            extras: None,
            type_: Valid(type_),
            min,
            max,
            name: None,
            normalized: false,
            sparse: None,
        })
    }

    /// A VEC3 float vertex attribute of `count` vertices.
    pub(super) fn vec3(
        &mut self,
        values: Piece<'a>,
        count: usize,
        bounds: Option<([f32; 3], [f32; 3])>,
    ) -> json::Index<json::Accessor> {
        debug_assert_eq!(values.byte_len(), 12 * count, "three f32 per vertex");
        let b = bounds.map(|(lo, hi)| (lo.to_vec(), hi.to_vec()));
        self.accessor(
            values,
            count,
            json::accessor::ComponentType::F32,
            json::accessor::Type::Vec3,
            Some(json::buffer::Target::ArrayBuffer),
            b,
        )
    }

    /// Animation data: a SCALAR time input (with its required min/max) or VEC3 output.
    pub(super) fn animation_data(
        &mut self,
        times: &'a [f32],
        values: &'a [f32],
        kind: json::accessor::Type,
    ) -> [json::Index<json::Accessor>; 2] {
        let lo = times.iter().copied().fold(f32::INFINITY, f32::min);
        let hi = times.iter().copied().fold(f32::NEG_INFINITY, f32::max);
        let input = self.accessor(
            Piece::F32(times),
            times.len(),
            json::accessor::ComponentType::F32,
            json::accessor::Type::Scalar,
            None,
            Some((vec![lo], vec![hi])),
        );
        let output = self.accessor(
            Piece::F32(values),
            times.len(),
            json::accessor::ComponentType::F32,
            kind,
            None,
            None,
        );
        [input, output]
    }

    /// A step-interpolated channel of `node`'s `path` with keys `times` and `values`.
    pub(super) fn step_channel(
        &mut self,
        node: json::Index<json::Node>,
        path: json::animation::Property,
        (times, values, kind): (&'a [f32], &'a [f32], json::accessor::Type),
        samplers: &mut Vec<json::animation::Sampler>,
        channels: &mut Vec<json::animation::Channel>,
    ) {
        let [input, output] = self.animation_data(times, values, kind);
        let sampler = json::Index::new(samplers.len() as u32);
        samplers.push(json::animation::Sampler {
            input,
            output,
            interpolation: Valid(json::animation::Interpolation::Step),
            extensions: None,
            extras: None,
        });
        channels.push(json::animation::Channel {
            sampler,
            target: json::animation::Target {
                node,
                path: Valid(path),
                extensions: None,
                extras: None,
            },
            extensions: None,
            extras: None,
        });
    }

    /// One object's mesh and node.
    pub(super) fn object_node(
        &mut self,
        obj: ObjectView<'a>,
        name: String,
    ) -> json::Index<json::Node> {
        let n = obj.count;
        let mut attributes = BTreeMap::new();
        attributes.insert(
            Valid(json::mesh::Semantic::Positions),
            self.vec3(obj.position, n, Some(obj.position_bounds)),
        );
        let mut material = self.material;
        match obj.texture {
            Some((uv, png)) => {
                // The baked texture replaces COLOR_0, which a viewer would multiply it by.
                let uv = self.accessor(
                    Piece::F32(uv.as_flattened()),
                    n,
                    json::accessor::ComponentType::F32,
                    json::accessor::Type::Vec2,
                    Some(json::buffer::Target::ArrayBuffer),
                    None,
                );
                attributes.insert(Valid(json::mesh::Semantic::TexCoords(0)), uv);
                material = self.textured_material(png, &name);
            }
            None => {
                attributes.insert(
                    Valid(json::mesh::Semantic::Colors(0)),
                    self.vec3(obj.color, n, None),
                );
            }
        }
        attributes.insert(
            Valid(json::mesh::Semantic::Extras("RGB_HDR".to_string())),
            self.vec3(obj.rgb_hdr, n, None),
        );
        attributes.insert(
            Valid(json::mesh::Semantic::Extras("RELATIVITY".to_string())),
            self.vec3(obj.relativity, n, None),
        );
        let indices = self.accessor(
            Piece::U32(obj.indices.as_flattened()),
            3 * obj.indices.len(),
            json::accessor::ComponentType::U32,
            json::accessor::Type::Scalar,
            Some(json::buffer::Target::ElementArrayBuffer),
            None,
        );
        let mesh = self.root.push(json::Mesh {
            name: Some(name.clone()),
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
        self.root.push(json::Node {
            name: Some(name),
            mesh: Some(mesh),
            extras: raw(serde_json::json!({
                "object": obj.name,
                "beta": obj.beta,
                "gamma": obj.gamma,
            })),
            ..Default::default()
        })
    }

    /// An unlit material showing the PNG image `png` (a baked texture) through TEXCOORD_0,
    /// sampled bilinearly and clamped to its edges.
    pub(super) fn textured_material(
        &mut self,
        png: &'a [u8],
        name: &str,
    ) -> json::Index<json::Material> {
        let view = self.view(Piece::Bytes(png), None);
        let image = self.root.push(json::Image {
            buffer_view: Some(view),
            mime_type: Some(json::image::MimeType("image/png".to_string())),
            name: Some(format!("{name} observed")),
            uri: None,
            extensions: None,
            extras: None,
        });
        let sampler = self.root.push(json::texture::Sampler {
            mag_filter: Some(Valid(json::texture::MagFilter::Linear)),
            min_filter: Some(Valid(json::texture::MinFilter::Linear)),
            name: None,
            wrap_s: Valid(json::texture::WrappingMode::ClampToEdge),
            wrap_t: Valid(json::texture::WrappingMode::ClampToEdge),
            extensions: None,
            extras: None,
        });
        let texture = self.root.push(json::Texture {
            name: None,
            sampler: Some(sampler),
            source: image,
            extensions: None,
            extras: None,
        });
        let info = json::texture::Info {
            index: texture,
            tex_coord: 0,
            extensions: None,
            extras: None,
        };
        self.root.push(unlit_material(
            format!("relexport unlit texture ({name})"),
            Some(info),
        ))
    }

    /// The `observer` camera node, oriented by look/up; its extras carry the observer's β and
    /// γ (at this frame's observation for a single frame, else at world time 0) and, for a
    /// single frame, its proper time.
    pub(super) fn camera_node(
        &mut self,
        plan: &Plan,
        observation: Option<(f64, relexport::Beta)>,
    ) -> json::Index<json::Node> {
        let o = &plan.scene.observer;
        let beta = observation.map_or(o.beta, |(_, b)| b);
        let mut extras = serde_json::json!({
            "beta": beta.vector().to_array(),
            "gamma": beta.lorentz_factor(),
        });
        if let Some((t, _)) = observation {
            extras["observer_time"] = serde_json::json!(t);
        }
        let camera = self.root.push(json::Camera {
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
        // A turning camera as in this frame (a bundle's at the scene's start; its animation
        // turns it frame by frame).
        let tau = observation.map_or(plan.scene.time.start, |(t, _)| t);
        let q = relexport::camera::observer_rotation(o, tau);
        self.root.push(json::Node {
            name: Some("observer".to_string()),
            camera: Some(camera),
            rotation: Some(json::scene::UnitQuaternion([
                q.x as f32, q.y as f32, q.z as f32, q.w as f32,
            ])),
            extras: raw(extras),
            ..Default::default()
        })
    }

    /// Adds the scene and the buffer, and writes the .glb: header, JSON chunk (padded with
    /// spaces), binary chunk (every piece a multiple of 4 bytes), streamed from the pieces.
    pub(super) fn finish(
        mut self,
        name: &str,
        nodes: Vec<json::Index<json::Node>>,
        extras: serde_json::Value,
        w: &mut impl std::io::Write,
    ) -> std::io::Result<()> {
        let scene = self.root.push(json::Scene {
            name: Some(name.to_string()),
            nodes,
            extensions: None,
            extras: raw(extras),
        });
        self.root.scene = Some(scene);
        self.root.push(json::Buffer {
            byte_length: USize64::from(self.len),
            name: None,
            uri: None,
            extensions: None,
            extras: None,
        });
        let mut json_bytes = json::serialize::to_vec(&self.root).expect("glTF JSON serialises");
        while !json_bytes.len().is_multiple_of(4) {
            json_bytes.push(b' ');
        }
        let total = 12 + 8 + json_bytes.len() + 8 + self.len;
        let total = u32::try_from(total).map_err(|_| {
            std::io::Error::other(format!("{total} bytes do not fit a .glb (4 GiB at most)"))
        })?;
        w.write_all(b"glTF")?;
        w.write_all(&2u32.to_le_bytes())?;
        w.write_all(&total.to_le_bytes())?;
        w.write_all(&(json_bytes.len() as u32).to_le_bytes())?;
        w.write_all(b"JSON")?;
        w.write_all(&json_bytes)?;
        w.write_all(&(self.len as u32).to_le_bytes())?;
        w.write_all(b"BIN\0")?;
        for piece in &self.pieces {
            piece.write(w)?;
        }
        Ok(())
    }
}

pub(super) fn raw(value: serde_json::Value) -> Option<Box<RawValue>> {
    RawValue::from_string(value.to_string()).ok()
}
