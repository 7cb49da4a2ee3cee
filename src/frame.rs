//! Per-object planning and per-frame apparent geometry.
//!
//! [`Plan::try_new`] validates the meshes against the scene and does the once-per-object work: rest-frame offsets r (scale, then XYZ-Euler
//! rotation), the Lorentz-contracted world-frame offsets r⊥ + r∥/γ, the clock offsets −β·r, and
//! the decision of which stages run. [`Plan::frame`] then produces, for frame k observed at
//! observer proper time τ_k, every vertex's apparent position in the observer frame together
//! with
//!
//! * the Doppler factor D = ν_obs/ν_emit = (k·U_obs)/(k·U_emit)
//!   = γ_o (1 + β_o·n̂) / (γ (1 + β·n̂)), n̂ the world-frame unit vector from the observer
//!   towards the *emission* position, both brackets in the cancellation-free form of
//!   [`Beta::one_plus_dot_unit`];
//! * the object's clock reading at emission, the rest-frame time of the emission event,
//!   t_e/γ − β·r (clocks synchronised in the rest frame, reading 0 at the origin at world time 0);
//! * the light travel time from emission to observation in the observer frame, |x'|/c.
//!
//! The observation event E_o is where the observer's clock reads τ_k on its world line
//! ([`ObserverPlan::at`]): E_o = (γ_o c τ_k, x_o(γ_o c τ_k)) for an inertial observer; on an
//! accelerated or keyframed world line ([`crate::kinematics::Motion`]) the event where its proper
//! time is τ_k, with β_o its velocity there. The emission event is found in the world frame
//! ([`crate::lightcone`]); the displacement from E_o to it is boosted into the observer's
//! instantaneous rest frame with the full Lorentz boost of β_o, which puts the observer at the
//! origin with axes parallel to the world axes (the momentarily comoving frame of an accelerated
//! observer: Misner, Thorne & Wheeler, *Gravitation*, ch. 6). An object whose velocity equals an
//! inertial observer's is static in the observer frame: its geometry and D are computed once and
//! only its clock advances per frame.
//!
//! D is computed whenever geometry is (it is data attached to every vertex); the `doppler` and
//! `searchlight` effects govern only what it does to colour ([`crate::shading`]).
//!
//! After the original vertices, moving objects are refined ([`crate::subdivision`]) with the
//! apparent mapping of this frame; added vertices carry interpolated rest-frame data and go
//! through the same light-cone solve, and their colour is the interpolation of the corners'
//! colours seen with the new vertex's own D (colour is linear in the rest-frame data at fixed D).
//! Frames reuse their buffers ([`Plan::frame_into`]); what cannot change between frames is
//! shared, not copied.

use crate::camera::Camera;
use crate::kinematics::{Beta, Boost, Event, Motion};
use crate::lightcone::{retarded_offset, simultaneous_offset};
use crate::mesh::Texture;
use crate::mesh::{Mesh, MeshReport};
use crate::scene::{Effects, ObjectSpec, PatternSpec, SceneDescription};
use crate::scene::{ToleranceSpec, Topology};
use crate::shading::{ColourPlan, SurfaceInput, TableCache};
use crate::subdivision::{
    build, decide_shared, Decisions, InteriorCheck, MeshEdges, NewVertex, RestMesh,
    SubdivisionOptions, Tolerance,
};
use glam::{DVec2, DVec3};
use rayon::prelude::*;
use std::sync::atomic::AtomicUsize;
use std::sync::Arc;
use std::time::{Duration, Instant};

/// Meshes larger than this are processed in parallel chunks of this many vertices.
const PARALLEL_CHUNK: usize = 4096;

/// Per-vertex colours shared between frames.
type SharedColors = Arc<Vec<DVec3>>;

/// Which per-frame stages run for one object.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ObjectStages {
    /// The object is Lorentz-contracted (contraction on and the object moves in the world frame).
    pub contraction: bool,
    /// Emission events are found on the past light cone (else: simultaneous picture).
    pub light_delay: bool,
    /// The object is at rest relative to the observer: its geometry is computed once.
    pub static_relative: bool,
}

/// One object, prepared once.
#[derive(Debug, Clone)]
pub struct ObjectPlan {
    /// Object name.
    pub name: String,
    /// Velocity in the world frame.
    pub beta: Beta,
    /// Its Lorentz factor.
    pub gamma: f64,
    /// The stages that run per frame.
    pub stages: ObjectStages,
    origin: DVec3,
    /// Rest-frame offsets from the origin (after scale and rotation).
    rest: Vec<DVec3>,
    /// Direction of motion and the contraction 1 − 1/γ applied along it (0 without contraction).
    contraction_axis: (DVec3, f64),
    triangles: Arc<Vec<[u32; 3]>>,
    /// The edges of `triangles`, numbered once, when the object can be subdivided (else empty).
    edges: MeshEdges,
    /// Per-vertex colour from the Doppler factor.
    colour: ColourPlan,
    /// Colours (HDR) when they cannot change between frames.
    constant: Option<SharedColors>,
    /// Frame computed once for objects static relative to the observer, with its observer time.
    cached: Option<(f64, ObjectFrame)>,
    /// With fixed topology: the union of every frame's refinement.
    fixed: Option<Decisions>,
    /// How the object moves; anything but inertial goes through the general light-cone solve.
    motion: crate::kinematics::Motion,
    /// Whether offsets are contracted (the `contraction` effect).
    contracted: bool,
    /// Clock-hand patterns, each with its emission's colour plan.
    patterns: Vec<(PatternSpec, ColourPlan)>,
    /// What a textured object bakes from.
    texture: Option<TexturePlan>,
}

/// A textured object's texture, its coordinates and normals, and its colour model for surface
/// points.
#[derive(Debug, Clone)]
struct TexturePlan {
    /// The albedo texture.
    albedo: Arc<Texture>,
    /// An emissive texture and the colour model of its texels.
    emission: Option<(Arc<Texture>, ColourPlan)>,
    /// The object's `albedo`, multiplying every texel (white without one).
    factor: DVec3,
    uvs: Arc<Vec<DVec2>>,
    normals: Arc<Vec<DVec3>>,
    /// The colour model at any surface point ([`ColourPlan::observed_at`]).
    point: ColourPlan,
    /// The baked texture when colours cannot change between frames.
    constant: Option<Arc<Texture>>,
}

impl ObjectPlan {
    /// Vertex count.
    pub fn vertex_count(&self) -> usize {
        self.rest.len()
    }

    /// The HDR colours of every vertex when they cannot change between frames: the very buffer
    /// every frame's [`ObjectFrame::rgb_hdr`] then shares.
    pub fn constant_colors(&self) -> Option<&Arc<Vec<DVec3>>> {
        self.constant.as_ref()
    }

    /// Triangle count.
    pub fn triangle_count(&self) -> usize {
        self.triangles.len()
    }

    /// Triangles (vertex indices, counter-clockwise seen from outside in the rest frame).
    pub fn triangles(&self) -> &[[u32; 3]] {
        &self.triangles
    }

    /// Rest-frame vertex positions relative to the object origin, after scale and rotation.
    pub fn rest_positions(&self) -> &[DVec3] {
        &self.rest
    }

    /// Position of the object's origin at world time 0 (internal units).
    pub fn origin(&self) -> DVec3 {
        self.origin
    }

    /// A textured object's albedo texture, its vertices' texture coordinates and the factor
    /// multiplying every texel (the object's `albedo`, or white).
    pub fn texture(&self) -> Option<(&Arc<Texture>, &[DVec2], DVec3)> {
        self.texture
            .as_ref()
            .map(|t| (&t.albedo, t.uvs.as_slice(), t.factor))
    }

    /// A textured object's emissive texture and the colour model of its texels
    /// ([`ColourPlan::texel_emission`]).
    pub fn emission_texture(&self) -> Option<(&Arc<Texture>, &ColourPlan)> {
        self.texture
            .as_ref()
            .and_then(|t| t.emission.as_ref())
            .map(|(t, p)| (t, p))
    }

    /// The colour plan.
    pub fn colour(&self) -> &ColourPlan {
        &self.colour
    }

    /// How the object moves.
    pub fn motion(&self) -> &crate::kinematics::Motion {
        &self.motion
    }

    /// The rest-frame mesh with its edge table, as subdivision sees it (the edge table is empty
    /// when the object is never subdivided).
    pub fn rest_mesh(&self) -> RestMesh<'_> {
        RestMesh {
            positions: &self.rest,
            triangles: &self.triangles,
            edges: &self.edges,
        }
    }

    /// Whether the object carries clock patterns.
    pub fn has_patterns(&self) -> bool {
        !self.patterns.is_empty()
    }

    /// The emitted colour of the object's lit patterns at rest point `r` whose clock read
    /// `clock` (scene time units) at emission, seen with Doppler factor `d`.
    pub fn pattern_colour(&self, r: DVec3, clock: f64, d: f64) -> DVec3 {
        self.patterns
            .iter()
            .filter(|(p, _)| p.covers(r, clock))
            .map(|(_, plan)| plan.observed_at(DVec3::Y, crate::shading::DEFAULT_ALBEDO, d))
            .sum()
    }
}

/// The observer's world line.
#[derive(Debug, Clone)]
pub struct ObserverPlan {
    /// World line of the observer's camera (its clock reads 0 at world time 0).
    pub world_line: Motion,
    /// The non-relativistic rest view ([`Plan::rest_view`]): world positions at the world time of
    /// the observation, no boost, no light delay, D = 1.
    pub galilean: bool,
}

impl ObserverPlan {
    /// The observer when its clock reads `tau` (internal units): the event on its world line,
    /// its velocity there and the boost into its instantaneous rest frame (identity in the rest
    /// view).
    pub fn at(&self, tau: f64) -> Observation {
        let t = self.world_line.world_time_at_proper_time(tau);
        let p = self.world_line.point(DVec3::ZERO, t, true);
        let beta = if self.galilean {
            Beta::ZERO
        } else {
            p.beta().expect("the observer's world line stays below c")
        };
        Observation {
            event: Event::new(t, p.position),
            beta,
            boost: Boost::new(beta),
            galilean: self.galilean,
        }
    }
}

/// The observer at one observation: where and when it looks, how fast it moves there, and the
/// boost into its instantaneous rest frame, in which the frame is seen.
#[derive(Debug, Clone, Copy)]
pub struct Observation {
    /// The observation event, world frame (internal units).
    pub event: Event,
    /// The observer's velocity there.
    pub beta: Beta,
    /// Boost from the world frame into the observer's instantaneous rest frame.
    pub boost: Boost,
    /// The rest view ([`ObserverPlan::galilean`]).
    pub galilean: bool,
}

/// Apparent geometry and per-vertex data of one object in one frame (observer frame).
///
/// What cannot change between frames (the geometry of an object static relative to the observer,
/// colours without Doppler or searchlight) is shared between frames, not copied.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ObjectFrame {
    /// Apparent positions, observer at the origin (scene length units).
    pub positions: Arc<Vec<DVec3>>,
    /// Doppler factor D = ν_obs/ν_emit per vertex (empty where only its f32 copy was asked
    /// for, [`Frame::f32_vertices`]).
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
    /// computed them, for writers: filled when the frame asked ([`Frame::f32_vertices`]) and
    /// the object's vertices went through the lane kernel, else empty. See
    /// [`ObjectFrame::written_f32`].
    pub f32_vertices: F32Vertices,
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

/// Time spent in each per-frame stage of [`Plan::frame_timed`] (wall time of the calling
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
    /// Set by the caller (a writer): also fill each object's [`ObjectFrame::f32_vertices`] where
    /// the lane kernel solves it — copies: changing the f64 buffers afterwards does not change
    /// them. An object whose colours and triangles cannot depend on D or the clock (constant
    /// colours, no clock patterns, no texture, never subdivided) then gets only the f32 copies
    /// of D, clock and light time: its `doppler`, `clock` and `light_time` are left empty.
    /// Default value: false.
    pub f32_vertices: bool,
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

/// How far a Born-rigid accelerated object's mesh reaches behind its Rindler horizon, if it does:
/// a body under uniform proper acceleration α must lie wholly ahead of the horizon, a distance
/// 1/α behind its reference point along the acceleration (c = 1). Returns (depth, horizon), both
/// as distances behind the origin.
fn beyond_horizon(spec: &ObjectSpec, mesh: &Mesh) -> Option<(f64, f64)> {
    let crate::kinematics::Motion::Accelerated(h) = &spec.motion else {
        return None;
    };
    let rotation = spec.rotation();
    let deepest = mesh
        .positions
        .iter()
        .map(|p| (rotation * (*p * spec.scale)).dot(h.direction))
        .fold(f64::INFINITY, f64::min);
    (deepest <= h.horizon_offset()).then_some((-deepest, -h.horizon_offset()))
}

/// Why [`Plan::try_new`] refused a scene and its meshes.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PlanError {
    /// The number of meshes differs from the number of objects.
    #[error("the scene has {objects} object(s) but {meshes} mesh(es) were given (one per object)")]
    MeshCount {
        /// Objects in the scene.
        objects: usize,
        /// Meshes given.
        meshes: usize,
    },
    /// An object's mesh failed [`Mesh::validate`].
    #[error("object {}: {error}", crate::scene::quoted(name))]
    Mesh {
        /// Index of the object in the scene.
        object: usize,
        /// Its name.
        name: String,
        /// What is wrong with the mesh.
        error: crate::mesh::MeshError,
    },
    /// An object's mesh, scaled and rotated, reaches farther from its origin than the largest
    /// length relexport computes with ([`crate::scene::MAX_LENGTH`]).
    #[error(
        "object {}: the mesh reaches {extent:e} from its origin (after scale), beyond the \
         largest length relexport computes with ({max:e} scene units)",
        crate::scene::quoted(name)
    )]
    TooLarge {
        /// Index of the object in the scene.
        object: usize,
        /// Its name.
        name: String,
        /// The largest coordinate magnitude of the scaled, rotated mesh.
        extent: f64,
        /// The limit.
        max: f64,
    },
    /// An accelerated object's mesh reaches beyond its Rindler horizon.
    #[error(
        "object {}: the mesh reaches {depth:.6} behind its origin along the acceleration, \
         beyond the Rindler horizon at {horizon:.6} (c²/a): no rigid body that long can \
         accelerate this hard",
        crate::scene::quoted(name)
    )]
    BeyondHorizon {
        /// Index of the object in the scene.
        object: usize,
        /// Its name.
        name: String,
        /// How far the mesh reaches behind the origin, along the acceleration (internal units).
        depth: f64,
        /// How far the horizon lies behind the origin (c²/α).
        horizon: f64,
    },
}

impl PlanError {
    /// The object at fault (its index in the scene and its name), if one is.
    pub fn object(&self) -> Option<(usize, &str)> {
        match self {
            PlanError::MeshCount { .. } => None,
            PlanError::Mesh { object, name, .. }
            | PlanError::TooLarge { object, name, .. }
            | PlanError::BeyondHorizon { object, name, .. } => Some((*object, name)),
        }
    }

    /// The message without the object's name (for callers that name the object themselves).
    pub fn detail(&self) -> String {
        let full = self.to_string();
        match self {
            PlanError::MeshCount { .. } => full,
            PlanError::Mesh { name, .. }
            | PlanError::TooLarge { name, .. }
            | PlanError::BeyondHorizon { name, .. } => full
                .strip_prefix(&format!("object {}: ", crate::scene::quoted(name)))
                .map_or(full.clone(), str::to_string),
        }
    }
}

/// Options for [`Plan::try_with`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlanOptions {
    /// Give meshes without normals crease normals at this angle in degrees
    /// ([`Mesh::with_crease_normals`]); `None` leaves them without, and shading then uses
    /// [`Mesh::smooth_normals`]. Default value: `Some(`[`crate::mesh::CREASE_DEG`]`)`.
    pub crease_deg: Option<f64>,
}

impl PlanOptions {
    /// The defaults.
    pub const DEFAULT: PlanOptions = PlanOptions {
        crease_deg: Some(crate::mesh::CREASE_DEG),
    };
}

impl Default for PlanOptions {
    fn default() -> Self {
        PlanOptions::DEFAULT
    }
}

/// Everything needed to produce any frame of a scene.
#[derive(Debug, Clone)]
pub struct Plan {
    /// The scene.
    pub scene: SceneDescription,
    /// The observer.
    pub observer: ObserverPlan,
    /// The objects, in scene order.
    pub objects: Vec<ObjectPlan>,
    /// The rest-frame meshes the plan was made from.
    meshes: Vec<Mesh>,
    /// With fixed topology: how much the tolerance was loosened to fit the budget.
    fixed_coarsening: f64,
    /// What validation changed in each mesh.
    reports: Vec<MeshReport>,
}

impl Plan {
    /// Validates a scene's meshes (one per object, in scene order) against it and prepares it,
    /// with [`PlanOptions::DEFAULT`]: see [`Plan::try_with`].
    ///
    /// # Errors
    /// See [`Plan::try_with`].
    pub fn try_new(scene: SceneDescription, meshes: Vec<Mesh>) -> Result<Plan, PlanError> {
        Plan::try_with(scene, meshes, &PlanOptions::DEFAULT)
    }

    /// Validates a scene's meshes (one per object, in scene order) against it and prepares it:
    /// each mesh goes through [`Mesh::validate`] (degenerate triangles are dropped and counted in
    /// [`Plan::mesh_reports`]), gets normals as `options` says, and must fit its object's
    /// motion (an accelerated body must lie ahead of its Rindler horizon).
    ///
    /// # Errors
    /// [`PlanError`]: the wrong number of meshes, an invalid mesh, or a mesh its motion cannot
    /// carry, naming the object.
    pub fn try_with(
        scene: SceneDescription,
        meshes: Vec<Mesh>,
        options: &PlanOptions,
    ) -> Result<Plan, PlanError> {
        if meshes.len() != scene.objects.len() {
            return Err(PlanError::MeshCount {
                objects: scene.objects.len(),
                meshes: meshes.len(),
            });
        }
        let mut reports = Vec::with_capacity(meshes.len());
        let mut ready = Vec::with_capacity(meshes.len());
        for (object, (spec, mut mesh)) in scene.objects.iter().zip(meshes).enumerate() {
            let report = mesh.validate().map_err(|error| PlanError::Mesh {
                object,
                name: spec.name.clone(),
                error,
            })?;
            let rotation = spec.rotation();
            let extent = mesh
                .positions
                .par_iter()
                .with_min_len(PARALLEL_CHUNK)
                .map(|p| (rotation * (*p * spec.scale)).abs().max_element())
                .reduce(|| 0.0, f64::max);
            if extent > crate::scene::MAX_LENGTH {
                return Err(PlanError::TooLarge {
                    object,
                    name: spec.name.clone(),
                    extent,
                    max: crate::scene::MAX_LENGTH,
                });
            }
            if let Some((depth, horizon)) = beyond_horizon(spec, &mesh) {
                return Err(PlanError::BeyondHorizon {
                    object,
                    name: spec.name.clone(),
                    depth,
                    horizon,
                });
            }
            if let (None, Some(glow)) = (&mesh.texture, &mesh.emission_texture) {
                // Emission alone: the surface's uniform albedo as a texture of the same size, so
                // that the bake has its texels.
                let a = spec
                    .albedo
                    .unwrap_or(crate::shading::DEFAULT_ALBEDO)
                    .as_vec3()
                    .to_array();
                let texels = vec![a; glow.texels().len()];
                mesh.texture = Some(Arc::new(
                    Texture::new(glow.width(), glow.height(), texels)
                        .expect("the size of a valid texture, an albedo in range"),
                ));
            }
            if let (Some(texture), Some(uvs)) = (&mesh.texture, &mesh.uvs) {
                let factor = spec.albedo.unwrap_or(DVec3::ONE);
                mesh.colors = Some(
                    uvs.par_iter()
                        .with_min_len(PARALLEL_CHUNK)
                        .map(|uv| texture.sample(*uv) * factor)
                        .collect(),
                );
            }
            reports.push(report);
            ready.push(match options.crease_deg {
                Some(angle) => mesh.with_crease_normals(angle),
                None => mesh,
            });
        }
        let mut plan = Plan::build(scene, ready, false);
        plan.reports = reports;
        Ok(plan)
    }

    /// What validation changed in each object's mesh, in scene order.
    pub fn mesh_reports(&self) -> &[MeshReport] {
        &self.reports
    }

    /// The rest view of the same scene: what a non-relativistic observer would see — every
    /// object at its world position at the world time of each observation, relative to the
    /// observer's world position, with no boost, no contraction, no light delay and no Doppler
    /// or searchlight colour (D = 1), every clock showing the world time. Previews show it beside
    /// the relativistic view.
    pub fn rest_view(&self) -> Plan {
        let mut scene = self.scene.clone();
        scene.effects = Effects {
            contraction: false,
            light_delay: false,
            doppler: false,
            searchlight: false,
            illumination_aberration: false,
        };
        Plan::build(scene, self.meshes(), true)
    }

    fn build(scene: SceneDescription, meshes: Vec<Mesh>, galilean: bool) -> Plan {
        debug_assert_eq!(meshes.len(), scene.objects.len(), "one mesh per object");
        let observer = ObserverPlan {
            world_line: scene.observer.world_line(),
            galilean,
        };
        let mut cache = TableCache::default();
        let mut objects: Vec<ObjectPlan> = scene
            .objects
            .iter()
            .zip(&meshes)
            .map(|(spec, mesh)| plan_object(spec, mesh, &scene, &observer, &mut cache))
            .collect();
        let reference = scene.time.observer_time(0);
        for obj in &mut objects {
            if obj.stages.static_relative {
                let mut f = ObjectFrame::default();
                let times = &mut StageTimes::default();
                compute_object(
                    obj,
                    &observer.at(reference * scene.c),
                    &scene.effects,
                    scene.c,
                    false,
                    &mut f,
                    times,
                );
                obj.cached = Some((reference, f));
            }
        }
        let mut plan = Plan {
            scene,
            observer,
            objects,
            reports: vec![MeshReport::default(); meshes.len()],
            meshes,
            fixed_coarsening: 1.0,
        };
        if plan.scene.accuracy.topology == Topology::Fixed {
            plan.fix_topology();
        }
        plan
    }

    /// Fixed topology: per object, the union of every frame's refinement, loosened uniformly
    /// until it fits the triangle budget.
    fn fix_topology(&mut self) {
        if self.subdivision_options().is_none() {
            return;
        }
        let mut factor = 1.0;
        let mut frame = Frame::default();
        loop {
            let mut union: Vec<Option<Decisions>> = vec![None; self.objects.len()];
            let mut complete = true;
            for k in 0..self.scene.time.frames {
                self.originals_into(k, &mut frame, &mut StageTimes::default());
                let options = self
                    .subdivision_options_at(frame.observer_time)
                    .expect("subdividing");
                let Some(d) = self.decisions(frame.observer_time, factor, &frame, &options) else {
                    complete = false;
                    break;
                };
                for ((u, d), o) in union.iter_mut().zip(d).zip(&self.objects) {
                    if let Some(d) = d {
                        u.get_or_insert_with(Decisions::default).merge(&d, &o.edges);
                    }
                }
            }
            let triangles = self.refined_triangle_count(&union);
            let max_triangles = self.scene.accuracy.max_triangles;
            if (complete && triangles <= max_triangles) || factor > 1e15 {
                for (o, d) in self.objects.iter_mut().zip(union) {
                    o.fixed = if complete {
                        d
                    } else {
                        Some(Decisions::default())
                    };
                }
                self.fixed_coarsening = factor;
                return;
            }
            factor *= 4.0;
        }
    }

    /// The rest-frame meshes the plan was made from, one per object.
    pub fn meshes(&self) -> Vec<Mesh> {
        self.meshes.clone()
    }

    /// Rest-frame unit normals of object `i`'s vertices (after scale and rotation), computed
    /// from its mesh on each call (the plan keeps no copy: only shading reads them, once).
    pub fn rest_normals(&self, i: usize) -> Vec<DVec3> {
        rest_normals(&self.scene.objects[i], &self.meshes[i])
    }

    /// The mesh object `i` was made from (before scale and rotation).
    pub fn mesh(&self, i: usize) -> &Mesh {
        &self.meshes[i]
    }

    /// The observer at observer proper time `tau` (scene units): the observation event
    /// (internal units), its velocity and the boost into its instantaneous rest frame.
    pub fn observation(&self, tau: f64) -> Observation {
        self.observer.at(tau * self.scene.c)
    }

    /// The observation event of observer proper time `tau` (scene units), internal units.
    pub fn observation_event(&self, tau: f64) -> Event {
        self.observation(tau).event
    }

    /// Computes frame `k` (0-based index in the whole scene).
    pub fn frame(&self, k: u32) -> Frame {
        let mut f = Frame::default();
        self.frame_into(k, &mut f);
        f
    }

    /// Computes frame `k` into `frame`, reusing its buffers where no earlier frame still shares
    /// them: the streaming form, one `Frame` per worker, so that steady-state frames allocate
    /// nothing.
    pub fn frame_into(&self, k: u32, frame: &mut Frame) {
        self.frame_timed(k, frame);
    }

    /// [`Plan::frame_into`], and how long each stage took.
    pub fn frame_timed(&self, k: u32, frame: &mut Frame) -> StageTimes {
        let mut times = StageTimes::default();
        self.originals_into(k, frame, &mut times);
        frame.subdivision = self.refine(frame.observer_time, frame, &mut times);
        let started = Instant::now();
        for (obj, out) in self.objects.iter().zip(&mut frame.objects) {
            let Some(t) = &obj.texture else {
                out.uvs = None;
                out.rest_normals = None;
                out.texture = None;
                continue;
            };
            out.texture = Some(match &t.constant {
                Some(baked) => baked.clone(),
                None => {
                    let (uvs, normals) = (
                        out.uvs.as_deref().expect("a textured object's coordinates"),
                        out.rest_normals.as_deref().expect("its normals"),
                    );
                    Arc::new(t.bake(out.triangles(obj), uvs, normals, &out.doppler))
                }
            });
        }
        times.bake += started.elapsed();
        times
    }

    /// Frame `k` before subdivision: every original vertex.
    fn originals_into(&self, k: u32, frame: &mut Frame, times: &mut StageTimes) {
        let tau = self.scene.time.observer_time(k);
        frame.index = k;
        frame.observer_time = tau;
        frame
            .objects
            .resize_with(self.objects.len(), ObjectFrame::default);
        let observation = self.observation(tau);
        frame.observer_beta = observation.beta;
        let mut unconverged = 0;
        for (obj, out) in self.objects.iter().zip(&mut frame.objects) {
            if let Some(t) = &obj.texture {
                out.uvs = Some(t.uvs.clone());
                out.rest_normals = Some(t.normals.clone());
            }
            match &obj.cached {
                Some((reference, f)) => {
                    let advance = tau - reference;
                    out.positions = f.positions.clone();
                    out.doppler = f.doppler.clone();
                    out.light_time = f.light_time.clone();
                    out.rgb_hdr = f.rgb_hdr.clone();
                    out.original_bounds = f.original_bounds;
                    out.clock.clear();
                    out.clock.extend(f.clock.iter().map(|c| c + advance));
                    out.triangles = None;
                    out.f32_vertices.position.clear();
                    out.f32_vertices.relativity.clear();
                }
                None => {
                    unconverged += compute_object(
                        obj,
                        &observation,
                        &self.scene.effects,
                        self.scene.c,
                        frame.f32_vertices,
                        out,
                        times,
                    )
                }
            }
        }
        frame.unconverged = unconverged;
    }
}

impl Plan {
    /// The subdivision options of the scene, or `None` when it does not subdivide (pixel
    /// tolerances with the camera as `look` and `up` orient it; see
    /// [`Plan::subdivision_options_at`] for a turning camera).
    pub fn subdivision_options(&self) -> Option<SubdivisionOptions> {
        self.subdivision_options_at(self.scene.time.start)
    }

    /// [`Plan::subdivision_options`] for the frame at observer time `tau` (the camera then).
    pub fn subdivision_options_at(&self, tau: f64) -> Option<SubdivisionOptions> {
        let a = &self.scene.accuracy;
        if !a.subdivide || self.observer.galilean {
            return None;
        }
        let tolerance = match a.tolerance {
            ToleranceSpec::Pixels(px) => Tolerance::Pixels {
                px,
                camera: if self.scene.observer.turns.is_empty() {
                    Camera::from_observer(&self.scene.observer)
                } else {
                    Camera::from_observer_at(&self.scene.observer, tau)
                },
            },
            ToleranceSpec::Arcmin(am) => Tolerance::Angle {
                radians: (am / 60.0).to_radians(),
            },
        };
        Some(SubdivisionOptions {
            tolerance,
            max_depth: a.max_depth,
            max_triangles: a.max_triangles,
            doppler: (a.doppler_tolerance > 0.0).then_some(a.doppler_tolerance),
        })
    }

    /// Triangles the frame will have with these per-object decisions (`None`: unrefined).
    fn refined_triangle_count(&self, decisions: &[Option<Decisions>]) -> usize {
        self.objects
            .iter()
            .zip(decisions)
            .map(|(o, d)| {
                d.as_ref()
                    .map_or(o.triangles.len(), |d| d.triangle_count(&o.edges))
            })
            .sum()
    }

    /// The apparent mapping of object `obj` at observer time `tau` (scene units): a rest-frame
    /// point (object frame after scale and rotation, see [`ObjectPlan::rest_positions`]) to its
    /// apparent position in the observer frame. Subdivision refines with it.
    pub fn mapper<'a>(&'a self, obj: &'a ObjectPlan, tau: f64) -> impl Fn(DVec3) -> DVec3 + 'a {
        let ctx = FrameContext::new(obj, self.observation(tau));
        let light_delay = self.scene.effects.light_delay;
        move |r| ctx.apparent_position(obj, r, light_delay, false).0
    }

    /// The apparent mapping with the Doppler factor of each point, for subdivision.
    fn apparent_mapping<'a>(&'a self, obj: &'a ObjectPlan, tau: f64) -> ApparentMapping<'a> {
        let observation = self.observation(tau);
        ApparentMapping {
            ctx: FrameContext::new(obj, observation),
            obj,
            light_delay: self.scene.effects.light_delay,
            delay_coefficient: observation
                .boost
                .apply(Event::new(1.0, obj.beta.vector()))
                .x
                .length(),
            inv_gamma_sq: {
                let speed = obj.beta.vector().length();
                (1.0 - speed) * (1.0 + speed)
            },
        }
    }

    /// Where every moving object needs points in the frame at `tau`, with the tolerance scaled
    /// by `factor`, or `None` when the frame's budget of new points (half the triangle budget
    /// less the original triangles) runs out.
    fn decisions(
        &self,
        tau: f64,
        factor: f64,
        frame: &Frame,
        options: &SubdivisionOptions,
    ) -> Option<Vec<Option<Decisions>>> {
        let options = SubdivisionOptions {
            tolerance: options.tolerance.scaled(factor),
            doppler: options.doppler.map(|d| d * factor),
            ..*options
        };
        let original: usize = self.objects.iter().map(|o| o.triangles.len()).sum();
        // One budget for all objects, decided in parallel: it runs out exactly when their points
        // together exceed it, whatever the order.
        let budget = AtomicUsize::new(options.max_triangles.saturating_sub(original) / 2);
        self.objects
            .par_iter()
            .zip(&frame.objects)
            .map(|(obj, f)| {
                if obj.stages.static_relative {
                    return Some(None);
                }
                if let Some(fixed) = &obj.fixed {
                    return Some(Some(fixed.clone()));
                }
                let map = self.apparent_mapping(obj, tau);
                // Colours that cannot change need no Doppler criterion.
                let doppler = (!obj.colour.is_constant()).then(|| &f.doppler[..obj.rest.len()]);
                decide_shared(
                    obj.rest_mesh(),
                    &f.positions[..obj.rest.len()],
                    doppler,
                    &map,
                    &options,
                    &budget,
                )
                .ok()
                .map(Some)
            })
            .collect::<Vec<_>>()
            .into_iter()
            .collect()
    }

    /// Refines every moving object of a computed frame (see [`crate::subdivision`]).
    fn refine(&self, tau: f64, frame: &mut Frame, times: &mut StageTimes) -> SubdivisionReport {
        let Some(options) = self.subdivision_options_at(tau) else {
            return SubdivisionReport {
                added_vertices: 0,
                coarsened: 1.0,
            };
        };
        let started = Instant::now();
        let mut factor = 1.0;
        let decisions = loop {
            if let Some(d) = self.decisions(tau, factor, frame, &options) {
                let triangles = self.refined_triangle_count(&d);
                let fixed = self.objects.iter().any(|o| o.fixed.is_some());
                if fixed || triangles <= options.max_triangles {
                    break d;
                }
            }
            if factor > 1e15 {
                // Nothing fits: leave the mesh as it is.
                break vec![None; self.objects.len()];
            }
            factor *= 4.0;
        };
        if self.objects.iter().any(|o| o.fixed.is_some()) {
            factor = self.fixed_coarsening;
        }
        let decided = Instant::now();
        times.decisions += decided - started;
        let light_delay = self.scene.effects.light_delay;
        let tolerance = options.tolerance.scaled(factor);
        // Objects are refined in parallel; each numbers its own new vertices.
        let (added, unconverged) = self
            .objects
            .par_iter()
            .zip(&mut frame.objects)
            .zip(decisions)
            .map(|((obj, out), d)| self.refine_object(obj, out, d, tau, tolerance, light_delay))
            .reduce(|| (0, 0), |a, b| (a.0 + b.0, a.1 + b.1));
        frame.unconverged += unconverged;
        times.refinement += decided.elapsed();
        SubdivisionReport {
            added_vertices: added,
            coarsened: factor,
        }
    }

    /// Builds one object's refined mesh from its decisions and computes the vertices it added;
    /// returns (vertices added, light-cone solves that did not converge).
    fn refine_object(
        &self,
        obj: &ObjectPlan,
        out: &mut ObjectFrame,
        d: Option<Decisions>,
        tau: f64,
        tolerance: Tolerance,
        light_delay: bool,
    ) -> (usize, usize) {
        let mut unconverged = 0;
        {
            let Some(d) = d else { return (0, 0) };
            if d.new_points() == 0 {
                out.triangles = None;
                return (0, 0);
            }
            let map = self.apparent_mapping(obj, tau);
            let check = InteriorCheck {
                map: &map,
                tolerance,
                rounds: 6,
            };
            // Fixed topology keeps every frame's connectivity: no per-frame interior check.
            let check = obj.fixed.is_none().then_some(&check);
            let refined = build(obj.rest_mesh(), &d, check);
            let added = refined.vertices.len();
            let ctx = FrameContext::new(obj, self.observation(tau));
            let c = self.scene.c;
            let n = obj.rest.len();
            let (positions, doppler, light_time) = (
                Arc::make_mut(&mut out.positions),
                Arc::make_mut(&mut out.doppler),
                Arc::make_mut(&mut out.light_time),
            );
            let rgb = Arc::make_mut(&mut out.rgb_hdr);
            let total = n + added;
            positions.resize(total, DVec3::ZERO);
            doppler.resize(total, 0.0);
            light_time.resize(total, 0.0);
            out.clock.resize(total, 0.0);
            rgb.resize(total, DVec3::ZERO);
            // The added vertices in parallel, each written to its own place.
            let new = |(v, (((x, dop), (clock, light)), colour)): (&NewVertex, AddedOut<'_>)| {
                let r: DVec3 = (0..3)
                    .map(|k| obj.rest[v.corners[k] as usize] * v.weights[k])
                    .sum();
                let ((p, d, tc, l), ok) = ctx.apparent_status(obj, r, light_delay);
                (*x, *dop, *clock, *light) = (p, d, tc / c, l / c);
                // Colour is linear in each vertex's rest-frame data at a given D: interpolate the
                // corners' colours seen with this vertex's own D.
                let mut seen = obj
                    .colour
                    .observed_mix(v.corners.map(|c| c as usize), v.weights, d);
                if !obj.patterns.is_empty() {
                    seen += obj.pattern_colour(r, tc / c, d);
                }
                *colour = seen;
                usize::from(!ok)
            };
            let observation = &ctx.observation;
            if obj.motion.is_inertial() && !observation.galilean {
                // The lane kernel on the added vertices' rest points, then their colours: the
                // same values as `new` gives, bit for bit.
                let kernel = InertialKernel::new(obj, observation, c);
                let rest: Vec<DVec3> = refined
                    .vertices
                    .par_iter()
                    .with_min_len(PARALLEL_CHUNK / 4)
                    .map(|v| {
                        (0..3)
                            .map(|k| obj.rest[v.corners[k] as usize] * v.weights[k])
                            .sum()
                    })
                    .collect();
                const CHUNK: usize = PARALLEL_CHUNK / 4;
                positions[n..]
                    .par_chunks_mut(CHUNK)
                    .zip(doppler[n..].par_chunks_mut(CHUNK))
                    .zip(out.clock[n..].par_chunks_mut(CHUNK))
                    .zip(light_time[n..].par_chunks_mut(CHUNK))
                    .enumerate()
                    .for_each(|(i, (((x, dop), clock), light))| {
                        let r = &rest[i * CHUNK..i * CHUNK + x.len()];
                        kernel.fill(
                            light_delay,
                            r,
                            x,
                            Some(Relativity {
                                dop,
                                clk: clock,
                                lt: light,
                            }),
                            None,
                        );
                    });
                let (doppler, clock) = (&doppler[n..], &out.clock[n..]);
                rgb[n..]
                    .par_iter_mut()
                    .zip(&refined.vertices)
                    .enumerate()
                    .with_min_len(CHUNK)
                    .for_each(|(i, (colour, v))| {
                        let d = doppler[i];
                        let mut seen =
                            obj.colour
                                .observed_mix(v.corners.map(|c| c as usize), v.weights, d);
                        if !obj.patterns.is_empty() {
                            seen += obj.pattern_colour(rest[i], clock[i], d);
                        }
                        *colour = seen;
                    });
            } else {
                unconverged += refined
                    .vertices
                    .par_iter()
                    .zip(
                        positions[n..]
                            .par_iter_mut()
                            .zip(doppler[n..].par_iter_mut())
                            .zip(
                                out.clock[n..]
                                    .par_iter_mut()
                                    .zip(light_time[n..].par_iter_mut()),
                            )
                            .zip(rgb[n..].par_iter_mut()),
                    )
                    .with_min_len(PARALLEL_CHUNK / 4)
                    .map(new)
                    .sum::<usize>();
            }
            if obj.texture.is_some() {
                let (uvs, normals) = (
                    Arc::make_mut(out.uvs.as_mut().expect("a textured object's coordinates")),
                    Arc::make_mut(out.rest_normals.as_mut().expect("its normals")),
                );
                uvs.truncate(n);
                normals.truncate(n);
                for v in &refined.vertices {
                    let (mut uv, mut normal) = (DVec2::ZERO, DVec3::ZERO);
                    for k in 0..3 {
                        uv += uvs[v.corners[k] as usize] * v.weights[k];
                        normal += normals[v.corners[k] as usize] * v.weights[k];
                    }
                    uvs.push(uv);
                    normals.push(normal.try_normalize().unwrap_or(DVec3::Y));
                }
            }
            out.triangles = Some(Arc::new(refined.triangles));
            (added, unconverged)
        }
    }
}

/// Where an added vertex's position, D, clock, light time and colour go.
type AddedOut<'a> = (
    ((&'a mut DVec3, &'a mut f64), (&'a mut f64, &'a mut f64)),
    &'a mut DVec3,
);

/// What a frame fixes for one object: the observation and the object's origin relative to the
/// observer then.
struct FrameContext {
    observation: Observation,
    base: DVec3,
}

impl FrameContext {
    fn new(obj: &ObjectPlan, observation: Observation) -> FrameContext {
        let e = observation.event;
        FrameContext {
            observation,
            base: obj.origin + obj.beta.vector() * e.t - e.x,
        }
    }

    /// The apparent position alone of rest point r (what [`FrameContext::apparent_status`]
    /// gives, bit for bit, without the clock and the light time), and D when asked (else 1).
    #[inline]
    fn apparent_position(
        &self,
        obj: &ObjectPlan,
        r: DVec3,
        light_delay: bool,
        with_doppler: bool,
    ) -> (DVec3, f64) {
        let observer = &self.observation;
        if !obj.motion.is_inertial() {
            let ((x, d, _, _), _) = apparent_general(obj, observer, r, light_delay);
            return (x, d);
        }
        let (dir, k) = obj.contraction_axis;
        let p = self.base + (r - dir * (r.dot(dir) * k));
        if observer.galilean {
            return (p, 1.0);
        }
        let (dt, d) = emission(p, obj.beta, observer, light_delay);
        let doppler = if with_doppler {
            seen_doppler(d, obj.beta, obj.gamma, observer)
        } else {
            1.0
        };
        (seen_position(observer, dt, d), doppler)
    }

    /// The apparent data of a rest-frame point r of the object (internal units), and whether its
    /// light-cone solve converged.
    fn apparent_status(
        &self,
        obj: &ObjectPlan,
        r: DVec3,
        light_delay: bool,
    ) -> ((DVec3, f64, f64, f64), bool) {
        let observer = &self.observation;
        if !obj.motion.is_inertial() {
            return apparent_general(obj, observer, r, light_delay);
        }
        let (dir, k) = obj.contraction_axis;
        let q = r - dir * (r.dot(dir) * k);
        let v = apparent_vertex(
            self.base + q,
            -obj.beta.vector().dot(r),
            observer.event.t,
            obj.beta,
            obj.gamma,
            observer,
            light_delay,
        );
        (v, true)
    }
}

/// The apparent data of rest point `r` of an object on a general world line
/// ([`crate::kinematics::Motion`]) seen at world event `e_o`, by the bracketed light-cone solve
/// ([`crate::lightcone::retarded_time`]); and whether the solve converged.
fn apparent_general(
    obj: &ObjectPlan,
    observer: &Observation,
    r: DVec3,
    light_delay: bool,
) -> ((DVec3, f64, f64, f64), bool) {
    let e_o = observer.event;
    use crate::lightcone::{retarded_time, simultaneous_time, SolveStatus};
    let contraction = obj.contracted;
    if observer.galilean {
        let p = obj.motion.point(r, e_o.t, false);
        return ((p.position - e_o.x, 1.0, e_o.t, 0.0), true);
    }
    let world_line = |t: f64| {
        let p = obj.motion.point(r, t, contraction);
        (p.position, p.velocity)
    };
    let closed_form = match &obj.motion {
        crate::kinematics::Motion::Accelerated(h) if light_delay && contraction => {
            crate::lightcone::hyperbolic_retarded_time(h, r, e_o)
        }
        _ => None,
    };
    let solution = if let Some(t) = closed_form {
        crate::lightcone::Solution {
            t,
            status: SolveStatus::Converged,
            iterations: 0,
        }
    } else if light_delay {
        retarded_time(e_o, world_line)
    } else {
        simultaneous_time(e_o, observer.beta, world_line)
    };
    let p = obj.motion.point(r, solution.t, contraction);
    let d = p.position - e_o.x;
    let rel = observer.boost.apply(Event::new(solution.t - e_o.t, d));
    let beta_o = observer.beta;
    let (doppler, ok) = match p.beta() {
        Some(b) => {
            let dist = d.length();
            let d_factor = if dist > 0.0 {
                let n = d / dist;
                observer.boost.lorentz_factor() * beta_o.one_plus_dot_unit(n)
                    / (b.lorentz_factor() * b.one_plus_dot_unit(n))
            } else {
                observer.boost.lorentz_factor() / b.lorentz_factor()
            };
            (d_factor, solution.status == SolveStatus::Converged)
        }
        None => (0.0, false),
    };
    let light = if light_delay { rel.x.length() } else { 0.0 };
    ((rel.x, doppler, p.clock, light), ok)
}

/// [`Plan::mapper`] with the Doppler factor, as subdivision's [`crate::subdivision::Mapping`].
struct ApparentMapping<'a> {
    ctx: FrameContext,
    obj: &'a ObjectPlan,
    light_delay: bool,
    /// |w|, w the observer-frame displacement per unit of emission-time offset Δt: the spatial
    /// part of the boosted event (1, β).
    delay_coefficient: f64,
    /// 1/γ² = (1 − |β|)(1 + |β|) of the object.
    inv_gamma_sq: f64,
}

impl crate::subdivision::Mapping for ApparentMapping<'_> {
    fn map(&self, rest: DVec3) -> DVec3 {
        self.ctx
            .apparent_position(self.obj, rest, self.light_delay, false)
            .0
    }

    fn map_doppler(&self, rest: DVec3) -> (DVec3, f64) {
        self.ctx
            .apparent_position(self.obj, rest, self.light_delay, true)
    }

    /// For inertial motion the apparent position is f(r) = A P + w Δt(P), P = base + Q r the
    /// contracted world offset from the observer (‖Q‖ ≤ 1) and A, w from the observer's boost.
    /// Without light delay Δt is linear in P and f is affine (C = 0). With it,
    /// Δt = γ²(β·P − N(P)), N(P) = √((β·P)² + |P|²/γ²) a norm whose Hessian is at most 1/N in
    /// operator norm (the largest eigenvalue of ββᵀ + I/γ² is 1), so ‖D²f(r)‖ ≤ |w| γ² / N(P(r)):
    /// C = |w| γ², ρ(r) = N(P(r)), 1-Lipschitz since N(v) ≤ |v| and ‖Q‖ ≤ 1.
    fn bending_scale(&self) -> Option<f64> {
        if !self.obj.motion.is_inertial() || self.ctx.observation.galilean {
            return None;
        }
        if !self.light_delay {
            return Some(0.0);
        }
        Some(self.delay_coefficient / self.inv_gamma_sq)
    }

    fn bending_reach(&self, rest: DVec3) -> f64 {
        let (dir, k) = self.obj.contraction_axis;
        let p = self.ctx.base + (rest - dir * (rest.dot(dir) * k));
        (self.obj.beta.vector().dot(p).powi(2) + p.length_squared() * self.inv_gamma_sq).sqrt()
    }
}

/// A buffer of `n` values to overwrite: the shared one if nothing else holds it, else a new one.
fn reuse<T: Clone + Default>(buffer: &mut Arc<Vec<T>>, n: usize) -> &mut Vec<T> {
    if Arc::get_mut(buffer).is_none() {
        *buffer = Arc::new(Vec::new());
    }
    let v = Arc::get_mut(buffer).expect("unique after replacement");
    v.resize(n, T::default());
    v
}

/// The colour plan's inputs for an object: its own albedo, bands or emission, else the mesh's
/// per-vertex colours, else [`crate::shading::DEFAULT_ALBEDO`].
fn surface_input<'a>(spec: &ObjectSpec, mesh: &'a Mesh, normals: &'a [DVec3]) -> SurfaceInput<'a> {
    // A textured mesh's colours are its texture at its vertices (times the albedo).
    let uniform = (spec.albedo.is_some() && mesh.texture.is_none())
        || spec.bands.is_some()
        || mesh.colors.is_none();
    SurfaceInput {
        normals,
        albedo: if uniform && spec.bands.is_none() {
            Some(spec.albedo.unwrap_or(crate::shading::DEFAULT_ALBEDO))
        } else {
            None
        },
        bands: spec.bands,
        vertex_albedo: if uniform {
            None
        } else {
            mesh.colors.as_deref()
        },
        emission: spec.emission,
        beta: spec.beta,
    }
}

impl Plan {
    /// A colour plan of object `i` for arbitrary surface points
    /// ([`ColourPlan::observed_at`]): the same model as the object's own plan, with every basis
    /// spectrum kept whichever way its vertices face.
    pub fn point_colour_plan(&self, i: usize) -> ColourPlan {
        let spec = &self.scene.objects[i];
        let mut surface = surface_input(spec, &self.meshes[i], &[]);
        if surface.vertex_albedo.is_some() {
            surface.vertex_albedo = Some(&[]);
        }
        ColourPlan::new(
            &surface,
            &self.scene.lighting,
            &self.scene.colour,
            &self.scene.effects,
            &mut TableCache::default(),
        )
    }

    /// Whether object `i` takes its albedo from its mesh's per-vertex colours.
    pub fn colours_per_vertex(&self, i: usize) -> bool {
        surface_input(&self.scene.objects[i], &self.meshes[i], &[])
            .vertex_albedo
            .is_some()
    }
}

/// Rest-frame unit normals of an object's vertices (after scale and rotation): normals
/// transform with the inverse transpose of scale-then-rotate.
fn rest_normals(spec: &ObjectSpec, mesh: &Mesh) -> Vec<DVec3> {
    let rotation = spec.rotation();
    let smooth;
    let normals = match &mesh.normals {
        Some(n) => n,
        None => {
            smooth = mesh.smooth_normals();
            &smooth
        }
    };
    normals
        .par_iter()
        .with_min_len(PARALLEL_CHUNK)
        .map(|n| {
            (rotation * (*n / spec.scale))
                .try_normalize()
                .unwrap_or(DVec3::Y)
        })
        .collect()
}

fn plan_object(
    spec: &ObjectSpec,
    mesh: &Mesh,
    scene: &SceneDescription,
    observer: &ObserverPlan,
    cache: &mut TableCache,
) -> ObjectPlan {
    let effects = &scene.effects;
    let rotation = spec.rotation();
    let beta = spec.beta;
    let gamma = beta.lorentz_factor();
    let contraction = effects.contraction && !beta.is_zero();
    let dir = beta.direction();
    let rest: Vec<DVec3> = mesh
        .positions
        .par_iter()
        .with_min_len(PARALLEL_CHUNK)
        .map(|p| rotation * (*p * spec.scale))
        .collect();
    // The mesh's own triangles, unless a mirroring scale turns the winding inside out: then
    // counter-clockwise restored in a copy.
    let mut triangles = mesh.triangles.clone();
    if spec.scale.x * spec.scale.y * spec.scale.z < 0.0 {
        Arc::make_mut(&mut triangles)
            .iter_mut()
            .for_each(|t| t.swap(1, 2));
    }
    let normals = rest_normals(spec, mesh);
    let surface = surface_input(spec, mesh, &normals);
    let colour = ColourPlan::new(&surface, &scene.lighting, &scene.colour, effects, cache);
    let texture = match (&mesh.texture, &mesh.uvs) {
        (Some(albedo), Some(uvs)) => {
            let point = ColourPlan::new(
                &SurfaceInput {
                    normals: &[],
                    vertex_albedo: Some(&[]),
                    ..surface
                },
                &scene.lighting,
                &scene.colour,
                effects,
                cache,
            );
            let emission = mesh.emission_texture.as_ref().map(|glow| {
                let plan = ColourPlan::texel_emission(
                    &scene.lighting,
                    &scene.colour,
                    effects,
                    beta,
                    cache,
                );
                (glow.clone(), plan)
            });
            let mut plan = TexturePlan {
                albedo: albedo.clone(),
                emission,
                factor: spec.albedo.unwrap_or(DVec3::ONE),
                uvs: Arc::new(uvs.clone()),
                normals: Arc::new(normals.clone()),
                point,
                constant: None,
            };
            if plan.point.is_constant() {
                // D does not matter: bake once, at D = 1.
                let ones = vec![1.0; normals.len()];
                plan.constant = Some(Arc::new(plan.bake(
                    &triangles,
                    &plan.uvs,
                    &plan.normals,
                    &ones,
                )));
            }
            Some(plan)
        }
        _ => None,
    };
    // Each pattern's emission, seen like any emitter (lights do not light it).
    let dark = crate::scene::Lighting {
        lights: Vec::new(),
        ambient: 0.0,
    };
    let patterns: Vec<(PatternSpec, ColourPlan)> = spec
        .patterns
        .iter()
        .map(|p| {
            let surface = SurfaceInput {
                normals: &[],
                albedo: Some(DVec3::ZERO),
                bands: None,
                vertex_albedo: None,
                emission: Some(p.emission),
                beta,
            };
            (
                *p,
                ColourPlan::new(&surface, &dark, &scene.colour, effects, cache),
            )
        })
        .collect();
    let constant =
        (colour.is_constant() && patterns.is_empty()).then(|| colour.shared_rest_colors());
    let observer_inertial = match &observer.world_line {
        Motion::Inertial(o) => Some(o.beta),
        _ => None,
    };
    let static_relative = observer_inertial.is_some_and(|b| b.vector() == beta.vector())
        && !observer.galilean
        && spec.motion.is_inertial()
        && spec.patterns.is_empty();
    let accuracy = &scene.accuracy;
    let subdivided =
        accuracy.subdivide && accuracy.max_depth > 0 && !observer.galilean && !static_relative;
    let edges = if subdivided {
        MeshEdges::new(&rest, &triangles)
    } else {
        MeshEdges::default()
    };
    ObjectPlan {
        name: spec.name.clone(),
        beta,
        gamma,
        stages: ObjectStages {
            contraction,
            light_delay: effects.light_delay,
            static_relative,
        },
        origin: spec.position,
        rest,
        contraction_axis: (dir, if contraction { 1.0 - 1.0 / gamma } else { 0.0 }),
        triangles,
        edges,
        colour,
        constant,
        cached: None,
        fixed: None,
        motion: spec.motion.clone(),
        contracted: effects.contraction,
        patterns,
        texture,
    }
}

impl TexturePlan {
    /// The observed texture of a mesh of `triangles` over `uvs` with per-vertex `normals` and
    /// Doppler factors `doppler`.
    fn bake(
        &self,
        triangles: &[[u32; 3]],
        uvs: &[DVec2],
        normals: &[DVec3],
        doppler: &[f64],
    ) -> Texture {
        crate::shading::bake(
            &crate::shading::BakeInput {
                albedo: &self.albedo,
                emission: self.emission.as_ref().map(|(t, p)| (t.as_ref(), p)),
                factor: self.factor,
                uvs,
                normals,
                doppler,
                triangles,
            },
            &self.point,
        )
    }
}

/// One vertex's apparent data, internal units: (position in observer frame, D, clock, light time).
/// Inlined into the vertex loops, where what depends only on the object and the observation
/// (β̂, γ, the observer's boost) is computed once, not per vertex.
#[inline(always)]
fn apparent_vertex(
    p: DVec3,
    clock_offset: f64,
    t_o: f64,
    beta: Beta,
    gamma: f64,
    observer: &Observation,
    light_delay: bool,
) -> (DVec3, f64, f64, f64) {
    if observer.galilean {
        // The rest view has no relativity: every clock shows the world time.
        return (p, 1.0, t_o, 0.0);
    }
    let (dt, d) = emission(p, beta, observer, light_delay);
    let x = seen_position(observer, dt, d);
    let doppler = seen_doppler(d, beta, gamma, observer);
    let light = if light_delay { x.length() } else { 0.0 };
    (x, doppler, (t_o + dt) / gamma + clock_offset, light)
}

/// The emission event of a point at contracted offset `p` from the observer (not the rest
/// view): Δt from the observation and the world-frame displacement d = p + βΔt.
#[inline(always)]
fn emission(p: DVec3, beta: Beta, observer: &Observation, light_delay: bool) -> (f64, DVec3) {
    let dt = if light_delay {
        retarded_offset(p, beta)
    } else {
        simultaneous_offset(p, beta, observer.beta)
    };
    (dt, p + beta.vector() * dt)
}

/// Where the emission event (Δt, d) lies in the observer frame.
#[inline(always)]
fn seen_position(observer: &Observation, dt: f64, d: DVec3) -> DVec3 {
    observer.boost.apply(Event::new(dt, d)).x
}

/// D of light emitted at world displacement `d` from the observation by a point moving with β.
#[inline(always)]
fn seen_doppler(d: DVec3, beta: Beta, gamma: f64, observer: &Observation) -> f64 {
    let dist = d.length();
    if dist > 0.0 {
        let n = d / dist;
        observer.boost.lorentz_factor() * observer.beta.one_plus_dot_unit(n)
            / (gamma * beta.one_plus_dot_unit(n))
    } else {
        observer.boost.lorentz_factor() / gamma
    }
}

/// Vertices per block of [`InertialKernel`].
const LANES: usize = 8;

/// [`apparent_vertex`] for the original vertices of an inertial object, taken [`LANES`] at a
/// time as structure-of-arrays blocks so that the compiler keeps a block in vector registers
/// (the divisions and square roots of several vertices in one instruction). Every operation is
/// the scalar one, in the same order, so every result is the same bit for bit (tested against
/// [`apparent_vertex`]).
struct InertialKernel {
    /// Offset of the object origin from the observer at the observation time.
    base: DVec3,
    /// Contraction axis β̂ and its coefficient 1 − 1/γ (0 without contraction).
    axis: DVec3,
    axis_k: f64,
    /// The object's β, |β|/2, 1 − |β|, 1 − β², γ.
    beta: DVec3,
    beta_dir: DVec3,
    beta_half_speed: f64,
    beta_one_minus_speed: f64,
    beta_moving: bool,
    one_minus_b2: f64,
    gamma: f64,
    /// The observer's β (for D) and the boost into its frame (for positions).
    observer_beta: DVec3,
    observer_dir: DVec3,
    observer_half_speed: f64,
    observer_one_minus_speed: f64,
    observer_moving: bool,
    boosted: bool,
    boost_beta: DVec3,
    boost_gamma: f64,
    boost_longitudinal: f64,
    /// 1 − β_o·β, the denominator of [`simultaneous_offset`].
    simultaneous_denominator: f64,
    t_o: f64,
    c: f64,
}

impl InertialKernel {
    fn new(obj: &ObjectPlan, observer: &Observation, c: f64) -> InertialKernel {
        let (axis, axis_k) = obj.contraction_axis;
        let (beta, beta_o) = (obj.beta, observer.beta);
        InertialKernel {
            base: obj.origin + beta.vector() * observer.event.t - observer.event.x,
            axis,
            axis_k,
            beta: beta.vector(),
            beta_dir: beta.direction(),
            beta_half_speed: 0.5 * beta.speed(),
            beta_one_minus_speed: beta.one_minus_speed(),
            beta_moving: !beta.is_zero(),
            one_minus_b2: beta.one_minus_speed_squared(),
            gamma: obj.gamma,
            observer_beta: beta_o.vector(),
            observer_dir: beta_o.direction(),
            observer_half_speed: 0.5 * beta_o.speed(),
            observer_one_minus_speed: beta_o.one_minus_speed(),
            observer_moving: !beta_o.is_zero(),
            boosted: !observer.boost.beta().is_zero(),
            boost_beta: observer.boost.beta().vector(),
            boost_gamma: observer.boost.lorentz_factor(),
            boost_longitudinal: observer.boost.longitudinal(),
            simultaneous_denominator: 1.0 - beta_o.vector().dot(beta.vector()),
            t_o: observer.event.t,
            c,
        }
    }

    /// Fills `pos`, `dop`, `clk` and `lt` for the vertices `rest` (all of equal length): what
    /// [`compute_object`] stores, the clock and light time divided by c. Returns their bounds.
    ///
    /// With `f32_out`, also its f32 copies (every value `x as f32`), and the first vertex (index
    /// into `rest`) whose (D, clock, light time) is not finite in f32, with that value; without
    /// `rel`, only the copies of those.
    fn fill(
        &self,
        light_delay: bool,
        rest: &[DVec3],
        pos: &mut [DVec3],
        rel: Option<Relativity<'_>>,
        f32_out: Option<F32Out<'_>>,
    ) -> (PositionBounds, Option<(usize, f64)>) {
        assert!(
            rel.is_some() || f32_out.is_some(),
            "somewhere to put D, clock, light time"
        );
        match (light_delay, self.boosted) {
            (true, true) => self.fill_as::<true, true>(rest, pos, rel, f32_out),
            (true, false) => self.fill_as::<true, false>(rest, pos, rel, f32_out),
            (false, true) => self.fill_as::<false, true>(rest, pos, rel, f32_out),
            (false, false) => self.fill_as::<false, false>(rest, pos, rel, f32_out),
        }
    }

    fn fill_as<const DELAY: bool, const BOOSTED: bool>(
        &self,
        rest: &[DVec3],
        pos: &mut [DVec3],
        mut rel: Option<Relativity<'_>>,
        mut f32_out: Option<F32Out<'_>>,
    ) -> (PositionBounds, Option<(usize, f64)>) {
        let mut problem = None;
        let mut bounds = PositionBounds::default();
        let mut start = 0;
        while start < rest.len() {
            let m = LANES.min(rest.len() - start);
            let mut block = [DVec3::ZERO; LANES];
            if m == LANES {
                block.copy_from_slice(&rest[start..start + LANES]);
            } else {
                block[..m].copy_from_slice(&rest[start..start + m]);
            }
            let mut v = self.block::<DELAY, BOOSTED>(&block);
            if self.c != 1.0 {
                // Divided only where it is not by one (exactly the same then).
                for l in 0..m {
                    (v.clock[l], v.light[l]) = (v.clock[l] / self.c, v.light[l] / self.c);
                }
            }
            for l in 0..m {
                let x = DVec3::new(v.x[l], v.y[l], v.z[l]);
                pos[start + l] = x;
                bounds = bounds.with(x);
            }
            if let Some(Relativity { dop, clk, lt }) = rel.as_mut() {
                for l in 0..m {
                    (dop[start + l], clk[start + l], lt[start + l]) =
                        (v.doppler[l], v.clock[l], v.light[l]);
                }
            }
            if let Some(out) = f32_out.as_mut() {
                for l in 0..m {
                    let i = start + l;
                    out.position[i] = [v.x[l], v.y[l], v.z[l]].map(|x| x as f32);
                    let r64 = [v.doppler[l], v.clock[l], v.light[l]];
                    let r = r64.map(|x| x as f32);
                    if problem.is_none() {
                        problem = (0..3).find(|&c| !r[c].is_finite()).map(|c| (i, r64[c]));
                    }
                    out.relativity[i] = r;
                }
            }
            start += m;
        }
        (bounds, problem)
    }

    /// One block: [`apparent_vertex`] written stage by stage over the lanes (short loops
    /// over arrays, which the compiler turns into vector instructions).
    #[inline(always)]
    fn block<const DELAY: bool, const BOOSTED: bool>(&self, rest: &[DVec3; LANES]) -> Lanes {
        use std::array::from_fn;
        type L = [f64; LANES];
        let (a, b) = (self.axis, self.beta);
        let rx: L = from_fn(|l| rest[l].x);
        let ry: L = from_fn(|l| rest[l].y);
        let rz: L = from_fn(|l| rest[l].z);
        // p = base + (r − β̂ (r·β̂) k): the contracted offset from the observer.
        let s: L = from_fn(|l| (rx[l] * a.x + ry[l] * a.y + rz[l] * a.z) * self.axis_k);
        let px: L = from_fn(|l| self.base.x + (rx[l] - a.x * s[l]));
        let py: L = from_fn(|l| self.base.y + (ry[l] - a.y * s[l]));
        let pz: L = from_fn(|l| self.base.z + (rz[l] - a.z * s[l]));
        let dt: L = if DELAY {
            // retarded_offset(p, β), both branches computed, one kept.
            let p2: L = from_fn(|l| px[l] * px[l] + py[l] * py[l] + pz[l] * pz[l]);
            let pb: L = from_fn(|l| px[l] * b.x + py[l] * b.y + pz[l] * b.z);
            let root: L = from_fn(|l| (pb[l] * pb[l] + self.one_minus_b2 * p2[l]).sqrt());
            // Only the branch some lane takes is computed: a whole block usually takes one.
            let ahead_lanes = pb.iter().filter(|b| **b >= 0.0).count();
            let ahead: L = if ahead_lanes > 0 {
                from_fn(|l| -p2[l] / (pb[l] + root[l]))
            } else {
                [0.0; LANES]
            };
            let behind: L = if ahead_lanes < LANES {
                from_fn(|l| (pb[l] - root[l]) / self.one_minus_b2)
            } else {
                [0.0; LANES]
            };
            from_fn(|l| {
                if p2[l] == 0.0 {
                    0.0
                } else if pb[l] >= 0.0 {
                    ahead[l]
                } else {
                    behind[l]
                }
            })
        } else {
            let o = self.observer_beta;
            from_fn(|l| (o.x * px[l] + o.y * py[l] + o.z * pz[l]) / self.simultaneous_denominator)
        };
        let dx: L = from_fn(|l| px[l] + b.x * dt[l]);
        let dy: L = from_fn(|l| py[l] + b.y * dt[l]);
        let dz: L = from_fn(|l| pz[l] + b.z * dt[l]);
        let dist: L = from_fn(|l| (dx[l] * dx[l] + dy[l] * dy[l] + dz[l] * dz[l]).sqrt());
        let nx: L = from_fn(|l| dx[l] / dist[l]);
        let ny: L = from_fn(|l| dy[l] / dist[l]);
        let nz: L = from_fn(|l| dz[l] / dist[l]);
        // 1 + β·n̂ in the cancellation-free form of Beta::one_plus_dot_unit.
        let observer_term = one_plus_dot_lanes(
            self.observer_moving,
            self.observer_dir,
            self.observer_one_minus_speed,
            self.observer_half_speed,
            [&nx, &ny, &nz],
        );
        let object_term = one_plus_dot_lanes(
            self.beta_moving,
            self.beta_dir,
            self.beta_one_minus_speed,
            self.beta_half_speed,
            [&nx, &ny, &nz],
        );
        let seen: L =
            from_fn(|l| self.boost_gamma * observer_term[l] / (self.gamma * object_term[l]));
        let at_observer = self.boost_gamma / self.gamma;
        let (x, y, z) = if BOOSTED {
            let o = self.boost_beta;
            let f: L = from_fn(|l| {
                self.boost_longitudinal * (o.x * dx[l] + o.y * dy[l] + o.z * dz[l])
                    - self.boost_gamma * dt[l]
            });
            (
                from_fn(|l| dx[l] + f[l] * o.x),
                from_fn(|l| dy[l] + f[l] * o.y),
                from_fn(|l| dz[l] + f[l] * o.z),
            )
        } else {
            (dx, dy, dz)
        };
        let light: L = if !DELAY {
            [0.0; LANES]
        } else if BOOSTED {
            from_fn(|l| (x[l] * x[l] + y[l] * y[l] + z[l] * z[l]).sqrt())
        } else {
            dist
        };
        let clock_offset: L = from_fn(|l| -(b.x * rx[l] + b.y * ry[l] + b.z * rz[l]));
        Lanes {
            x,
            y,
            z,
            doppler: from_fn(|l| if dist[l] > 0.0 { seen[l] } else { at_observer }),
            clock: from_fn(|l| (self.t_o + dt[l]) / self.gamma + clock_offset[l]),
            light,
        }
    }
}

/// 1 + β·n̂ over the lanes of unit vectors `n`, in the cancellation-free form of
/// [`Beta::one_plus_dot_unit`] (1 when β = 0).
#[inline(always)]
fn one_plus_dot_lanes(
    moving: bool,
    dir: DVec3,
    one_minus_speed: f64,
    half_speed: f64,
    [nx, ny, nz]: [&[f64; LANES]; 3],
) -> [f64; LANES] {
    use std::array::from_fn;
    if !moving {
        return [1.0; LANES];
    }
    let sx: [f64; LANES] = from_fn(|l| dir.x + nx[l]);
    let sy: [f64; LANES] = from_fn(|l| dir.y + ny[l]);
    let sz: [f64; LANES] = from_fn(|l| dir.z + nz[l]);
    from_fn(|l| one_minus_speed + half_speed * (sx[l] * sx[l] + sy[l] * sy[l] + sz[l] * sz[l]))
}

/// The f32 copies in chunks of [`PARALLEL_CHUNK`] vertices.
fn f32_chunks(w: &mut F32Vertices) -> Vec<F32Out<'_>> {
    w.position
        .par_chunks_mut(PARALLEL_CHUNK)
        .zip(w.relativity.par_chunks_mut(PARALLEL_CHUNK))
        .map(|(position, relativity)| F32Out {
            position,
            relativity,
        })
        .collect()
}

/// Where [`InertialKernel::fill`] puts D, the clock reading and the light time in f64.
struct Relativity<'a> {
    dop: &'a mut [f64],
    clk: &'a mut [f64],
    lt: &'a mut [f64],
}

/// Where [`InertialKernel::fill`] puts the f32 copies ([`F32Vertices`]) of the vertices it fills.
struct F32Out<'a> {
    position: &'a mut [[f32; 3]],
    relativity: &'a mut [[f32; 3]],
}

/// One block of [`InertialKernel`] results, structure of arrays.
#[derive(Default)]
struct Lanes {
    x: [f64; LANES],
    y: [f64; LANES],
    z: [f64; LANES],
    doppler: [f64; LANES],
    clock: [f64; LANES],
    light: [f64; LANES],
}

/// Computes every original vertex of `obj` at observer time `tau`; returns how many general
/// light-cone solves did not converge.
fn compute_object(
    obj: &ObjectPlan,
    observer: &Observation,
    effects: &Effects,
    c: f64,
    f32_vertices: bool,
    out: &mut ObjectFrame,
    times: &mut StageTimes,
) -> usize {
    let started = Instant::now();
    let (t_o, x_o) = (observer.event.t, observer.event.x);
    // Offset of the object origin from the observer at the observation time.
    let base = obj.origin + obj.beta.vector() * t_o - x_o;
    let n = obj.rest.len();
    let (dir, k) = obj.contraction_axis;
    let light_delay = effects.light_delay;
    let general = !obj.motion.is_inertial();
    out.triangles = None;
    let kernel = (!general && !observer.galilean).then(|| InertialKernel::new(obj, observer, c));
    // The f32 copies are filled by the lane kernel only. They replace the f64 relativity
    // buffers of an object whose colour and shape cannot depend on them.
    let f32_len = if f32_vertices && kernel.is_some() {
        n
    } else {
        0
    };
    let f32_only = f32_len > 0
        && obj.constant.is_some()
        && obj.patterns.is_empty()
        && obj.texture.is_none()
        && obj.edges.is_empty();
    let f64_len = if f32_only { 0 } else { n };
    out.clock.resize(f64_len, 0.0);
    let (positions, doppler, light_time, clock) = (
        reuse(&mut out.positions, n),
        reuse(&mut out.doppler, f64_len),
        reuse(&mut out.light_time, f64_len),
        &mut out.clock,
    );
    let written = &mut out.f32_vertices;
    written.position.resize(f32_len, [0.0; 3]);
    written.relativity.resize(f32_len, [0.0; 3]);
    let fill = |start: usize,
                pos: &mut [DVec3],
                rel: Option<Relativity<'_>>,
                f32_out: Option<F32Out<'_>>|
     -> (usize, PositionBounds, Option<(usize, f64)>) {
        let rest = &obj.rest[start..start + pos.len()];
        if let Some(kernel) = &kernel {
            let (bounds, problem) = kernel.fill(light_delay, rest, pos, rel, f32_out);
            return (0, bounds, problem.map(|(i, x)| (start + i, x)));
        }
        let Relativity { dop, clk, lt } = rel.expect("f64 buffers without the lane kernel");
        let mut failed = 0;
        let mut bounds = PositionBounds::default();
        for (j, &r) in rest.iter().enumerate() {
            let (x, d, tc, l) = if general {
                let (v, ok) = apparent_general(obj, observer, r, light_delay);
                failed += usize::from(!ok);
                v
            } else {
                // The rest view: no relativity.
                apparent_vertex(
                    base + (r - dir * (r.dot(dir) * k)),
                    -obj.beta.vector().dot(r),
                    t_o,
                    obj.beta,
                    obj.gamma,
                    observer,
                    light_delay,
                )
            };
            pos[j] = x;
            bounds = bounds.with(x);
            dop[j] = d;
            clk[j] = tc / c;
            lt[j] = l / c;
        }
        (failed, bounds, None)
    };
    type Part = (usize, PositionBounds, Option<(usize, f64)>);
    let merge = |a: Part, b: Part| (a.0 + b.0, a.1.union(b.1), a.2.or(b.2));
    let none = || (0, PositionBounds::default(), None);
    let (failed, bounds, problem) = if n <= PARALLEL_CHUNK {
        let rel = (!f32_only).then_some(Relativity {
            dop: doppler,
            clk: clock,
            lt: light_time,
        });
        let f32_out = (f32_len > 0).then_some(F32Out {
            position: &mut written.position,
            relativity: &mut written.relativity,
        });
        fill(0, positions, rel, f32_out)
    } else if f32_only {
        positions
            .par_chunks_mut(PARALLEL_CHUNK)
            .zip(f32_chunks(written))
            .enumerate()
            .map(|(k, (pos, f32_out))| fill(k * PARALLEL_CHUNK, pos, None, Some(f32_out)))
            .reduce(none, merge)
    } else {
        let originals = positions
            .par_chunks_mut(PARALLEL_CHUNK)
            .zip(doppler.par_chunks_mut(PARALLEL_CHUNK))
            .zip(clock.par_chunks_mut(PARALLEL_CHUNK))
            .zip(light_time.par_chunks_mut(PARALLEL_CHUNK))
            .enumerate()
            .map(|(k, (((pos, dop), clk), lt))| (k, pos, Relativity { dop, clk, lt }));
        if f32_len > 0 {
            originals
                .zip(f32_chunks(written))
                .map(|((k, pos, rel), f32_out)| {
                    fill(k * PARALLEL_CHUNK, pos, Some(rel), Some(f32_out))
                })
                .reduce(none, merge)
        } else {
            originals
                .map(|(k, pos, rel)| fill(k * PARALLEL_CHUNK, pos, Some(rel), None))
                .reduce(none, merge)
        }
    };
    written.relativity_problem = problem;
    out.original_bounds = bounds;
    let solved = Instant::now();
    times.solve += solved - started;
    match &obj.constant {
        Some(rgb) => {
            out.rgb_hdr = rgb.clone();
        }
        None => {
            let doppler: &[f64] = &out.doppler;
            let clock: &[f64] = &out.clock;
            let rgb = reuse(&mut out.rgb_hdr, n);
            let shade = |start: usize, rgb: &mut [DVec3]| {
                for (j, out) in rgb.iter_mut().enumerate() {
                    let v = start + j;
                    let mut c = obj.colour.observed(v, doppler[v]);
                    if !obj.patterns.is_empty() {
                        c += obj.pattern_colour(obj.rest[v], clock[v], doppler[v]);
                    }
                    *out = c;
                }
            };
            if n <= PARALLEL_CHUNK {
                shade(0, rgb);
            } else {
                rgb.par_chunks_mut(PARALLEL_CHUNK)
                    .enumerate()
                    .for_each(|(k, r)| shade(k * PARALLEL_CHUNK, r));
            }
        }
    }
    times.colour += solved.elapsed();
    failed
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::subdivision::{decide, Mapping};

    /// Meshes keep smooth normals.
    const SMOOTH: PlanOptions = PlanOptions { crease_deg: None };

    /// A plan of one builtin object (doppler colour off, so only geometry decides).
    fn one_object(
        mesh: &str,
        segments: u32,
        position: DVec3,
        velocity: DVec3,
        observer: DVec3,
    ) -> Plan {
        let text = format!(
            "[time]\nframes = 3\nend = 4.0\n[observer]\nvelocity = {:?}\nfov_deg = 70.0\n\
             [effects]\ndoppler = false\nsearchlight = false\n\
             [accuracy]\ntolerance_px = 0.25\n\
             [[object]]\nname = \"o\"\nmesh = \"builtin:{mesh}\"\nsegments = {segments}\nscale = 2.0\n\
             position = {:?}\nvelocity = {:?}\n",
            observer.to_array(),
            position.to_array(),
            velocity.to_array()
        );
        let desc = crate::scene::parse(&text, "test.toml").unwrap();
        let shape = crate::mesh::Builtin::from_name(mesh).unwrap();
        Plan::try_with(desc, vec![shape.mesh(segments).unwrap()], &SMOOTH).unwrap()
    }

    /// The lane kernel gives every original vertex exactly (bit for bit) what the scalar
    /// [`apparent_vertex`] gives, for objects and observers at rest and moving, with and without
    /// light delay, at vertices that coincide with the observer and at large distances.
    #[test]
    fn lane_kernel_is_the_scalar_kernel_bit_for_bit() {
        let cases = [
            (DVec3::new(0.9, 0.0, 0.1), DVec3::ZERO),
            (DVec3::new(-0.3, 0.5, -0.7), DVec3::new(0.2, -0.4, 0.1)),
            (DVec3::ZERO, DVec3::new(0.0, 0.0, -0.95)),
            (DVec3::new(0.0, 0.0, 0.999_999), DVec3::new(0.6, 0.0, 0.0)),
            (DVec3::ZERO, DVec3::ZERO),
        ];
        for (velocity, observer) in cases {
            let plan = one_object(
                "sphere",
                24,
                DVec3::new(-2.0, 1.0, -9.0),
                velocity,
                observer,
            );
            let obj = &plan.objects[0];
            for tau in [-3.0, 0.0, 2.5] {
                let o = plan.observer.at(tau);
                let base = InertialKernel::new(obj, &o, plan.scene.c).base;
                // The mesh, far and near points, and (without contraction) the observer's own
                // position: p = 0 there.
                let mut rest = obj.rest.clone();
                rest.extend([DVec3::new(3e7, -2e7, 1e6), DVec3::splat(1e-9)]);
                if velocity == DVec3::ZERO {
                    rest.push(-base);
                }
                let n = rest.len();
                // The scene's c, and another: clock and light time are divided by it.
                // A c so small that clock and light time overflow f32: the first vertex where
                // one does is reported with its value.
                for (delay, c) in [
                    (true, plan.scene.c),
                    (false, plan.scene.c),
                    (true, 3.0),
                    (true, 1e-300),
                ] {
                    let kernel = InertialKernel::new(obj, &o, c);
                    let (mut pos, mut dop, mut clk, mut lt) = (
                        vec![DVec3::NAN; n],
                        vec![0.0; n],
                        vec![0.0; n],
                        vec![0.0; n],
                    );
                    let (mut p32, mut r32) = (vec![[f32::NAN; 3]; n], vec![[f32::NAN; 3]; n]);
                    let f32_out = F32Out {
                        position: &mut p32,
                        relativity: &mut r32,
                    };
                    let rel = Relativity {
                        dop: &mut dop,
                        clk: &mut clk,
                        lt: &mut lt,
                    };
                    let (bounds, problem) =
                        kernel.fill(delay, &rest, &mut pos, Some(rel), Some(f32_out));
                    let mut expected_problem = None;
                    let mut expected = PositionBounds::default();
                    let (dir, k) = obj.contraction_axis;
                    for (i, &r) in rest.iter().enumerate() {
                        let (x, d, tc, l) = apparent_vertex(
                            base + (r - dir * (r.dot(dir) * k)),
                            -obj.beta.vector().dot(r),
                            o.event.t,
                            obj.beta,
                            obj.gamma,
                            &o,
                            delay,
                        );
                        expected = expected.with(x);
                        let got = [pos[i].x, pos[i].y, pos[i].z, dop[i], clk[i], lt[i]];
                        let want = [x.x, x.y, x.z, d, tc / c, l / c];
                        assert_eq!(
                            got.map(f64::to_bits),
                            want.map(f64::to_bits),
                            "vertex {i} of {n}, β {velocity}, observer {observer}, τ {tau}, \
                             delay {delay}, c {c}: {got:?} against {want:?}"
                        );
                        let got32: Vec<u32> = [p32[i], r32[i]]
                            .concat()
                            .iter()
                            .map(|x| x.to_bits())
                            .collect();
                        assert_eq!(got32, want.map(|x| (x as f32).to_bits()), "vertex {i}");
                        if expected_problem.is_none() {
                            expected_problem = want[3..]
                                .iter()
                                .find(|x| !(**x as f32).is_finite())
                                .map(|x| (i, *x));
                        }
                    }
                    assert_eq!(format!("{bounds:?}"), format!("{expected:?}"));
                    assert_eq!(problem, expected_problem);
                    assert_eq!(problem.is_some(), c < 1e-100, "c {c}");
                }
            }
        }
    }

    /// The same mapping without its bending bound: every edge and face is tested exactly.
    struct Unbounded<'a>(ApparentMapping<'a>);

    impl Mapping for Unbounded<'_> {
        fn map(&self, rest: DVec3) -> DVec3 {
            self.0.map(rest)
        }
        fn map_doppler(&self, rest: DVec3) -> (DVec3, f64) {
            self.0.map_doppler(rest)
        }
    }

    /// Builtin, segments, position, velocity, observer velocity.
    type Case = (&'static str, u32, [f64; 3], [f64; 3], [f64; 3]);

    const CASES: [Case; 4] = [
        ("cube", 3, [2.0, 0.0, -6.0], [0.9, 0.0, 0.0], [0.0; 3]),
        (
            "sphere",
            24,
            [-3.0, 1.0, -5.0],
            [0.6, 0.0, 0.7],
            [0.0, 0.0, -0.5],
        ),
        (
            "plane",
            8,
            [0.0, -1.5, -4.0],
            [0.0, 0.0, 0.99],
            [0.3, 0.0, 0.0],
        ),
        (
            "cylinder",
            16,
            [1.0, 0.0, -3.0],
            [-0.999, 0.0, 0.0],
            [0.0; 3],
        ),
    ];

    fn case_plan((mesh, segments, position, velocity, observer): Case) -> (&'static str, Plan) {
        let plan = one_object(
            mesh,
            segments,
            DVec3::from(position),
            DVec3::from(velocity),
            DVec3::from(observer),
        );
        (mesh, plan)
    }

    #[test]
    fn original_bounds_are_the_bounds_of_the_original_vertices() {
        // Moving (parallel solve) and static relative to the observer (cached), subdivided.
        for velocity in [DVec3::new(0.9, 0.0, 0.1), DVec3::ZERO] {
            let plan = one_object(
                "sphere",
                96,
                DVec3::new(-2.0, 0.5, -8.0),
                velocity,
                DVec3::ZERO,
            );
            let n = plan.objects[0].vertex_count();
            assert!(n > PARALLEL_CHUNK, "more than one parallel chunk");
            for k in 0..3 {
                let f = plan.frame(k);
                let o = &f.objects[0];
                let expected = o.positions[..n].iter().fold(
                    (DVec3::INFINITY, DVec3::NEG_INFINITY),
                    |(lo, hi), p| {
                        (
                            DVec3::new(lo.x.min(p.x), lo.y.min(p.y), lo.z.min(p.z)),
                            DVec3::new(hi.x.max(p.x), hi.y.max(p.y), hi.z.max(p.z)),
                        )
                    },
                );
                assert_eq!((o.original_bounds.min, o.original_bounds.max), expected);
                assert!(o.original_bounds.finite);
            }
        }
    }

    #[test]
    fn bending_bound_covers_every_edge_midpoint() {
        for case in CASES {
            let (mesh, plan) = case_plan(case);
            let obj = &plan.objects[0];
            for k in 0..3 {
                let tau = plan.scene.time.observer_time(k);
                let map = plan.apparent_mapping(obj, tau);
                let c = map.bending_scale().unwrap();
                let rest = obj.rest_positions();
                for t in obj.triangles() {
                    for s in 0..3 {
                        let (a, b) = (rest[t[s] as usize], rest[t[(s + 1) % 3] as usize]);
                        let reach =
                            0.5 * (map.bending_reach(a) + map.bending_reach(b) - a.distance(b));
                        if reach <= 0.0 {
                            continue;
                        }
                        let bound = c / reach * a.distance_squared(b) / 8.0;
                        let chord = 0.5 * (map.map(a) + map.map(b));
                        let deviation = map.map(0.5 * (a + b)).distance(chord);
                        assert!(
                            deviation <= bound * (1.0 + 1e-9) + 1e-12,
                            "{mesh}: deviation {deviation} > bound {bound}"
                        );
                    }
                }
            }
        }
    }

    /// Calls `f(case, frame, object, its seen vertices, the bounded mapping, the same mapping
    /// without its bound, the options)` for three frames of every case.
    fn with_bound_cases(
        mut f: impl FnMut(
            &str,
            u32,
            &ObjectPlan,
            &[DVec3],
            &ApparentMapping<'_>,
            &Unbounded<'_>,
            &SubdivisionOptions,
        ),
    ) {
        for case in CASES {
            let (mesh, plan) = case_plan(case);
            let obj = &plan.objects[0];
            let options = plan.subdivision_options().unwrap();
            for k in 0..3 {
                let tau = plan.scene.time.observer_time(k);
                let frame = plan.frame(k);
                let seen = &frame.objects[0].positions[..obj.vertex_count()];
                let bounded = plan.apparent_mapping(obj, tau);
                let exact = Unbounded(plan.apparent_mapping(obj, tau));
                f(mesh, k, obj, seen, &bounded, &exact, &options);
            }
        }
    }

    #[test]
    fn decisions_with_the_bound_equal_the_exact_decisions() {
        let mut split = 0;
        with_bound_cases(|mesh, k, obj, seen, bounded, exact, options| {
            let a = decide(
                obj.rest_mesh(),
                seen,
                None,
                bounded,
                options,
                &mut (1 << 24),
            );
            let b = decide(obj.rest_mesh(), seen, None, exact, options, &mut (1 << 24));
            assert_eq!(a, b, "{mesh}, frame {k}");
            split += b.map_or(0, |d| d.new_points());
        });
        // The cases do need points: a bound that skipped them would fail above.
        assert!(split > 50, "{split}");
    }

    #[test]
    fn interior_checks_with_the_bound_equal_the_exact_checks() {
        use crate::subdivision::{build, InteriorCheck};
        let mut added = 0;
        with_bound_cases(|mesh, k, obj, seen, bounded, exact, options| {
            let Ok(d) = decide(
                obj.rest_mesh(),
                seen,
                None,
                bounded,
                options,
                &mut (1 << 24),
            ) else {
                return;
            };
            let (tolerance, rounds) = (options.tolerance, 6);
            let with_bound = InteriorCheck {
                map: bounded,
                tolerance,
                rounds,
            };
            let without = InteriorCheck {
                map: exact,
                tolerance,
                rounds,
            };
            let a = build(obj.rest_mesh(), &d, Some(&with_bound));
            let b = build(obj.rest_mesh(), &d, Some(&without));
            assert_eq!(a, b, "{mesh}, frame {k}");
            added += a.vertices.len();
        });
        assert!(added > 50, "{added}");
    }

    #[test]
    fn an_added_vertex_s_colour_is_its_corners_seen_separately_bit_for_bit() {
        // Lit, Doppler on, compressed shift and not; the bands model; D below, at and above 1
        // and outside the tables.
        for (colour, extra) in [
            ("", ""),
            ("[colour]\nshift_compress = 2.0\n", ""),
            ("[colour]\nmodel = \"bands\"\n", ""),
            ("", "bands = [0.1, 0.2, 0.4, 0.6, 0.9]\n"),
        ] {
            let text = format!(
                "[[light]]\ndirection = [0.3, 1.0, 0.5]\nspectrum = {{ blackbody_k = 5800 }}\n\
                 [ambient]\nintensity = 0.2\n{colour}\
                 [[object]]\nname = \"o\"\nmesh = \"builtin:sphere\"\nsegments = 12\n{extra}\
                 velocity = [0.5, 0.0, 0.3]\n"
            );
            let desc = crate::scene::parse(&text, "test.toml").unwrap();
            let mesh = crate::mesh::Builtin::Sphere.mesh(12).unwrap();
            let plan = Plan::try_new(desc, vec![mesh]).unwrap();
            let c = plan.objects[0].colour();
            let n = plan.objects[0].vertex_count();
            let mut x = 0.618_033_988_7f64;
            let mut next = || {
                x = (x * 997.0 + 0.314_159).fract();
                x
            };
            for d in [0.05, 0.5, 0.999_999, 1.0, 1.7, 40.0, 1e9] {
                for _ in 0..20 {
                    let corners = [0, 1, 2].map(|_| (next() * n as f64) as usize % n);
                    let (a, b) = (next(), next());
                    let weights = [1.0 - a, a * (1.0 - b), a * b];
                    let separate = (0..3).fold(DVec3::ZERO, |sum, k| {
                        sum + c.observed(corners[k], d) * weights[k]
                    });
                    let mixed = c.observed_mix(corners, weights, d);
                    assert_eq!(
                        mixed.to_array().map(f64::to_bits),
                        separate.to_array().map(f64::to_bits),
                        "{colour}{extra} D = {d}: {mixed:?} against {separate:?}"
                    );
                }
            }
        }
    }

    fn parsed(body: &str) -> SceneDescription {
        crate::scene::parse(body, "test.toml").unwrap()
    }

    #[test]
    fn try_new_refuses_a_wrong_mesh_count() {
        let desc = parsed("[[object]]\nname = \"a\"\nmesh = \"builtin:cube\"\n");
        let e = Plan::try_new(desc, Vec::new()).unwrap_err();
        assert_eq!(
            e,
            PlanError::MeshCount {
                objects: 1,
                meshes: 0
            }
        );
        assert_eq!(e.object(), None);
    }

    #[test]
    fn try_new_names_the_object_whose_mesh_is_invalid() {
        let desc = parsed(
            "[[object]]\nname = \"a\"\nmesh = \"builtin:cube\"\n\
             [[object]]\nname = \"b\"\nmesh = \"builtin:cube\"\n",
        );
        let cube = crate::mesh::Builtin::Cube.mesh(1).unwrap();
        let mut bad = cube.clone();
        bad.positions[3].y = f64::NAN;
        let e = Plan::try_new(desc, vec![cube, bad]).unwrap_err();
        assert_eq!(e.object(), Some((1, "b")));
        assert!(matches!(
            e,
            PlanError::Mesh {
                error: crate::mesh::MeshError::NonFiniteVertex { index: 3, .. },
                ..
            }
        ));
        assert!(e.to_string().starts_with("object \"b\": vertex 3"), "{e}");
        assert!(e.detail().starts_with("vertex 3"), "{}", e.detail());
    }

    #[test]
    fn try_new_refuses_a_body_longer_than_its_rindler_distance() {
        // Proper acceleration 0.5 (c = 1): the horizon lies 2 behind the origin; a cube of side
        // 2 scaled by 3 reaches 3 behind it.
        let desc = parsed(
            "[[object]]\nname = \"train\"\nmesh = \"builtin:cube\"\nscale = 3.0\n\
             motion = { kind = \"accelerated\", acceleration = [0.0, 0.0, -0.5] }\n",
        );
        let cube = crate::mesh::Builtin::Cube.mesh(1).unwrap();
        match Plan::try_new(desc.clone(), vec![cube.clone()]).unwrap_err() {
            PlanError::BeyondHorizon { depth, horizon, .. } => {
                assert!((depth - 3.0).abs() < 1e-12, "{depth}");
                assert!((horizon - 2.0).abs() < 1e-12, "{horizon}");
            }
            other => panic!("{other}"),
        }
        let mut short = desc;
        short.objects[0].scale = DVec3::splat(0.5);
        assert!(Plan::try_new(short, vec![cube]).is_ok());
    }

    #[test]
    fn try_new_reports_dropped_triangles_and_creases_by_default() {
        let desc = parsed("[[object]]\nname = \"a\"\nmesh = \"builtin:cube\"\n");
        let mut cube = crate::mesh::Builtin::Cube.mesh(1).unwrap();
        Arc::make_mut(&mut cube.triangles).push([0, 0, 1]);
        let plan = Plan::try_new(desc.clone(), vec![cube.clone()]).unwrap();
        assert_eq!(plan.mesh_reports()[0].dropped_degenerate, 1);
        // Flat faces: 6 faces × 4 corners.
        assert_eq!(plan.mesh(0).vertex_count(), 24);
        let smooth = Plan::try_with(desc, vec![cube], &SMOOTH).unwrap();
        assert_eq!(smooth.mesh(0).vertex_count(), 8);
        assert!(smooth.mesh(0).normals.is_none());
    }
}
