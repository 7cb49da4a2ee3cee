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
//!
//! [`BundleWriter`] puts many frames into one file (`export --bundle`): one node per frame
//! (`frame_NNNNN`, its objects as children) and one animation of the frame nodes' scale with
//! STEP keys, frame k shown (scale 1) from time (k − ½)/fps to (k + ½)/fps and hidden (scale 0)
//! otherwise. The keys sit half a frame early because Blender's importer maps time t to frame
//! t·fps in floating point (f32 times put many keys a hair after their frame): half a frame of
//! margin keeps every frame and every motion-blur subframe on the right mesh. No extension is
//! required to read it.

use crate::ExportError;
use glam::DVec3;
use gltf_json as json;
use json::validation::{Checked::Valid, USize64};
use relexport::{Frame, ObjectFrame, Plan, PositionBounds};
use serde_json::value::RawValue;
use std::collections::BTreeMap;

/// The generator string written into every file.
pub const GENERATOR: &str = concat!("relexport ", env!("CARGO_PKG_VERSION"));

/// Near clipping distance of the exported camera, in scene length units.
pub const CAMERA_ZNEAR: f32 = 0.01;

/// A piece of the binary chunk, borrowed: converted f32 buffers and indices as they are, or a
/// frame's own f64 buffers converted to f32 as they are written (checked finite beforehand).
#[derive(Clone, Copy)]
enum Piece<'a> {
    F32(&'a [f32]),
    U32(&'a [u32]),
    /// Vectors, converted as they are, or the display colour of HDR colours (`true`).
    Vec3(&'a [DVec3], bool, Checked<'a>),
    /// Per vertex (D, clock at emission, light travel time).
    Relativity(&'a [f64], &'a [f64], &'a [f64], Checked<'a>),
    /// The same, as the solve rounded them ([`relexport::F32Vertices`]), with the first vertex
    /// not finite in f32 and its value, if any (refused as it would be written).
    Relativity32(&'a [[f32; 3]], Option<(usize, f64)>, Checked<'a>),
    /// Raw bytes (an image), padded with zeros to a multiple of 4.
    Bytes(&'a [u8]),
}

/// What a streamed piece names when a value is not finite in f32.
#[derive(Clone, Copy)]
struct Checked<'a> {
    frame: u32,
    object: &'a str,
    what: &'static str,
}

impl Checked<'_> {
    /// The error refusing `value` of `vertex`.
    fn refused(&self, (vertex, value): (usize, f64)) -> ExportError {
        ExportError::NonFinite {
            frame: self.frame,
            object: self.object.to_string(),
            vertex,
            what: self.what,
            value,
        }
    }
}

impl Piece<'_> {
    fn byte_len(&self) -> usize {
        match self {
            Piece::F32(v) => 4 * v.len(),
            Piece::Bytes(b) => b.len().next_multiple_of(4),
            Piece::U32(v) => 4 * v.len(),
            Piece::Vec3(v, ..) => 12 * v.len(),
            Piece::Relativity(d, ..) => 12 * d.len(),
            Piece::Relativity32(r, ..) => 12 * r.len(),
        }
    }

    /// Writes the values little-endian: on a little-endian machine their memory as it is, else
    /// through a small buffer.
    fn write(&self, w: &mut impl std::io::Write) -> std::io::Result<()> {
        match *self {
            Piece::Vec3(v, false, check) => {
                return write_converted(w, v.len(), |i| v[i].to_array(), check);
            }
            Piece::Vec3(v, true, check) => {
                let display = relexport::spectrum::display_color;
                return write_converted(w, v.len(), |i| display(v[i]).to_array(), check);
            }
            Piece::Relativity(d, c, l, check) => {
                return write_converted(w, d.len(), |i| [d[i], c[i], l[i]], check);
            }
            Piece::Relativity32(r, problem, check) => {
                if let Some(p) = problem {
                    return Err(std::io::Error::other(check.refused(p)));
                }
                return Piece::F32(r.as_flattened()).write(w);
            }
            Piece::Bytes(b) => {
                w.write_all(b)?;
                return w.write_all(&[0u8; 3][..b.len().next_multiple_of(4) - b.len()]);
            }
            Piece::F32(_) | Piece::U32(_) => {}
        }
        #[cfg(target_endian = "little")]
        {
            let bytes: &[u8] = match self {
                // SAFETY: f32 and u32 have no padding and every bit pattern of their bytes is a
                // valid u8; the slice covers exactly the values' memory, borrowed from `self`.
                Piece::F32(v) => unsafe {
                    std::slice::from_raw_parts(v.as_ptr().cast::<u8>(), 4 * v.len())
                },
                // SAFETY: as above.
                Piece::U32(v) => unsafe {
                    std::slice::from_raw_parts(v.as_ptr().cast::<u8>(), 4 * v.len())
                },
                Piece::Vec3(..)
                | Piece::Relativity(..)
                | Piece::Relativity32(..)
                | Piece::Bytes(_) => {
                    unreachable!("written above")
                }
            };
            w.write_all(bytes)
        }
        #[cfg(not(target_endian = "little"))]
        match self {
            Piece::F32(v) => write_words(w, v.iter().map(|x| x.to_le_bytes())),
            Piece::U32(v) => write_words(w, v.iter().map(|x| x.to_le_bytes())),
            Piece::Vec3(..) | Piece::Relativity(..) | Piece::Relativity32(..) | Piece::Bytes(_) => {
                unreachable!("written above")
            }
        }
    }
}

/// Writes `n` vectors `value(i)` as little-endian f32, through a small buffer; the first value
/// (lowest index) that is not finite in f32 stops the write with an [`ExportError::NonFinite`]
/// inside the I/O error (see [`ExportError::io`]).
fn write_converted(
    w: &mut impl std::io::Write,
    n: usize,
    value: impl Fn(usize) -> [f64; 3],
    check: Checked<'_>,
) -> std::io::Result<()> {
    const VERTICES: usize = 8192;
    let mut buf = [[0f32; 3]; VERTICES];
    for start in (0..n).step_by(VERTICES) {
        let end = n.min(start + VERTICES);
        let mut finite = true;
        for (i, out) in (start..end).zip(buf.iter_mut()) {
            *out = value(i).map(|x| x as f32);
            finite &= out[0].is_finite() & out[1].is_finite() & out[2].is_finite();
        }
        if !finite {
            let first = (start..end)
                .find_map(|i| {
                    let v = value(i);
                    v.into_iter()
                        .find(|x| !(*x as f32).is_finite())
                        .map(|x| (i, x))
                })
                .expect("a value that is not finite");
            return Err(std::io::Error::other(check.refused(first)));
        }
        Piece::F32(buf[..end - start].as_flattened()).write(w)?;
    }
    Ok(())
}

#[cfg(not(target_endian = "little"))]
fn write_words(
    w: &mut impl std::io::Write,
    mut words: impl Iterator<Item = [u8; 4]>,
) -> std::io::Result<()> {
    let mut buf = [0u8; 4096];
    loop {
        let mut n = 0;
        for word in words.by_ref().take(buf.len() / 4) {
            buf[n..n + 4].copy_from_slice(&word);
            n += 4;
        }
        if n == 0 {
            return Ok(());
        }
        w.write_all(&buf[..n])?;
    }
}

/// A double-sided `KHR_materials_unlit` material of white base colour, showing `texture` when
/// given (else the vertex colours).
fn unlit_material(name: String, texture: Option<json::texture::Info>) -> json::Material {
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
struct Builder<'a> {
    root: json::Root,
    pieces: Vec<Piece<'a>>,
    /// Bytes of the binary chunk so far.
    len: usize,
    material: json::Index<json::Material>,
}

impl<'a> Builder<'a> {
    fn new() -> Builder<'a> {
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

    fn view(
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
    fn accessor(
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
    fn vec3(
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
    fn animation_data(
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
    fn step_channel(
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
    fn object_node(&mut self, obj: ObjectView<'a>, name: String) -> json::Index<json::Node> {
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
    fn textured_material(&mut self, png: &'a [u8], name: &str) -> json::Index<json::Material> {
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
    fn camera_node(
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
    fn finish(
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

fn raw(value: serde_json::Value) -> Option<Box<RawValue>> {
    RawValue::from_string(value.to_string()).ok()
}

/// Values converted per parallel task.
const CONVERT_CHUNK: usize = 16384;

/// Converts `n` values `value(i)` to f32 into `out` (reused; or only checks them, with no
/// `out`), in parallel chunks, with their bounds when `bounds` (else the bounds returned are
/// empty); the first value (lowest index) that is not finite in f32 is an error. Rounding to
/// f32 is monotonic, so the bounds are those of the values as written.
fn convert_vec3(
    frame: u32,
    object: &str,
    what: &'static str,
    n: usize,
    value: impl Fn(usize) -> [f64; 3] + Sync,
    bounds: bool,
    out: Option<&mut Vec<[f32; 3]>>,
) -> Result<([f32; 3], [f32; 3]), ExportError> {
    use rayon::prelude::*;
    let empty = ([f32::INFINITY; 3], [f32::NEG_INFINITY; 3]);
    let chunk = |c: usize, mut slice: Option<&mut [[f32; 3]]>| {
        let start = c * CONVERT_CHUNK;
        let end = n.min(start + CONVERT_CHUNK);
        let (mut lo, mut hi) = empty;
        let mut finite = true;
        for i in start..end {
            let q = value(i).map(|x| x as f32);
            finite &= q[0].is_finite() & q[1].is_finite() & q[2].is_finite();
            if bounds {
                for k in 0..3 {
                    lo[k] = lo[k].min(q[k]);
                    hi[k] = hi[k].max(q[k]);
                }
            }
            if let Some(slice) = slice.as_deref_mut() {
                slice[i - start] = q;
            }
        }
        if !finite {
            let (i, k) = (start..end)
                .find_map(|i| {
                    (0..3)
                        .find(|&k| !(value(i)[k] as f32).is_finite())
                        .map(|k| (i, k))
                })
                .expect("a value that is not finite");
            return Err((i, value(i)[k]));
        }
        Ok((lo, hi))
    };
    let merge = |a: ([f32; 3], [f32; 3]), b: ([f32; 3], [f32; 3])| {
        (
            [0, 1, 2].map(|k| a.0[k].min(b.0[k])),
            [0, 1, 2].map(|k| a.1[k].max(b.1[k])),
        )
    };
    let chunks = n.div_ceil(CONVERT_CHUNK);
    let parts: Vec<Result<_, (usize, f64)>> = match out {
        Some(out) => {
            out.resize(n, [0.0; 3]);
            if chunks <= 1 {
                out.chunks_mut(CONVERT_CHUNK)
                    .enumerate()
                    .map(|(c, slice)| chunk(c, Some(slice)))
                    .collect()
            } else {
                out.par_chunks_mut(CONVERT_CHUNK)
                    .enumerate()
                    .map(|(c, slice)| chunk(c, Some(slice)))
                    .collect()
            }
        }
        None if chunks <= 1 => (0..chunks).map(|c| chunk(c, None)).collect(),
        None => (0..chunks)
            .into_par_iter()
            .map(|c| chunk(c, None))
            .collect(),
    };
    parts
        .into_iter()
        .try_fold(empty, |acc, part| part.map(|b| merge(acc, b)))
        .map_err(|(vertex, value)| ExportError::NonFinite {
            frame,
            object: object.to_string(),
            vertex,
            what,
            value,
        })
}

/// One object of a frame as written: f32 buffers, every value checked finite.
#[derive(Debug, Clone, Default)]
pub struct EncodedObject {
    /// Object name.
    pub name: String,
    /// World-frame velocity.
    pub beta: [f64; 3],
    /// Lorentz factor.
    pub gamma: f64,
    /// Vertices.
    pub count: usize,
    /// `POSITION`.
    pub position: Vec<[f32; 3]>,
    /// Its exact bounds (min, max).
    pub position_bounds: ([f32; 3], [f32; 3]),
    /// `COLOR_0` (shared by the frames of a plan's constant colours,
    /// [`EncodedFrame::shared_with_frames`]).
    pub color: std::sync::Arc<Vec<[f32; 3]>>,
    /// `_RGB_HDR` (likewise).
    pub rgb_hdr: std::sync::Arc<Vec<[f32; 3]>>,
    /// `_RELATIVITY`.
    pub relativity: Vec<[f32; 3]>,
    /// Triangles, shared with the frame or the plan.
    pub indices: std::sync::Arc<Vec<[u32; 3]>>,
    /// A textured object's `TEXCOORD_0` (else empty).
    pub uv: Vec<[f32; 2]>,
    /// A textured object's baked texture and its PNG encoding ([`texture_png`]); the same
    /// texture again (one that cannot change between frames) is not encoded again.
    pub texture: Option<(
        std::sync::Arc<relexport::mesh::Texture>,
        std::sync::Arc<Vec<u8>>,
    )>,
    /// The shared (unchangeable) frame buffers `position`, `color` (from the HDR colours) and
    /// `rgb_hdr` were last converted from, if they were shared: the same buffer again needs no
    /// conversion.
    sources: [Option<SharedVec3>; 3],
    /// Which of `position`, `color`, `rgb_hdr`, `relativity` are to be converted from the frame
    /// as they are written (inside a [`StreamWriter`]) rather than held here.
    streamed: [bool; 4],
}

impl EncodedObject {
    /// The buffers to write: the ones held here, the streamed ones from `data` (the frame this
    /// object was prepared from).
    fn view<'a>(&'a self, frame: u32, data: Option<&'a ObjectFrame>) -> ObjectView<'a> {
        let held = |v: &'a Vec<[f32; 3]>| Piece::F32(v.as_flattened());
        let data = || data.expect("streamed buffers are written from their frame");
        let check = |what| Checked {
            frame,
            object: &self.name,
            what,
        };
        let [position, color, hdr, relativity] = self.streamed;
        ObjectView {
            name: &self.name,
            beta: self.beta,
            gamma: self.gamma,
            count: self.count,
            position: if position {
                match data().written_f32() {
                    Some(w) => Piece::F32(w.position.as_flattened()),
                    None => Piece::Vec3(&data().positions, false, check("position")),
                }
            } else {
                held(&self.position)
            },
            position_bounds: self.position_bounds,
            color: if color {
                Piece::Vec3(&data().rgb_hdr, true, check("COLOR_0"))
            } else {
                held(&self.color)
            },
            rgb_hdr: if hdr {
                Piece::Vec3(&data().rgb_hdr, false, check("_RGB_HDR"))
            } else {
                held(&self.rgb_hdr)
            },
            relativity: if relativity {
                let d = data();
                match d.written_f32() {
                    Some(w) => Piece::Relativity32(
                        &w.relativity,
                        w.relativity_problem,
                        check("_RELATIVITY"),
                    ),
                    None => {
                        Piece::Relativity(&d.doppler, &d.clock, &d.light_time, check("_RELATIVITY"))
                    }
                }
            } else {
                held(&self.relativity)
            },
            indices: &self.indices,
            texture: self
                .texture
                .as_ref()
                .map(|(_, png)| (self.uv.as_slice(), png.as_slice())),
        }
    }
}

/// What [`Builder::object_node`] writes of one object.
struct ObjectView<'a> {
    name: &'a str,
    beta: [f64; 3],
    gamma: f64,
    count: usize,
    position: Piece<'a>,
    position_bounds: ([f32; 3], [f32; 3]),
    color: Piece<'a>,
    rgb_hdr: Piece<'a>,
    relativity: Piece<'a>,
    indices: &'a [[u32; 3]],
    /// A textured object's TEXCOORD_0 and its baked texture as PNG.
    texture: Option<(&'a [[f32; 2]], &'a [u8])>,
}

type SharedVec3 = std::sync::Arc<Vec<glam::DVec3>>;

/// Where [`convert_shared`] puts a buffer's f32 bounds, and the bounds of its first values known
/// beforehand (see [`f32_bounds`]).
struct BoundsOut<'a> {
    out: &'a mut ([f32; 3], [f32; 3]),
    known: (usize, PositionBounds),
}

/// Converts a frame buffer with [`convert_vec3`] unless it is the very buffer `source` holds
/// (shared buffers cannot change while held); holds it when it is shared (the plan's constant
/// colours, a static object's geometry), never a frame's own buffer, which frames reuse. With
/// `stream`, a frame's own buffer is only checked and left to be converted as it is written
/// (returns true then).
#[allow(clippy::too_many_arguments)]
fn convert_shared(
    frame: u32,
    object: &str,
    what: &'static str,
    (data, map): (&SharedVec3, impl Fn(DVec3) -> DVec3 + Sync),
    mut bounds: Option<BoundsOut<'_>>,
    out: &mut Vec<[f32; 3]>,
    source: &mut Option<SharedVec3>,
    stream: bool,
) -> Result<bool, ExportError> {
    if source
        .as_ref()
        .is_some_and(|s| std::sync::Arc::ptr_eq(s, data))
    {
        return Ok(false);
    }
    let values: &[glam::DVec3] = data;
    let shared = std::sync::Arc::strong_count(data) > 1;
    let streamed = stream && !shared;
    if streamed {
        // Checked as it is written; only the bounds are needed now (of the identity map: the
        // positions).
        out.clear();
        *source = None;
        match bounds.as_mut() {
            None => return Ok(true),
            Some(BoundsOut { out, known }) => {
                if let Some(b) = f32_bounds(values, *known) {
                    **out = b;
                    return Ok(true);
                }
            }
        }
    }
    let b = convert_vec3(
        frame,
        object,
        what,
        values.len(),
        |i| map(values[i]).to_array(),
        bounds.is_some(),
        if streamed {
            out.clear();
            None
        } else {
            Some(out)
        },
    );
    *source = (b.is_ok() && shared).then(|| data.clone());
    let b = b?;
    if let Some(bounds) = bounds {
        *bounds.out = b;
    }
    Ok(streamed)
}

/// The bounds of `values` in f32 when every value is finite in f32 (else `None`): the f64
/// bounds rounded, since rounding to f32 is monotonic. `known` holds the bounds of the first
/// `known.0` values, found as they were computed; only the rest are read.
fn f32_bounds(values: &[DVec3], known: (usize, PositionBounds)) -> Option<([f32; 3], [f32; 3])> {
    use rayon::prelude::*;
    let rest = &values[known.0.min(values.len())..];
    let rest = if rest.len() <= CONVERT_CHUNK {
        PositionBounds::of(rest)
    } else {
        rest.par_chunks(CONVERT_CHUNK)
            .map(PositionBounds::of)
            .reduce(PositionBounds::default, PositionBounds::union)
    };
    let b = known.1.union(rest);
    let (lo, hi) = (b.min.as_vec3().to_array(), b.max.as_vec3().to_array());
    (b.finite && lo.iter().chain(&hi).all(|x| x.is_finite())).then_some((lo, hi))
}

/// A computed frame converted to what the glTF files hold.
#[derive(Debug, Clone, Default)]
pub struct EncodedFrame {
    /// Frame index.
    pub index: u32,
    /// Observer proper time.
    pub observer_time: f64,
    /// The observer's velocity at the observation.
    pub observer_beta: relexport::Beta,
    /// Objects in scene order.
    pub objects: Vec<EncodedObject>,
}

impl EncodedFrame {
    /// Bytes this frame adds to a binary chunk.
    pub fn byte_size(&self) -> usize {
        self.objects
            .iter()
            .map(|o| {
                48 * o.count
                    + 12 * o.indices.len()
                    + o.texture
                        .as_ref()
                        .map_or(0, |(_, png)| 8 * o.count + png.len())
            })
            .sum()
    }
}

/// [`EncodedFrame::shared_with_frames`].
fn shared_buffers(plan: &Plan, first_frame: u32) -> Result<EncodedFrame, ExportError> {
    let mut out = EncodedFrame::default();
    for obj in &plan.objects {
        let mut e = EncodedObject::default();
        if let Some(rgb) = obj.constant_colors() {
            let [_, sc, sr] = &mut e.sources;
            convert_shared(
                first_frame,
                &obj.name,
                "COLOR_0",
                (rgb, relexport::spectrum::display_color),
                None,
                std::sync::Arc::make_mut(&mut e.color),
                sc,
                false,
            )?;
            convert_shared(
                first_frame,
                &obj.name,
                "_RGB_HDR",
                (rgb, |c| c),
                None,
                std::sync::Arc::make_mut(&mut e.rgb_hdr),
                sr,
                false,
            )?;
        }
        out.objects.push(e);
    }
    Ok(out)
}

/// Converts a computed frame to f32 buffers.
///
/// # Errors
/// [`ExportError::NonFinite`] when a value would not be finite in f32.
pub fn encode(plan: &Plan, frame: &Frame) -> Result<EncodedFrame, ExportError> {
    let mut out = EncodedFrame::default();
    encode_into(plan, frame, &mut out)?;
    Ok(out)
}

/// [`encode`] into `out`, reusing its buffers (one per worker: steady-state frames allocate
/// nothing for their vertices).
///
/// # Errors
/// [`ExportError::NonFinite`] when a value would not be finite in f32.
pub fn encode_into(plan: &Plan, frame: &Frame, out: &mut EncodedFrame) -> Result<(), ExportError> {
    fill(plan, frame, out, false)
}

fn fill(
    plan: &Plan,
    frame: &Frame,
    out: &mut EncodedFrame,
    stream: bool,
) -> Result<(), ExportError> {
    let k = frame.index;
    out.index = k;
    out.observer_time = frame.observer_time;
    out.observer_beta = frame.observer_beta;
    out.objects.truncate(plan.objects.len());
    for (i, (obj, data)) in plan.objects.iter().zip(&frame.objects).enumerate() {
        if out.objects.len() == i {
            out.objects.push(EncodedObject::default());
        }
        let e = &mut out.objects[i];
        let name = obj.name.as_str();
        let n = data.positions.len();
        e.name.clone_from(&obj.name);
        e.beta = obj.beta.vector().to_array();
        e.gamma = obj.gamma;
        e.count = n;
        let [sp, sc, sr] = &mut e.sources;
        let [position, color, hdr, relativity] = &mut e.streamed;
        *position = convert_shared(
            k,
            name,
            "position",
            (&data.positions, |p| p),
            Some(BoundsOut {
                out: &mut e.position_bounds,
                known: (obj.vertex_count(), data.original_bounds),
            }),
            &mut e.position,
            sp,
            stream,
        )?;
        // Colours already converted from this very buffer (for every worker, by
        // [`EncodedFrame::shared_with_frames`], or by an earlier frame) are not touched.
        let held = |s: &Option<SharedVec3>| {
            s.as_ref()
                .is_some_and(|s| std::sync::Arc::ptr_eq(s, &data.rgb_hdr))
        };
        if !held(sc) {
            *color = convert_shared(
                k,
                name,
                "COLOR_0",
                (&data.rgb_hdr, relexport::spectrum::display_color),
                None,
                std::sync::Arc::make_mut(&mut e.color),
                sc,
                stream,
            )?;
        }
        if !held(sr) {
            *hdr = convert_shared(
                k,
                name,
                "_RGB_HDR",
                (&data.rgb_hdr, |c| c),
                None,
                std::sync::Arc::make_mut(&mut e.rgb_hdr),
                sr,
                stream,
            )?;
        }
        let (doppler, clock, light): (&[f64], &[f64], &[f64]) =
            (&data.doppler, &data.clock, &data.light_time);
        *relativity = stream;
        if stream {
            // Checked as it is written.
            e.relativity.clear();
        } else if let Some(w) = data.written_f32() {
            if let Some(p) = w.relativity_problem {
                let check = Checked {
                    frame: k,
                    object: name,
                    what: "_RELATIVITY",
                };
                return Err(check.refused(p));
            }
            e.relativity.clone_from(&w.relativity);
        } else {
            convert_vec3(
                k,
                name,
                "_RELATIVITY",
                n,
                |i| [doppler[i], clock[i], light[i]],
                false,
                Some(&mut e.relativity),
            )?;
        }
        e.indices = data.shared_triangles(obj);
        match (&data.uvs, &data.texture) {
            (Some(uvs), Some(baked)) => {
                e.uv.clear();
                e.uv.extend(uvs.iter().map(|uv| uv.as_vec2().to_array()));
                let same = e
                    .texture
                    .as_ref()
                    .is_some_and(|(t, _)| std::sync::Arc::ptr_eq(t, baked));
                if !same {
                    e.texture = Some((baked.clone(), std::sync::Arc::new(texture_png(baked))));
                }
            }
            _ => {
                e.uv.clear();
                e.texture = None;
            }
        }
    }
    Ok(())
}

/// A baked texture as the PNG image a frame carries: each texel's display colour (hue kept,
/// [`relexport::spectrum::display_color`]) in 8-bit sRGB.
pub fn texture_png(texture: &relexport::mesh::Texture) -> Vec<u8> {
    use image::ImageEncoder;
    let rgb: Vec<u8> = texture
        .texels()
        .iter()
        .flat_map(|t| relexport::raster::display_srgb8(*t, 1.0))
        .collect();
    let mut out = Vec::new();
    image::codecs::png::PngEncoder::new_with_quality(
        &mut out,
        image::codecs::png::CompressionType::Fast,
        image::codecs::png::FilterType::Adaptive,
    )
    .write_image(
        &rgb,
        texture.width(),
        texture.height(),
        image::ExtendedColorType::Rgb8,
    )
    .expect("encoding a PNG in memory");
    out
}

/// Encodes a computed frame as .glb bytes.
///
/// # Errors
/// [`ExportError::NonFinite`] when a value would not be finite in f32 (nothing is written).
pub fn frame_glb(plan: &Plan, frame: &Frame) -> Result<Vec<u8>, ExportError> {
    let mut out = Vec::new();
    encode(plan, frame)?
        .write(plan, &mut out)
        .expect("writing to memory");
    Ok(out)
}

impl EncodedFrame {
    /// Buffers for [`encode_into`] (and, inside a [`StreamWriter`], for streaming) that already
    /// hold the f32 conversions of what every frame of `plan` shares (its objects' constant
    /// colours), converted once here: the clones a writer's workers start from share them, so
    /// that neither converts them again.
    ///
    /// # Errors
    /// [`ExportError::NonFinite`] when a colour would not be finite in f32, naming `first_frame`
    /// (the first frame that would have written it).
    pub fn shared_with_frames(plan: &Plan, first_frame: u32) -> Result<EncodedFrame, ExportError> {
        shared_buffers(plan, first_frame)
    }

    /// Writes this converted frame as a .glb (a frame file of a bundle export), streamed from
    /// its buffers.
    pub fn write(&self, plan: &Plan, w: &mut impl std::io::Write) -> std::io::Result<()> {
        write_views(plan, self, None, w)
    }
}

/// Writes frame files streamed from the frames themselves: one per worker, reused frame after
/// frame. What a frame shares with the plan (constant colours, a static object's geometry) is
/// converted once and kept here; a frame's own buffers are converted and checked as they are
/// written, and the positions and `_RELATIVITY` values the solve already rounded to f32
/// ([`ObjectFrame::written_f32`], asked for with [`relexport::FrameOutputs::FILE`]) are written as
/// they are — no copy of a frame's values, or of its file, in memory.
#[derive(Debug, Clone, Default)]
pub struct StreamWriter {
    held: EncodedFrame,
}

impl StreamWriter {
    /// A writer for the frames of `plan` that holds what they share, converted once
    /// ([`EncodedFrame::shared_with_frames`]); its clones share those buffers.
    ///
    /// # Errors
    /// [`ExportError::NonFinite`] as for [`EncodedFrame::shared_with_frames`].
    pub fn new(plan: &Plan, first_frame: u32) -> Result<StreamWriter, ExportError> {
        Ok(StreamWriter {
            held: EncodedFrame::shared_with_frames(plan, first_frame)?,
        })
    }

    /// What it holds: the conversions of the shared buffers of the last frame prepared (and of
    /// every frame of the plan).
    pub fn held(&self) -> &EncodedFrame {
        &self.held
    }

    /// Checks `frame` (positions finite in f32, through their bounds; held buffers converted)
    /// and returns it ready to be written.
    ///
    /// # Errors
    /// [`ExportError::NonFinite`] when a value would not be finite in f32.
    pub fn prepare<'a>(
        &'a mut self,
        plan: &'a Plan,
        frame: &'a Frame,
    ) -> Result<StreamedFrame<'a>, ExportError> {
        fill(plan, frame, &mut self.held, true)?;
        Ok(StreamedFrame {
            plan,
            frame,
            held: &self.held,
        })
    }
}

/// A frame prepared by [`StreamWriter::prepare`], tied to that frame and that writer.
#[derive(Debug, Clone, Copy)]
pub struct StreamedFrame<'a> {
    plan: &'a Plan,
    frame: &'a Frame,
    held: &'a EncodedFrame,
}

impl StreamedFrame<'_> {
    /// Writes the frame as a .glb: the held buffers as they are, the frame's own ones converted
    /// to f32 as they are written. A value found not finite while streaming stops the write with
    /// [`ExportError::NonFinite`] inside the I/O error ([`ExportError::io`] takes it out).
    pub fn write(&self, w: &mut impl std::io::Write) -> std::io::Result<()> {
        write_views(self.plan, self.held, Some(self.frame), w)
    }
}

fn write_views(
    plan: &Plan,
    encoded: &EncodedFrame,
    frame: Option<&Frame>,
    w: &mut impl std::io::Write,
) -> std::io::Result<()> {
    let mut b = Builder::new();
    let mut nodes: Vec<_> = encoded
        .objects
        .iter()
        .enumerate()
        .map(|(i, obj)| {
            let data = frame.map(|f| &f.objects[i]);
            b.object_node(obj.view(encoded.index, data), obj.name.clone())
        })
        .collect();
    nodes.push(b.camera_node(plan, Some((encoded.observer_time, encoded.observer_beta))));
    b.finish(
        &plan.scene.name,
        nodes,
        serde_json::json!({
            "frame": encoded.index,
            "observer_time": encoded.observer_time,
        }),
        w,
    )
}

/// Name of frame k's node in a bundle: `frame_00000`.
pub fn bundle_node_name(k: u32) -> String {
    format!("frame_{k:05}")
}

/// Many frames in one .glb, shown one at a time by a STEP animation of node scale (see the
/// module docs). Push frames in increasing index order, then [`BundleWriter::write`].
#[derive(Default)]
pub struct BundleWriter {
    frames: Vec<EncodedFrame>,
    bytes: usize,
}

impl BundleWriter {
    /// An empty bundle.
    pub fn new() -> BundleWriter {
        BundleWriter::default()
    }

    /// Bytes of the binary chunk so far.
    pub fn byte_size(&self) -> usize {
        self.bytes
    }

    /// Frames pushed so far (first, last), if any.
    pub fn range(&self) -> Option<(u32, u32)> {
        Some((self.frames.first()?.index, self.frames.last()?.index))
    }

    /// Adds a frame: it becomes a node `frame_NNNNN` whose children are its objects.
    pub fn push(&mut self, frame: EncodedFrame) {
        assert!(
            self.frames.last().is_none_or(|f| f.index < frame.index),
            "bundle frames must be pushed in increasing order"
        );
        self.bytes += frame.byte_size();
        self.frames.push(frame);
    }

    /// Writes the .glb: the frame nodes, the camera and the animation.
    ///
    /// Frame k is visible from (k − ½)/fps (from 0 for the first frame of the bundle) until
    /// (k + ½)/fps (forever for the last frame of the scene).
    ///
    /// # Panics
    /// If no frame was pushed (a caller bug).
    pub fn write(&self, plan: &Plan, w: &mut impl std::io::Write) -> std::io::Result<()> {
        let (first, last) = self.range().expect("a bundle holds at least one frame");
        let fps = plan.scene.time.fps;
        let last_of_scene = plan.scene.time.frames - 1;
        let (show, hide) = ([1.0f32; 3], [0.0f32; 3]);
        // The key times and values of every frame node, kept alive for the borrowed pieces.
        let keys: Vec<(Vec<f32>, Vec<[f32; 3]>)> = self
            .frames
            .iter()
            .map(|f| {
                let k = f.index;
                let on = ((f64::from(k) - 0.5) / fps) as f32;
                let off = ((f64::from(k) + 0.5) / fps) as f32;
                let (mut times, mut scales) = if k == 0 {
                    (vec![0.0], vec![show])
                } else {
                    (vec![0.0, on], vec![hide, show])
                };
                if k < last_of_scene {
                    times.push(off);
                    scales.push(hide);
                }
                (times, scales)
            })
            .collect();
        // A turning camera: its rotation at each frame's observation, from when the frame shows.
        let turn_times: Vec<f32> = keys
            .iter()
            .map(|(times, scales)| {
                let shown = scales.iter().position(|s| *s == show).expect("shown");
                times[shown]
            })
            .collect();
        let turn_rotations: Vec<f32> = self
            .frames
            .iter()
            .flat_map(|f| {
                let q = relexport::camera::observer_rotation(&plan.scene.observer, f.observer_time);
                [q.x as f32, q.y as f32, q.z as f32, q.w as f32]
            })
            .collect();
        let mut b = Builder::new();
        let mut nodes = Vec::with_capacity(self.frames.len() + 1);
        let mut channels = Vec::new();
        let mut samplers = Vec::new();
        for (i, (frame, (times, scales))) in self.frames.iter().zip(&keys).enumerate() {
            let children: Vec<_> = frame
                .objects
                .iter()
                .map(|obj| {
                    b.object_node(
                        obj.view(frame.index, None),
                        format!("{}_{:05}", obj.name, frame.index),
                    )
                })
                .collect();
            // Only the first frame shows in a viewer that does not play the animation.
            let node = b.root.push(json::Node {
                name: Some(bundle_node_name(frame.index)),
                children: Some(children),
                scale: (i > 0).then_some([0.0; 3]),
                extras: raw({
                    let mut extras = serde_json::json!({
                        "frame": frame.index,
                        "observer_time": frame.observer_time,
                    });
                    if plan.scene.observer.motion.is_some() {
                        extras["observer_beta"] =
                            serde_json::json!(frame.observer_beta.vector().to_array());
                    }
                    extras
                }),
                ..Default::default()
            });
            nodes.push(node);
            b.step_channel(
                node,
                json::animation::Property::Scale,
                (times, scales.as_flattened(), json::accessor::Type::Vec3),
                &mut samplers,
                &mut channels,
            );
        }
        let camera = b.camera_node(plan, None);
        nodes.push(camera);
        if !plan.scene.observer.turns.is_empty() {
            b.step_channel(
                camera,
                json::animation::Property::Rotation,
                (&turn_times, &turn_rotations, json::accessor::Type::Vec4),
                &mut samplers,
                &mut channels,
            );
        }
        b.root.push(json::Animation {
            name: Some("relexport frames".to_string()),
            channels,
            samplers,
            extensions: None,
            extras: None,
        });
        b.finish(
            &plan.scene.name,
            nodes,
            serde_json::json!({ "frames": [first, last], "fps": fps }),
            w,
        )
    }
}
