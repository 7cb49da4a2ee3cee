//! What a frame is computed into: per object the apparent positions and per-vertex data, their
//! bounds, and what subdivision and each stage reported.

use super::{ObjectPlan, Plan};
use crate::kinematics::Beta;
use crate::mesh::Texture;
use glam::{DVec2, DVec3};
use std::sync::Arc;
use std::time::Duration;

/// Apparent geometry and per-vertex data of one object in one frame (observer frame).
///
/// What cannot change between frames (the geometry of an object static relative to the observer,
/// colours without Doppler or searchlight) is shared between frames, not copied.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ObjectFrame {
    /// Apparent positions, observer at the origin (scene length units).
    pub positions: Arc<Vec<DVec3>>,
    /// Doppler factor D = ν_obs/ν_emit per vertex (empty where only its f32 copy was asked
    /// for, [`FrameOutputs`]).
    pub doppler: Arc<Vec<f64>>,
    /// The object's clock reading at emission (scene time units; empty like `doppler`).
    pub clock: Vec<f64>,
    /// Light travel time from emission to observation in the observer frame (scene time units);
    /// 0 with `light_delay = false` (empty like `doppler`).
    pub light_time: Arc<Vec<f64>>,
    /// Unclamped linear sRGB radiance. The display colour of a vertex is a function of it
    /// ([`ObjectFrame::display_color`]), computed where it is written, not stored.
    pub rgb_hdr: Arc<Vec<DVec3>>,
    /// Triangles when subdivision changed them; `None`: the plan's ([`ObjectPlan::triangles`]).
    /// Vertices the subdivision added follow the original ones.
    pub triangles: Option<Arc<Vec<[u32; 3]>>>,
    /// The bounds of the original vertices' positions (the first
    /// [`ObjectPlan::vertex_count`] of `positions`), found as they were computed.
    pub original_bounds: PositionBounds,
    /// A textured object's texture coordinates, one per vertex (added vertices interpolate
    /// their corners'); `None` for an untextured object.
    pub uvs: Option<Arc<Vec<DVec2>>>,
    /// A textured object's rest-frame unit normals, one per vertex, as the bake reads them.
    pub rest_normals: Option<Arc<Vec<DVec3>>>,
    /// A textured object's observed texture: unclamped linear sRGB radiance per texel, baked
    /// from this frame's D ([`crate::shading::bake`]).
    pub texture: Option<Arc<Texture>>,
    /// The original vertices' positions and (D, clock, light time) rounded to f32 as the solve
    /// computed them, for writers: filled when the caller asked ([`FrameOutputs::f32_vertices`]) and
    /// the object's vertices went through the lane kernel, else empty. See
    /// [`ObjectFrame::written_f32`].
    pub f32_vertices: F32Vertices,
    /// Per original vertex of an object lit point by point with shadows on, which lights a
    /// body blocked there ([`super::ShadowMask`]); empty otherwise. Subdivision refines the
    /// edges across which it changes.
    pub shadow_masks: Vec<super::ShadowMask>,
}

/// What a glTF writer stores of an object's original vertices, rounded from the f64 values of
/// the same frame (`x as f32`) in the solve's output pass, so that the writer does not read the
/// frame's f64 buffers again.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct F32Vertices {
    /// The apparent positions.
    pub position: Vec<[f32; 3]>,
    /// Per vertex (D, clock reading at emission, light travel time).
    pub relativity: Vec<[f32; 3]>,
    /// The first vertex whose `relativity` is not finite in f32, with the first such value in
    /// f64 (a writer refuses the frame with it); `None` when all are finite. (Positions that are
    /// not finite in f32 show in their bounds, [`ObjectFrame::original_bounds`].)
    pub relativity_problem: Option<(usize, f64)>,
}

/// Component-wise minimum and maximum of some positions, and whether every one was finite.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PositionBounds {
    /// Component-wise minimum (+∞ of none).
    pub min: DVec3,
    /// Component-wise maximum (−∞ of none).
    pub max: DVec3,
    /// Every position had finite components.
    pub finite: bool,
}

impl Default for PositionBounds {
    fn default() -> Self {
        PositionBounds {
            min: DVec3::INFINITY,
            max: DVec3::NEG_INFINITY,
            finite: true,
        }
    }
}

impl PositionBounds {
    /// The bounds of `points`.
    pub fn of(points: &[DVec3]) -> PositionBounds {
        points
            .iter()
            .fold(PositionBounds::default(), |b, p| b.with(*p))
    }

    /// These bounds grown to hold `p`.
    #[inline]
    pub fn with(self, p: DVec3) -> PositionBounds {
        PositionBounds {
            min: self.min.min(p),
            max: self.max.max(p),
            finite: self.finite & p.is_finite(),
        }
    }

    /// The bounds of both sets.
    pub fn union(self, other: PositionBounds) -> PositionBounds {
        PositionBounds {
            min: self.min.min(other.min),
            max: self.max.max(other.max),
            finite: self.finite & other.finite,
        }
    }
}

impl ObjectFrame {
    /// The f32 positions and relativity values of every vertex, when the solve filled them for
    /// all of them (no vertices added since); else `None` (convert from the f64 buffers).
    pub fn written_f32(&self) -> Option<&F32Vertices> {
        let w = &self.f32_vertices;
        (!w.position.is_empty() && w.position.len() == self.positions.len()).then_some(w)
    }

    /// Display colour of vertex `i`: linear, in [0, 1], hue kept
    /// ([`crate::spectrum::display_color`] of its `rgb_hdr`).
    pub fn display_color(&self, i: usize) -> DVec3 {
        crate::spectrum::display_color(self.rgb_hdr[i])
    }

    /// This frame's triangles: refined ones if subdivision added any, else the plan's.
    pub fn triangles<'a>(&'a self, plan: &'a ObjectPlan) -> &'a [[u32; 3]] {
        self.triangles
            .as_deref()
            .map_or(plan.triangles(), |t| t.as_slice())
    }

    /// [`ObjectFrame::triangles`], shared rather than borrowed (for writers that keep a frame).
    pub fn shared_triangles(&self, plan: &ObjectPlan) -> Arc<Vec<[u32; 3]>> {
        self.triangles
            .clone()
            .unwrap_or_else(|| plan.triangles.clone())
    }
}

/// How subdivision ended for one frame.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SubdivisionReport {
    /// Vertices added in the frame.
    pub added_vertices: usize,
    /// Factor by which the tolerance had to be loosened to stay within `max_triangles`
    /// (1 when it was not).
    pub coarsened: f64,
}

/// Time spent in each per-frame stage of [`Plan::frame_with`] (wall time of the calling
/// worker; summed over objects, and by callers over frames).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct StageTimes {
    /// Light-cone solve, boost, D, clock and light time of the original vertices.
    pub solve: Duration,
    /// Colour of the original vertices.
    pub colour: Duration,
    /// Subdivision decisions: where the mesh needs points.
    pub decisions: Duration,
    /// Re-triangulation of the faces that gained points, and the solve and colour of the
    /// vertices added.
    pub refinement: Duration,
    /// Baking the observed textures of textured objects ([`crate::shading::bake`]).
    pub bake: Duration,
}

impl std::ops::AddAssign for StageTimes {
    fn add_assign(&mut self, o: StageTimes) {
        self.solve += o.solve;
        self.colour += o.colour;
        self.decisions += o.decisions;
        self.refinement += o.refinement;
        self.bake += o.bake;
    }
}

/// What a caller asks a frame to carry per original vertex, and in which precision: the core
/// fills exactly this into the [`Frame`] the caller hands it ([`Plan::frame_with`]).
///
/// Positions and colours are always there (f64). D, the clock reading and the light time are
/// there in f64 wherever the frame itself reads them (colours that follow D or the clock, clock
/// patterns, textures, subdivision, objects off the lane kernel), and elsewhere as asked.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct FrameOutputs {
    /// Also the original vertices' positions and (D, clock, light time) rounded to f32 as the
    /// solve computes them ([`ObjectFrame::f32_vertices`]), for objects the lane kernel solves:
    /// copies, which later changes to the f64 buffers do not change. Default value: false.
    pub f32_vertices: bool,
    /// D, clock and light time in f64 ([`ObjectFrame::doppler`], [`ObjectFrame::clock`],
    /// [`ObjectFrame::light_time`]) for every object; `false` leaves them empty where the frame
    /// does not read them. Default value: true.
    pub f64_relativity: bool,
}

impl FrameOutputs {
    /// The defaults: every quantity in f64, no f32 copies.
    pub const DEFAULT: FrameOutputs = FrameOutputs {
        f32_vertices: false,
        f64_relativity: true,
    };
    /// What a frame file stores: positions and (D, clock, light time) as f32 copies, f64 only
    /// where the frame reads them.
    pub const FILE: FrameOutputs = FrameOutputs {
        f32_vertices: true,
        f64_relativity: false,
    };
    /// What an image shows: positions, colours and triangles; D, clock and light time only where
    /// the frame reads them.
    pub const IMAGE: FrameOutputs = FrameOutputs {
        f32_vertices: false,
        f64_relativity: false,
    };
}

impl Default for FrameOutputs {
    fn default() -> Self {
        FrameOutputs::DEFAULT
    }
}

/// All objects of one frame.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Frame {
    /// Index of the frame in the whole scene.
    pub index: u32,
    /// Observer proper time (scene time units).
    pub observer_time: f64,
    /// The observer's velocity at this observation (world frame): its instantaneous rest frame
    /// is the frame the positions are in.
    pub observer_beta: Beta,
    /// One entry per scene object, in scene order.
    pub objects: Vec<ObjectFrame>,
    /// How subdivision ended.
    pub subdivision: SubdivisionReport,
    /// Vertices whose general light-cone solve did not converge (accelerated or keyframed
    /// objects; their data is the solver's best estimate).
    pub unconverged: usize,
}

impl Frame {
    /// Total vertices.
    pub fn vertex_count(&self) -> usize {
        self.objects.iter().map(|o| o.positions.len()).sum()
    }

    /// Total triangles.
    pub fn triangle_count(&self, plan: &Plan) -> usize {
        self.objects
            .iter()
            .zip(&plan.objects)
            .map(|(f, o)| f.triangles(o).len())
            .sum()
    }
}
