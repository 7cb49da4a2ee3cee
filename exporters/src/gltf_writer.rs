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
use gltf_json as json;
use json::validation::{Checked::Valid, USize64};
use relexport::camera::camera_rotation;
use relexport::{Frame, Plan};
use serde_json::value::RawValue;
use std::collections::BTreeMap;

/// The generator string written into every file.
pub const GENERATOR: &str = concat!("relexport ", env!("CARGO_PKG_VERSION"));

/// Near clipping distance of the exported camera, in scene length units.
pub const CAMERA_ZNEAR: f32 = 0.01;

/// A piece of the binary chunk: borrowed from the frame's buffers, or small owned data.
enum Piece<'a> {
    F32(&'a [f32]),
    U32(&'a [u32]),
}

impl Piece<'_> {
    fn byte_len(&self) -> usize {
        match self {
            Piece::F32(v) => 4 * v.len(),
            Piece::U32(v) => 4 * v.len(),
        }
    }

    /// Writes the values little-endian: on a little-endian machine their memory as it is, else
    /// through a small buffer.
    fn write(&self, w: &mut impl std::io::Write) -> std::io::Result<()> {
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
            };
            w.write_all(bytes)
        }
        #[cfg(not(target_endian = "little"))]
        match self {
            Piece::F32(v) => write_words(w, v.iter().map(|x| x.to_le_bytes())),
            Piece::U32(v) => write_words(w, v.iter().map(|x| x.to_le_bytes())),
        }
    }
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
        let material = root.push(json::Material {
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

    fn vec3(
        &mut self,
        values: &'a [[f32; 3]],
        bounds: Option<([f32; 3], [f32; 3])>,
    ) -> json::Index<json::Accessor> {
        let b = bounds.map(|(lo, hi)| (lo.to_vec(), hi.to_vec()));
        self.accessor(
            Piece::F32(values.as_flattened()),
            values.len(),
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
        scales: &'a [[f32; 3]],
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
            Piece::F32(scales.as_flattened()),
            scales.len(),
            json::accessor::ComponentType::F32,
            json::accessor::Type::Vec3,
            None,
            None,
        );
        [input, output]
    }

    /// One object's mesh and node.
    fn object_node(&mut self, obj: &'a EncodedObject, name: String) -> json::Index<json::Node> {
        let mut attributes = BTreeMap::new();
        attributes.insert(
            Valid(json::mesh::Semantic::Positions),
            self.vec3(&obj.position, Some(obj.position_bounds)),
        );
        attributes.insert(
            Valid(json::mesh::Semantic::Colors(0)),
            self.vec3(&obj.color, None),
        );
        attributes.insert(
            Valid(json::mesh::Semantic::Extras("RGB_HDR".to_string())),
            self.vec3(&obj.rgb_hdr, None),
        );
        attributes.insert(
            Valid(json::mesh::Semantic::Extras("RELATIVITY".to_string())),
            self.vec3(&obj.relativity, None),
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
                material: Some(self.material),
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

    /// The `observer` camera node, oriented by look/up; its extras carry the observer's β and
    /// γ and, for a single frame, its proper time.
    fn camera_node(&mut self, plan: &Plan, observer_time: Option<f64>) -> json::Index<json::Node> {
        let o = &plan.scene.observer;
        let mut extras = serde_json::json!({
            "beta": o.beta.vector().to_array(),
            "gamma": o.beta.lorentz_factor(),
        });
        if let Some(t) = observer_time {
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
        let q = camera_rotation(o.look, o.up);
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

/// Converts `n` values `value(i)` to f32 into `out` (reused), in parallel chunks, with their
/// bounds when `bounds` (else the bounds returned are empty); the first value (lowest index)
/// that is not finite in f32 is an error.
fn convert_vec3(
    frame: u32,
    object: &str,
    what: &'static str,
    n: usize,
    value: impl Fn(usize) -> [f64; 3] + Sync,
    bounds: bool,
    out: &mut Vec<[f32; 3]>,
) -> Result<([f32; 3], [f32; 3]), ExportError> {
    use rayon::prelude::*;
    out.resize(n, [0.0; 3]);
    let empty = ([f32::INFINITY; 3], [f32::NEG_INFINITY; 3]);
    let chunk = |(c, slice): (usize, &mut [[f32; 3]])| {
        let start = c * CONVERT_CHUNK;
        let mut finite = true;
        for (j, q) in slice.iter_mut().enumerate() {
            *q = value(start + j).map(|x| x as f32);
            finite &= q[0].is_finite() & q[1].is_finite() & q[2].is_finite();
        }
        if !finite {
            let (j, k) = slice
                .iter()
                .enumerate()
                .find_map(|(j, q)| (0..3).find(|&k| !q[k].is_finite()).map(|k| (j, k)))
                .expect("a value that is not finite");
            return Err((start + j, value(start + j)[k]));
        }
        let (mut lo, mut hi) = empty;
        if bounds {
            for q in slice.iter() {
                for k in 0..3 {
                    lo[k] = lo[k].min(q[k]);
                    hi[k] = hi[k].max(q[k]);
                }
            }
        }
        Ok((lo, hi))
    };
    let merge = |a: ([f32; 3], [f32; 3]), b: ([f32; 3], [f32; 3])| {
        (
            [0, 1, 2].map(|k| a.0[k].min(b.0[k])),
            [0, 1, 2].map(|k| a.1[k].max(b.1[k])),
        )
    };
    let parts: Vec<Result<_, (usize, f64)>> = if n <= CONVERT_CHUNK {
        out.chunks_mut(CONVERT_CHUNK)
            .enumerate()
            .map(chunk)
            .collect()
    } else {
        out.par_chunks_mut(CONVERT_CHUNK)
            .enumerate()
            .map(chunk)
            .collect()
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
    /// `POSITION`.
    pub position: Vec<[f32; 3]>,
    /// Its exact bounds (min, max).
    pub position_bounds: ([f32; 3], [f32; 3]),
    /// `COLOR_0`.
    pub color: Vec<[f32; 3]>,
    /// `_RGB_HDR`.
    pub rgb_hdr: Vec<[f32; 3]>,
    /// `_RELATIVITY`.
    pub relativity: Vec<[f32; 3]>,
    /// Triangles, shared with the frame or the plan.
    pub indices: std::sync::Arc<Vec<[u32; 3]>>,
    /// The shared (unchangeable) frame buffers `position`, `color` (from the HDR colours) and
    /// `rgb_hdr` were last converted from, if they were shared: the same buffer again needs no
    /// conversion.
    sources: [Option<SharedVec3>; 3],
}

type SharedVec3 = std::sync::Arc<Vec<glam::DVec3>>;

/// Converts a frame buffer with [`convert_vec3`] unless it is the very buffer `source` holds
/// (shared buffers cannot change while held); holds it when it is shared (the plan's constant
/// colours, a static object's geometry), never a frame's own buffer, which frames reuse.
#[allow(clippy::too_many_arguments)]
fn convert_shared(
    frame: u32,
    object: &str,
    what: &'static str,
    (data, map): (&SharedVec3, fn(glam::DVec3) -> glam::DVec3),
    bounds: bool,
    out: &mut Vec<[f32; 3]>,
    source: &mut Option<SharedVec3>,
    last_bounds: ([f32; 3], [f32; 3]),
) -> Result<([f32; 3], [f32; 3]), ExportError> {
    if source
        .as_ref()
        .is_some_and(|s| std::sync::Arc::ptr_eq(s, data))
    {
        return Ok(last_bounds);
    }
    let values: &[glam::DVec3] = data;
    let b = convert_vec3(
        frame,
        object,
        what,
        values.len(),
        |i| map(values[i]).to_array(),
        bounds,
        out,
    );
    *source = (b.is_ok() && std::sync::Arc::strong_count(data) > 1).then(|| data.clone());
    b
}

/// A computed frame converted to what the glTF files hold.
#[derive(Debug, Clone, Default)]
pub struct EncodedFrame {
    /// Frame index.
    pub index: u32,
    /// Observer proper time.
    pub observer_time: f64,
    /// Objects in scene order.
    pub objects: Vec<EncodedObject>,
}

impl EncodedFrame {
    /// Bytes this frame adds to a binary chunk.
    pub fn byte_size(&self) -> usize {
        self.objects
            .iter()
            .map(|o| 48 * o.position.len() + 12 * o.indices.len())
            .sum()
    }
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
    let k = frame.index;
    out.index = k;
    out.observer_time = frame.observer_time;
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
        let [sp, sc, sr] = &mut e.sources;
        e.position_bounds = convert_shared(
            k,
            name,
            "position",
            (&data.positions, |p| p),
            true,
            &mut e.position,
            sp,
            e.position_bounds,
        )?;
        let none = ([0.0; 3], [0.0; 3]);
        convert_shared(
            k,
            name,
            "COLOR_0",
            (&data.rgb_hdr, relexport::spectrum::display_color),
            false,
            &mut e.color,
            sc,
            none,
        )?;
        convert_shared(
            k,
            name,
            "_RGB_HDR",
            (&data.rgb_hdr, |c| c),
            false,
            &mut e.rgb_hdr,
            sr,
            none,
        )?;
        let (doppler, clock, light): (&[f64], &[f64], &[f64]) =
            (&data.doppler, &data.clock, &data.light_time);
        convert_vec3(
            k,
            name,
            "_RELATIVITY",
            n,
            |i| [doppler[i], clock[i], light[i]],
            false,
            &mut e.relativity,
        )?;
        e.indices = data.shared_triangles(obj);
    }
    Ok(())
}

/// Encodes a computed frame as .glb bytes.
///
/// # Errors
/// [`ExportError::NonFinite`] when a value would not be finite in f32 (nothing is written).
pub fn frame_glb(plan: &Plan, frame: &Frame) -> Result<Vec<u8>, ExportError> {
    let mut out = Vec::new();
    write_encoded_frame(plan, &encode(plan, frame)?, &mut out).expect("writing to memory");
    Ok(out)
}

/// Writes an already converted frame as a .glb, streamed from its buffers.
pub fn write_encoded_frame(
    plan: &Plan,
    frame: &EncodedFrame,
    w: &mut impl std::io::Write,
) -> std::io::Result<()> {
    let mut b = Builder::new();
    let mut nodes: Vec<_> = frame
        .objects
        .iter()
        .map(|obj| b.object_node(obj, obj.name.clone()))
        .collect();
    nodes.push(b.camera_node(plan, Some(frame.observer_time)));
    b.finish(
        &plan.scene.name,
        nodes,
        serde_json::json!({
            "frame": frame.index,
            "observer_time": frame.observer_time,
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
        let mut b = Builder::new();
        let mut nodes = Vec::with_capacity(self.frames.len() + 1);
        let mut channels = Vec::new();
        let mut samplers = Vec::new();
        for (i, (frame, (times, scales))) in self.frames.iter().zip(&keys).enumerate() {
            let children: Vec<_> = frame
                .objects
                .iter()
                .map(|obj| b.object_node(obj, format!("{}_{:05}", obj.name, frame.index)))
                .collect();
            // Only the first frame shows in a viewer that does not play the animation.
            let node = b.root.push(json::Node {
                name: Some(bundle_node_name(frame.index)),
                children: Some(children),
                scale: (i > 0).then_some([0.0; 3]),
                extras: raw(serde_json::json!({
                    "frame": frame.index,
                    "observer_time": frame.observer_time,
                })),
                ..Default::default()
            });
            nodes.push(node);
            let [input, output] = b.animation_data(times, scales);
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
                    path: Valid(json::animation::Property::Scale),
                    extensions: None,
                    extras: None,
                },
                extensions: None,
                extras: None,
            });
        }
        b.root.push(json::Animation {
            name: Some("relexport frames".to_string()),
            channels,
            samplers,
            extensions: None,
            extras: None,
        });
        nodes.push(b.camera_node(plan, None));
        b.finish(
            &plan.scene.name,
            nodes,
            serde_json::json!({ "frames": [first, last], "fps": fps }),
            w,
        )
    }
}
