//! The plan: a scene and its meshes validated against each other ([`Plan::try_new`]), prepared
//! once per object, and the per-frame entry points that compute the original vertices.

use super::lighting::{bodies_of, LightField};
use super::object::{plan_object, rest_normals};
use super::solve::compute_object;
use super::spin::turned_normals;
use super::FrameOutputs;
use super::{
    Frame, ObjectFrame, ObjectPlan, Observation, ObserverPlan, StageTimes, PARALLEL_CHUNK,
};
use crate::kinematics::Event;
use crate::mesh::{Mesh, MeshReport, Texture};
use crate::scene::{Effects, ObjectSpec, SceneDescription, Topology};
use crate::shading::TableCache;
use crate::subdivision::Decisions;
use glam::DVec3;
use rayon::prelude::*;
use std::sync::Arc;
use std::time::Instant;

/// How far a Born-rigid accelerated object's mesh reaches behind its Rindler horizon, if it does:
/// a body under uniform proper acceleration α must lie wholly ahead of the horizon, a distance
/// 1/α behind its reference point along the acceleration (c = 1). Returns (depth, horizon), both
/// as distances behind the origin.
pub(super) fn beyond_horizon(spec: &ObjectSpec, mesh: &Mesh) -> Option<(f64, f64)> {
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
    /// A spinning object's farthest point from its axis would move at or faster than light.
    #[error(
        "object {}: its spin would move its farthest point from the axis ({distance} from it, \
         period {period}) at {speed:.6}c, at or beyond the speed of light: every point of a \
         turning body must stay below c (lengthen the period or shrink the body)",
        crate::scene::quoted(name)
    )]
    SpinTooFast {
        /// Index of the object in the scene.
        object: usize,
        /// Its name.
        name: String,
        /// The speed of that point, a fraction of c.
        speed: f64,
        /// Its distance from the axis (scene length units).
        distance: f64,
        /// The spin period (scene time units).
        period: f64,
    },
    /// Keyed orientations that would move a point of the body at or faster than light.
    #[error(
        "object {}: its rotation_keys from {from} to {to} would turn its farthest point at \
         {speed:.6}c, at or beyond the speed of light: every point of a turning body must stay \
         below c (space those keys further apart)",
        crate::scene::quoted(name)
    )]
    KeysTooFast {
        /// Index of the object in the scene.
        object: usize,
        /// Its name.
        name: String,
        /// The speed of that point, a fraction of c.
        speed: f64,
        /// The key interval (origin proper time, scene time units).
        from: f64,
        /// Its end.
        to: f64,
    },
    /// A spinning object in a scene with `contraction` or `light_delay` off.
    #[error(
        "object {}: spin needs the contraction and light_delay effects on (a turning body is \
         drawn only as light really shows it)",
        crate::scene::quoted(name)
    )]
    SpinNeedsEffects {
        /// Index of the object in the scene.
        object: usize,
        /// Its name.
        name: String,
    },
    /// A shape animation that would move a vertex at or faster than light between two keys.
    #[error(
        "object {}: its shape animation from {from} to {to} would move vertex {vertex} at \
         {speed:.6}c, at or beyond the speed of light: every point of a body must stay below c \
         (space those keys further apart)",
        crate::scene::quoted(name)
    )]
    MorphTooFast {
        /// Index of the object in the scene.
        object: usize,
        /// Its name.
        name: String,
        /// The vertex (in the mesh file's order of positions).
        vertex: usize,
        /// Its speed, a fraction of c.
        speed: f64,
        /// The key interval (the object's proper time, scene time units).
        from: f64,
        /// Its end.
        to: f64,
    },
    /// A shape animation (morph targets) where relexport cannot follow it.
    #[error(
        "object {}: its mesh has a shape animation (morph targets), which relexport follows \
         only {needs}",
        crate::scene::quoted(name)
    )]
    MorphUnsupported {
        /// Index of the object in the scene.
        object: usize,
        /// Its name.
        name: String,
        /// What it needs.
        needs: &'static str,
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

/// The lowest â·x a point at rest offset `r` reaches as the body turns: exact on a steady spin's
/// circle, the sphere |x| = |r| for keys.
fn lowest_height(turn: &crate::kinematics::Turn, r: DVec3, a: DVec3) -> f64 {
    match turn {
        crate::kinematics::Turn::Steady(s) => {
            let centre = s.axis * s.axis.dot(r);
            let radius = (r - centre).length();
            a.dot(centre) - radius * (a - s.axis * a.dot(s.axis)).length()
        }
        _ => -r.length(),
    }
}

/// Refuses a shape animation relexport cannot follow: on a body that also turns, on a world line
/// other than inertial, with the effects off, or with a key interval where some vertex moves at
/// c or faster in the rest frame.
fn check_morph(
    object: usize,
    spec: &crate::scene::ObjectSpec,
    scene: &SceneDescription,
    morph: &crate::mesh::MorphTargets,
    mesh: &Mesh,
) -> Result<(), PlanError> {
    let unsupported = |needs| PlanError::MorphUnsupported {
        object,
        name: spec.name.clone(),
        needs,
    };
    if spec.turn(scene.c).is_some() {
        return Err(unsupported(
            "on a body that does not also turn (remove spin or rotation_keys)",
        ));
    }
    if !spec.motion.is_inertial() {
        return Err(unsupported("on an inertial world line"));
    }
    if !(scene.effects.contraction && scene.effects.light_delay) {
        return Err(unsupported(
            "with the contraction and light_delay effects on",
        ));
    }
    // Rest-frame velocities of each vertex per key interval (scene units: length per time).
    let rotation = spec.rotation();
    let mut fastest = (0.0, 0, 0);
    for k in 0..morph.times.len().saturating_sub(1) {
        let span = (morph.times[k + 1] - morph.times[k]) * scene.c;
        for v in 0..mesh.positions.len() {
            let moved = (0..morph.target_count()).fold(DVec3::ZERO, |acc, i| {
                acc + morph.displacements[i][v] * (morph.weights[k + 1][i] - morph.weights[k][i])
            });
            let speed = (rotation * (moved * spec.scale)).length() / span;
            if speed.is_nan() || speed > fastest.0 {
                fastest = (speed, v, k);
            }
        }
    }
    let (speed, vertex, k) = fastest;
    if speed.is_nan() || speed >= 1.0 {
        return Err(PlanError::MorphTooFast {
            object,
            name: spec.name.clone(),
            vertex,
            speed,
            from: morph.times[k],
            to: morph.times[k + 1],
        });
    }
    Ok(())
}

impl PlanError {
    /// The object at fault (its index in the scene and its name), if one is.
    pub fn object(&self) -> Option<(usize, &str)> {
        match self {
            PlanError::MeshCount { .. } => None,
            PlanError::Mesh { object, name, .. }
            | PlanError::TooLarge { object, name, .. }
            | PlanError::BeyondHorizon { object, name, .. }
            | PlanError::SpinTooFast { object, name, .. }
            | PlanError::KeysTooFast { object, name, .. }
            | PlanError::MorphTooFast { object, name, .. }
            | PlanError::MorphUnsupported { object, name, .. }
            | PlanError::SpinNeedsEffects { object, name, .. } => Some((*object, name)),
        }
    }

    /// The message without the object's name (for callers that name the object themselves).
    pub fn detail(&self) -> String {
        let full = self.to_string();
        match self {
            PlanError::MeshCount { .. } => full,
            PlanError::Mesh { name, .. }
            | PlanError::TooLarge { name, .. }
            | PlanError::BeyondHorizon { name, .. }
            | PlanError::SpinTooFast { name, .. }
            | PlanError::KeysTooFast { name, .. }
            | PlanError::MorphTooFast { name, .. }
            | PlanError::MorphUnsupported { name, .. }
            | PlanError::SpinNeedsEffects { name, .. } => full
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
    pub(super) meshes: Vec<Mesh>,
    /// With fixed topology: how much the tolerance was loosened to fit the budget.
    pub(super) fixed_coarsening: f64,
    /// What validation changed in each mesh.
    pub(super) reports: Vec<MeshReport>,
    /// The lights of objects lit point by point, and the bodies that shade them.
    pub(super) lights: Option<Arc<LightField>>,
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
            if let Some(turn) = spec.turn(scene.c) {
                let effects = &scene.effects;
                if !(effects.contraction && effects.light_delay) {
                    return Err(PlanError::SpinNeedsEffects {
                        object,
                        name: spec.name.clone(),
                    });
                }
                // The fastest point, and when (a key interval; all the time for a spin): on an
                // accelerated body, against the light speed 1 + α â·x of the comoving frame at
                // the lowest height its turn takes it to.
                let carrier = spec.motion.carrier();
                let (speed, from, to, distance) = mesh
                    .positions
                    .iter()
                    .map(|p| {
                        let r = rotation * (*p * spec.scale);
                        let (speed, from, to) = turn.fastest(r);
                        let local = carrier.map_or(1.0, |(a, alpha)| {
                            (1.0 + alpha * lowest_height(&turn, r, a)).min(1.0)
                        });
                        let speed = if local > 0.0 {
                            speed / local
                        } else {
                            f64::INFINITY
                        };
                        (speed, from, to, r)
                    })
                    .fold(
                        (0.0, 0.0, 0.0, DVec3::ZERO),
                        |a, b| if b.0 > a.0 { b } else { a },
                    );
                if speed.is_nan() || speed >= 1.0 {
                    let name = spec.name.clone();
                    return Err(match (&spec.spin, &turn) {
                        (Some(s), crate::kinematics::Turn::Steady(spin)) => {
                            PlanError::SpinTooFast {
                                object,
                                name,
                                speed,
                                distance: (distance - spin.axis * distance.dot(spin.axis)).length(),
                                period: s.period,
                            }
                        }
                        _ => PlanError::KeysTooFast {
                            object,
                            name,
                            speed,
                            from: from / scene.c,
                            to: to / scene.c,
                        },
                    });
                }
            }
            if let Some(morph) = &mesh.morph {
                check_morph(object, spec, &scene, morph, &mesh)?;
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
            shadows: false,
        };
        Plan::build(scene, self.meshes(), true)
    }

    pub(super) fn build(scene: SceneDescription, meshes: Vec<Mesh>, galilean: bool) -> Plan {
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
            .enumerate()
            .map(|(i, (spec, mesh))| plan_object(i, spec, mesh, &scene, &observer, &mut cache))
            .collect();
        let reference = scene.time.observer_time(0);
        for obj in &mut objects {
            if obj.stages.static_relative {
                let mut f = ObjectFrame::default();
                let times = &mut StageTimes::default();
                compute_object(
                    obj,
                    (&observer.at(reference * scene.c), None),
                    &scene.effects,
                    scene.c,
                    FrameOutputs::DEFAULT,
                    &mut f,
                    times,
                );
                obj.cached = Some((reference, f));
            }
        }
        let lights = objects.iter().any(|o| o.lit.is_some()).then(|| {
            let casts = meshes.iter().map(|m| m.morph.is_none()).collect();
            Arc::new(LightField::new(
                &scene,
                &objects,
                |i| rest_normals(&scene.objects[i], &meshes[i]),
                casts,
                galilean,
            ))
        });
        let mut plan = Plan {
            scene,
            observer,
            objects,
            reports: vec![MeshReport::default(); meshes.len()],
            meshes,
            fixed_coarsening: 1.0,
            lights,
        };
        if plan.scene.accuracy.topology == Topology::Fixed {
            plan.fix_topology();
        }
        plan
    }

    /// Fixed topology: per object, the union of every frame's refinement, loosened uniformly
    /// until it fits the triangle budget.
    pub(super) fn fix_topology(&mut self) {
        if self.subdivision_options().is_none() {
            return;
        }
        let mut factor = 1.0;
        let mut frame = Frame::default();
        loop {
            let mut union: Vec<Option<Decisions>> = vec![None; self.objects.len()];
            let mut complete = true;
            for k in 0..self.scene.time.frames {
                self.originals_into(
                    k,
                    &mut frame,
                    FrameOutputs::DEFAULT,
                    &mut StageTimes::default(),
                );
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

    /// The bodies of the scene for ray queries ([`crate::occlusion`]), each body's surface its
    /// rest-frame mesh or the exact shape `exact(i)` names (shape, scale, rotation).
    pub fn bodies(
        &self,
        exact: impl Fn(usize) -> Option<(crate::mesh::Builtin, DVec3, glam::DMat3)>,
    ) -> crate::occlusion::Bodies {
        bodies_of(&self.scene, &self.objects, |i| self.rest_normals(i), exact)
    }

    /// The lights of the objects lit point by point ([`LightField`]), if any object is.
    pub fn light_field(&self) -> Option<&LightField> {
        self.lights.as_deref()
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
        self.frame_with(k, frame, FrameOutputs::DEFAULT);
    }

    /// Computes frame `k` into `frame` with what `outputs` asks for ([`FrameOutputs`]; the
    /// buffers reused as by [`Plan::frame_into`]), and returns how long each stage took.
    pub fn frame_with(&self, k: u32, frame: &mut Frame, outputs: FrameOutputs) -> StageTimes {
        let mut times = StageTimes::default();
        self.originals_into(k, frame, outputs, &mut times);
        frame.subdivision = self.refine(frame.observer_time, frame, &mut times);
        let started = Instant::now();
        let observation = self.observation(frame.observer_time);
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
                    let lit = self.texel_light(obj, out, &observation);
                    let light = lit.as_ref().map(|(n, f)| crate::shading::TexelLight {
                        lights: *n,
                        incidences: f.as_ref(),
                    });
                    Arc::new(t.bake(out.triangles(obj), uvs, normals, &out.doppler, light))
                }
            });
        }
        times.bake += started.elapsed();
        times
    }

    /// Frame `k` before subdivision: every original vertex.
    pub(super) fn originals_into(
        &self,
        k: u32,
        frame: &mut Frame,
        outputs: FrameOutputs,
        times: &mut StageTimes,
    ) {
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
                        (&observation, self.lights.as_deref()),
                        &self.scene.effects,
                        self.scene.c,
                        outputs,
                        out,
                        times,
                    )
                }
            }
            // A turning textured body bakes with its normals as it had turned at each
            // vertex's emission (the vertices subdivision adds interpolate them).
            if let (Some(spin), Some(t)) = (&obj.spinning, &obj.texture) {
                out.rest_normals = Some(Arc::new(turned_normals(
                    spin, &obj.rest, &t.normals, &out.clock,
                )));
            }
        }
        frame.unconverged = unconverged;
    }
}
