//! A frame converted to what its .glb holds ([`EncodedFrame`]), written whole or kept by a
//! bundle; and the frame's objects as the document builder sees them.

use super::builder::Builder;
use super::convert::{convert_shared, convert_vec3, BoundsOut, SharedVec3};
use super::pieces::{Checked, Piece};
use super::texture_png;
use crate::ExportError;
use relexport::{Frame, ObjectFrame, Plan};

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
    /// as they are written (inside a [`StreamWriter`](super::StreamWriter)) rather than held here.
    streamed: [bool; 4],
}

impl EncodedObject {
    /// The buffers to write: the ones held here, the streamed ones from `data` (the frame this
    /// object was prepared from).
    pub(super) fn view<'a>(&'a self, frame: u32, data: Option<&'a ObjectFrame>) -> ObjectView<'a> {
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
pub(super) struct ObjectView<'a> {
    pub(super) name: &'a str,
    pub(super) beta: [f64; 3],
    pub(super) gamma: f64,
    pub(super) count: usize,
    pub(super) position: Piece<'a>,
    pub(super) position_bounds: ([f32; 3], [f32; 3]),
    pub(super) color: Piece<'a>,
    pub(super) rgb_hdr: Piece<'a>,
    pub(super) relativity: Piece<'a>,
    pub(super) indices: &'a [[u32; 3]],
    /// A textured object's TEXCOORD_0 and its baked texture as PNG.
    pub(super) texture: Option<(&'a [[f32; 2]], &'a [u8])>,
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
pub(super) fn shared_buffers(plan: &Plan, first_frame: u32) -> Result<EncodedFrame, ExportError> {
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

pub(super) fn fill(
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

impl EncodedFrame {
    /// Buffers for [`encode_into`] (and, inside a [`StreamWriter`](super::StreamWriter), for streaming) that already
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

pub(super) fn write_views(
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
