//! Refinement glue: the apparent mapping subdivision sees, the frame's decisions under one
//! shared budget, and the solve and colour of the vertices subdivision adds.

use super::colour::{added_colour, Seen};
use super::general::apparent_general;
use super::kernel::{
    apparent_vertex, emission, seen_doppler, seen_position, InertialKernel, Relativity,
};
use super::lighting::{LightField, ShadowMask, Wanted};
use super::spin::apparent_spinning;
use super::{
    Frame, ObjectFrame, ObjectPlan, Observation, Plan, StageTimes, SubdivisionReport,
    PARALLEL_CHUNK,
};
use crate::camera::Camera;
use crate::kinematics::Event;
use crate::scene::ToleranceSpec;
use crate::subdivision::{
    build, decide_shared, Decisions, InteriorCheck, NewVertex, SubdivisionOptions, Tolerance,
};
use glam::{DVec2, DVec3};
use rayon::prelude::*;
use std::sync::atomic::AtomicUsize;
use std::sync::Arc;
use std::time::Instant;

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
    pub(super) fn refined_triangle_count(&self, decisions: &[Option<Decisions>]) -> usize {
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
    pub(super) fn apparent_mapping<'a>(
        &'a self,
        obj: &'a ObjectPlan,
        tau: f64,
    ) -> ApparentMapping<'a> {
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
            shadows: None,
        }
    }

    /// [`Plan::apparent_mapping`] with the shadow masks of the frame `out` of `obj`, when it has
    /// them (lit point by point, shadows on, not textured: a texture's bake lights each texel).
    pub(super) fn shadowed_mapping<'a>(
        &'a self,
        obj: &'a ObjectPlan,
        out: &'a [ShadowMask],
        tau: f64,
    ) -> ApparentMapping<'a> {
        let mut map = self.apparent_mapping(obj, tau);
        if let (false, Some(field), true) = (
            out.is_empty(),
            self.lights.as_deref(),
            obj.texture.is_none(),
        ) {
            map.shadows = Some(Shadows {
                masks: out,
                field,
                c: self.scene.c,
            });
        }
        map
    }

    /// Where every moving object needs points in the frame at `tau`, with the tolerance scaled
    /// by `factor`, or `None` when the frame's budget of new points (half the triangle budget
    /// less the original triangles) runs out.
    pub(super) fn decisions(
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
                // Static relative to the observer, or shape-animated: nothing to refine.
                if obj.stages.static_relative || obj.edges.is_empty() {
                    return Some(None);
                }
                if let Some(fixed) = &obj.fixed {
                    return Some(Some(fixed.clone()));
                }
                let map = self.shadowed_mapping(obj, &f.shadow_masks, tau);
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
    pub(super) fn refine(
        &self,
        tau: f64,
        frame: &mut Frame,
        times: &mut StageTimes,
    ) -> SubdivisionReport {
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
    pub(super) fn refine_object(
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
            let map = self.shadowed_mapping(obj, &out.shadow_masks, tau);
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
            let lights = self.lights.as_deref().filter(|_| obj.lit.is_some());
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
                let seen = lights.map(|lights| Seen {
                    observation: &ctx.observation,
                    lights: Some(lights),
                    position: p,
                    light: l,
                });
                *colour = added_colour(obj, v, r, (tc / c, d), (seen, Wanted::Colour)).0;
                usize::from(!ok)
            };
            let observation = &ctx.observation;
            if obj.motion.is_inertial() && obj.spinning.is_none() && !observation.galilean {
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
                pub(super) const CHUNK: usize = PARALLEL_CHUNK / 4;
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
                let (positions, light_time) = (&positions[n..], &light_time[n..]);
                rgb[n..]
                    .par_iter_mut()
                    .zip(&refined.vertices)
                    .enumerate()
                    .with_min_len(CHUNK)
                    .for_each(|(i, (colour, v))| {
                        let seen = lights.map(|lights| Seen {
                            observation,
                            lights: Some(lights),
                            position: positions[i],
                            light: light_time[i] * c,
                        });
                        let at = (seen, Wanted::Colour);
                        *colour = added_colour(obj, v, rest[i], (clock[i], doppler[i]), at).0;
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
pub(super) type AddedOut<'a> = (
    ((&'a mut DVec3, &'a mut f64), (&'a mut f64, &'a mut f64)),
    &'a mut DVec3,
);

/// What a frame fixes for one object: the observation and the object's origin relative to the
/// observer then.
pub(super) struct FrameContext {
    pub(super) observation: Observation,
    pub(super) base: DVec3,
}

impl FrameContext {
    pub(super) fn new(obj: &ObjectPlan, observation: Observation) -> FrameContext {
        let e = observation.event;
        FrameContext {
            observation,
            base: obj.origin + obj.beta.vector() * e.t - e.x,
        }
    }

    /// The apparent position alone of rest point r (what [`FrameContext::apparent_status`]
    /// gives, bit for bit, without the clock and the light time), and D when asked (else 1).
    #[inline]
    pub(super) fn apparent_position(
        &self,
        obj: &ObjectPlan,
        r: DVec3,
        light_delay: bool,
        with_doppler: bool,
    ) -> (DVec3, f64) {
        let observer = &self.observation;
        if let Some(spin) = &obj.spinning {
            let ((x, d, _, _), _) = apparent_spinning(spin, observer, &spin.point(None, r));
            return (x, d);
        }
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
    pub(super) fn apparent_status(
        &self,
        obj: &ObjectPlan,
        r: DVec3,
        light_delay: bool,
    ) -> ((DVec3, f64, f64, f64), bool) {
        let observer = &self.observation;
        if let Some(spin) = &obj.spinning {
            return apparent_spinning(spin, observer, &spin.point(None, r));
        }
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

/// [`Plan::mapper`] with the Doppler factor, as subdivision's [`crate::subdivision::Mapping`].
pub(super) struct ApparentMapping<'a> {
    pub(super) ctx: FrameContext,
    pub(super) obj: &'a ObjectPlan,
    pub(super) light_delay: bool,
    /// |w|, w the observer-frame displacement per unit of emission-time offset Δt: the spatial
    /// part of the boosted event (1, β).
    pub(super) delay_coefficient: f64,
    /// 1/γ² = (1 − |β|)(1 + |β|) of the object.
    pub(super) inv_gamma_sq: f64,
    /// The shadow masks of the frame's vertices and how to find them elsewhere.
    pub(super) shadows: Option<Shadows<'a>>,
}

/// What [`ApparentMapping`] needs for the shadows on its surface: the original vertices' masks,
/// the frame's lights, the speed of light in scene units.
pub(super) struct Shadows<'a> {
    pub(super) masks: &'a [ShadowMask],
    pub(super) field: &'a LightField,
    pub(super) c: f64,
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
        if !self.obj.motion.is_inertial()
            || self.obj.spinning.is_some()
            || self.ctx.observation.galilean
        {
            return None;
        }
        if !self.light_delay {
            return Some(0.0);
        }
        Some(self.delay_coefficient / self.inv_gamma_sq)
    }

    fn shadow_mask(&self, v: usize) -> Option<u64> {
        self.shadows.as_ref().map(|s| s.masks[v])
    }

    /// The mask an added vertex there gets: the same solve and lighting.
    fn shadow_mask_at(&self, corners: [u32; 3], weights: [f64; 3]) -> u64 {
        let Some(s) = &self.shadows else { return 0 };
        let obj = self.obj;
        let v = NewVertex { corners, weights };
        let r: DVec3 = (0..3)
            .map(|k| obj.rest[corners[k] as usize] * weights[k])
            .sum();
        let ((p, d, tc, l), _) = self.ctx.apparent_status(obj, r, self.light_delay);
        let seen = Seen {
            observation: &self.ctx.observation,
            lights: Some(s.field),
            position: p,
            light: l,
        };
        added_colour(obj, &v, r, (tc / s.c, d), (Some(seen), Wanted::Mask)).1
    }

    fn bending_reach(&self, rest: DVec3) -> f64 {
        let (dir, k) = self.obj.contraction_axis;
        let p = self.ctx.base + (rest - dir * (rest.dot(dir) * k));
        (self.obj.beta.vector().dot(p).powi(2) + p.length_squared() * self.inv_gamma_sq).sqrt()
    }
}
