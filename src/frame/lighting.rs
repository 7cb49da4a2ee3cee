//! Light at each vertex's own emission event: lights aberrated and shifted into the vertex's
//! instantaneous rest frame there, point lamps found on the event's past light cone, shadows
//! from every body (the rest-frame ray queries of [`crate::occlusion`]); the equations are in
//! [`crate::shading`]'s lamp model.
//!
//! A vertex seen at observer-frame position p with light time ℓ was emitted at the world event
//! E = E_o + Λ⁻¹(−ℓ, p), Λ the boost into the observer's rest frame. Its rest frame there moves
//! with its material point's velocity at E ([`crate::kinematics::Motion::point`]: the object's
//! velocity, its Born-rigid comoving frame's, or the keyframed path's; a turning body is lit in
//! its origin's rest or comoving frame, as [`super::spin`] says). For each light:
//!
//! - distant (world direction l̂): aberrated and shifted into that frame; its shadow ray is the
//!   backward null ray E + λ(−1, l̂), λ > 0;
//! - a point lamp: its event L on E's past light cone, found by the bracketed solve on its world
//!   line (its own, or the material point it rides); the null vector k = E − L gives the
//!   rest-frame distance and direction and D_l = (k·U_s)/(k·U_lamp); its shadow ray runs from E
//!   back to L.
//!
//! A shadow ray starts a millionth of its own body's radius off the surface (so the faces at
//! the vertex do not shadow it) and, for a lamp, stops as far short of the lamp. Across its own
//! body the light's path is taken straight in the body's instantaneous rest frame at the
//! emission, in the body's axes as it had turned then (exact for inertial bodies that do not
//! turn; for the others the path across the body bends and turns by O(α r²) and O(ω r²), far
//! below the mesh's own facets; marching a ray that starts on the surface is what this avoids). With
//! `illumination_aberration = false` the world-frame direction, distance and spectrum are used;
//! in the rest view every lamp is where it is at the observation's world time, unshifted.

use super::{ObjectFrame, ObjectPlan, Observation, Plan};
use crate::kinematics::{aberrate_backward, Beta, Boost, Event, Motion};
use crate::lightcone::{retarded_offset, retarded_time};
use crate::occlusion::{Bodies, Body, BodyInput};
use crate::scene::{Lamp, LightKind, SceneDescription};
use crate::shading::{rest_frame_light, ColourPlan, Incidence, TexelLights};
use glam::DVec3;
use std::sync::Arc;

/// Where a shadow ray starts and stops short, as a fraction of its body's radius.
pub const SHADOW_OFFSET: f64 = 1e-6;

/// Which lights a body blocks before they reach a surface point that faces them: bit l for
/// light l (lights from the 64th on share bit 63). Light that reaches a point is a smooth
/// function of the point except where this changes, so subdivision refines the edges across
/// which it does ([`crate::subdivision::Mapping::shadow_mask`]).
pub type ShadowMask = u64;

/// The surface point a light reaches, as its own body sees it: for the body's shadow on itself.
#[derive(Debug, Clone, Copy)]
pub struct Own {
    /// Index of the body.
    pub index: usize,
    /// The point in the body's own (mesh) axes.
    pub rest: DVec3,
    /// The body's turn at the emission (body axes → its origin's rest frame; identity for a
    /// body that does not turn).
    pub turn: glam::DMat3,
    /// A facet whose plane the point lies on or above ([`crate::occlusion::facet_of`]): on a
    /// convex body a shadow ray leaving it outward needs no query ([`Body::leaves`]).
    pub facet: Option<(DVec3, DVec3)>,
}

/// A light as the frame stage follows it.
#[derive(Debug, Clone)]
enum FieldLight {
    /// Unit vector towards it, world frame.
    Distant(DVec3),
    /// A point lamp: the material point at rest offset `offset` of `line`.
    Point {
        line: Motion,
        offset: DVec3,
        contracted: bool,
    },
}

/// Every light of a scene and the bodies that shade them.
#[derive(Debug, Clone)]
pub struct LightField {
    lights: Vec<FieldLight>,
    /// The bodies, when shadows are on.
    shadows: Option<Bodies>,
    /// Per body: whether it casts shadows (a shape-animated body does not).
    casts: Vec<bool>,
    aberration: bool,
    galilean: bool,
}

/// Whether object `i` of `scene` is lit point by point ([`ColourPlan::lit_points`]): the scene
/// has lights and some of them reach its points each their own way — a point lamp, a body
/// whose rest frame changes, or shadows.
pub(super) fn lit_per_point(scene: &SceneDescription, i: usize) -> bool {
    let lights = &scene.lighting.lights;
    !lights.is_empty()
        && (lights.iter().any(|l| l.is_point())
            || !scene.objects[i].motion.is_inertial()
            || scene.effects.shadows)
}

impl LightField {
    /// The lights of `scene` and, with shadows on, the bodies of `objects` (rest-frame meshes,
    /// their world lines); `casts[i]` says whether body i shades.
    pub(super) fn new(
        scene: &SceneDescription,
        objects: &[ObjectPlan],
        normals: impl Fn(usize) -> Vec<DVec3>,
        casts: Vec<bool>,
        galilean: bool,
    ) -> LightField {
        let lights = scene
            .lighting
            .lights
            .iter()
            .map(|l| match &l.kind {
                LightKind::Distant { direction } => FieldLight::Distant(*direction),
                LightKind::Point(Lamp::Moving(line)) => FieldLight::Point {
                    line: line.clone(),
                    offset: DVec3::ZERO,
                    contracted: true,
                },
                LightKind::Point(Lamp::Attached { object, offset }) => FieldLight::Point {
                    line: objects[*object].motion.clone(),
                    offset: *offset,
                    contracted: objects[*object].contracted,
                },
            })
            .collect();
        let shadows = (scene.effects.shadows && !galilean)
            .then(|| bodies_of(scene, objects, normals, |_| None));
        LightField {
            lights,
            shadows,
            casts,
            aberration: scene.effects.illumination_aberration,
            galilean,
        }
    }

    /// How many lights there are.
    pub fn len(&self) -> usize {
        self.lights.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.lights.is_empty()
    }

    /// How each light reaches a surface point of body `own` (`None`: a point of no body) that
    /// emitted at world event `e` moving with velocity `beta`, with rest-frame unit `normal`:
    /// one [`Incidence`] per light into `out`. Returns the point's [`ShadowMask`].
    pub fn incidences(
        &self,
        e: Event,
        beta: Beta,
        normal: DVec3,
        own: Option<Own>,
        out: &mut [Incidence],
    ) -> ShadowMask {
        self.incidences_against(self.shadows.as_ref(), e, beta, normal, own, out)
    }

    /// Whether the field casts shadows.
    pub fn shadows_on(&self) -> bool {
        self.shadows.is_some()
    }

    /// [`LightField::incidences`] with the shadow rays tested against `occluders` (`None`: no
    /// shadows), bodies in the scene's order.
    pub fn incidences_against(
        &self,
        occluders: Option<&Bodies>,
        e: Event,
        beta: Beta,
        normal: DVec3,
        own: Option<Own>,
        out: &mut [Incidence],
    ) -> ShadowMask {
        assert_eq!(out.len(), self.lights.len(), "one incidence per light");
        let mut mask = 0;
        for (l, (light, inc)) in self.lights.iter().zip(out.iter_mut()).enumerate() {
            let blocked;
            (*inc, blocked) = self.incidence(occluders, light, e, beta, normal, own);
            if blocked {
                mask |= 1 << l.min(63);
            }
        }
        mask
    }

    /// The light's incidence, and whether a body blocked it (only tested where it faces the
    /// point).
    fn incidence(
        &self,
        occluders: Option<&Bodies>,
        light: &FieldLight,
        e: Event,
        beta: Beta,
        normal: DVec3,
        own: Option<Own>,
    ) -> (Incidence, bool) {
        // The light as the surface sees it, and the world ray back to it (direction, reach).
        let (lit, ray) = match light {
            FieldLight::Distant(l) => {
                let lit = if self.aberration && !beta.is_zero() && !self.galilean {
                    let r = rest_frame_light(*l, beta);
                    Incidence {
                        direction: r.direction,
                        doppler: r.doppler,
                        scale: 1.0,
                    }
                } else {
                    Incidence {
                        direction: *l,
                        doppler: 1.0,
                        scale: 1.0,
                    }
                };
                (lit, (*l, f64::INFINITY))
            }
            FieldLight::Point {
                line,
                offset,
                contracted,
            } => {
                let lamp = |t: f64| line.point(*offset, t, *contracted);
                if self.galilean {
                    let d = lamp(e.t).position - e.x;
                    let r = d.length();
                    if r == 0.0 {
                        return (Incidence::DARK, false);
                    }
                    let lit = Incidence {
                        direction: d / r,
                        doppler: 1.0,
                        scale: 1.0 / (r * r),
                    };
                    (lit, (d / r, r))
                } else {
                    let t = match line {
                        // Betts' closed form for a lamp at constant velocity.
                        Motion::Inertial(w) => {
                            e.t + retarded_offset(lamp(e.t).position - e.x, w.beta)
                        }
                        _ => {
                            retarded_time(e, |t| {
                                let p = lamp(t);
                                (p.position, p.velocity)
                            })
                            .t
                        }
                    };
                    let at = lamp(t);
                    // k = E − L: future-pointing and null.
                    let k = Event::new(e.t - t, e.x - at.position);
                    let reach = k.x.length();
                    if reach == 0.0 {
                        return (Incidence::DARK, false);
                    }
                    let towards = -k.x / reach;
                    let lit = if self.aberration {
                        let rest = Boost::new(beta).apply(k);
                        let lamp_frame = match at.beta() {
                            Some(b) => Boost::new(b).apply(k).t,
                            None => return (Incidence::DARK, false),
                        };
                        let doppler = rest.t / lamp_frame;
                        Incidence {
                            direction: -rest.x / rest.x.length(),
                            doppler,
                            scale: doppler * doppler / (rest.t * rest.t),
                        }
                    } else {
                        Incidence {
                            direction: towards,
                            doppler: 1.0,
                            scale: 1.0 / (reach * reach),
                        }
                    };
                    (lit, (towards, reach))
                }
            }
        };
        if !(lit.scale.is_finite() && lit.doppler.is_finite()) || normal.dot(lit.direction) <= 0.0 {
            return (Incidence::DARK, false);
        }
        if let Some(bodies) = occluders {
            let margin = own.map_or(0.0, |o| SHADOW_OFFSET * bodies.bodies[o.index].radius);
            let (direction, reach) = ray;
            let to = if reach.is_finite() {
                reach - margin.max(reach * 1e-12)
            } else {
                f64::INFINITY
            };
            let others = |i: usize| !self.casts[i] || own.is_some_and(|o| o.index == i);
            if bodies.blocked(e, direction, (margin, to), others) {
                return (Incidence::DARK, true);
            }
            if let Some(o) = own.filter(|o| self.casts[o.index]) {
                // The body itself, in its own axes at the emission, the light's path across it
                // straight (its instantaneous rest frame there).
                let (u, a) = aberrate_backward(direction, beta);
                let u = o.turn.transpose() * u;
                let body = &bodies.bodies[o.index];
                let start = o.rest + u * (margin * a);
                if !body.leaves(o.facet, start, u)
                    && body.intersect(start, u, (to - margin) * a).is_some()
                {
                    return (Incidence::DARK, true);
                }
            }
        }
        (lit, false)
    }
}

/// The world event at which a vertex seen at observer-frame `position` with light travel time
/// `light` (internal units) was emitted.
pub fn emission_event(observation: &Observation, position: DVec3, light: f64) -> Event {
    let relative = observation
        .boost
        .inverse()
        .apply(Event::new(-light, position));
    Event::new(
        observation.event.t + relative.t,
        observation.event.x + relative.x,
    )
}

/// What the lighting of a point is asked for: its colour (and shadow mask), or its shadow mask
/// alone (subdivision probing a shadow's edge).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Wanted {
    Colour,
    Mask,
}

/// An object lit point by point: its colour model for surface points and what the points bring.
#[derive(Debug, Clone)]
pub(super) struct LitPlan {
    /// The object's index.
    pub(super) index: usize,
    /// The colour model ([`ColourPlan::lit_points`]).
    pub(super) point: ColourPlan,
    /// Rest-frame unit normals of the vertices.
    pub(super) normals: Arc<Vec<DVec3>>,
    /// Per vertex, the facet its own body's shadow ray most likely leaves
    /// ([`crate::occlusion::vertex_facets`]).
    pub(super) facets: Arc<Vec<Option<(DVec3, DVec3)>>>,
    /// Per-vertex albedo where the mesh gives its colours, else one albedo for all.
    pub(super) albedo: Result<Arc<Vec<DVec3>>, DVec3>,
}

/// Lights a stack buffer holds before [`with_incidences`] allocates.
const STACK_LIGHTS: usize = 8;

/// Calls `f` with a buffer of `n` incidences.
pub(super) fn with_incidences<T>(n: usize, f: impl FnOnce(&mut [Incidence]) -> T) -> T {
    if n <= STACK_LIGHTS {
        let mut buf = [Incidence::DARK; STACK_LIGHTS];
        f(&mut buf[..n])
    } else {
        f(&mut vec![Incidence::DARK; n])
    }
}

impl LitPlan {
    /// The albedo of vertex `v`.
    pub(super) fn albedo(&self, v: usize) -> DVec3 {
        match &self.albedo {
            Ok(per_vertex) => per_vertex[v],
            Err(uniform) => *uniform,
        }
    }

    /// The colour of the point at rest offset `r` of `obj` with rest-frame unit `normal` (turned
    /// as the body was, for a turning body) and `albedo`, emitted at world event `e`, its own
    /// body's shadow ray leaving from rest point `own_from` (r, or on a facet its
    /// [`crate::occlusion::terminator_offset`]), seen with
    /// Doppler factor `d`; and its shadow mask (with [`Wanted::Mask`], the mask alone and a
    /// black colour).
    pub(super) fn colour(
        &self,
        obj: &ObjectPlan,
        field: &LightField,
        (r, normal, albedo): (DVec3, DVec3, DVec3),
        (e, turn, own_from, facet): (Event, glam::DMat3, DVec3, Option<(DVec3, DVec3)>),
        (d, wanted): (f64, Wanted),
    ) -> (DVec3, ShadowMask) {
        let velocity = obj.motion.point(r, e.t, obj.contracted).velocity;
        let beta = Beta::new(velocity).unwrap_or(Beta::ZERO);
        let own = Own {
            index: self.index,
            rest: own_from,
            turn,
            facet,
        };
        with_incidences(field.len(), |inc| {
            let mask = field.incidences(e, beta, normal, Some(own), inc);
            match wanted {
                Wanted::Colour => (self.point.observed_lit(normal, albedo, d, inc), mask),
                Wanted::Mask => (DVec3::ZERO, mask),
            }
        })
    }
}

/// The bodies of `objects` for ray queries, with per body the exact shape `exact(i)` stands for
/// (or `None` for its mesh).
pub(crate) fn bodies_of(
    scene: &SceneDescription,
    objects: &[ObjectPlan],
    normals: impl Fn(usize) -> Vec<DVec3>,
    exact: impl Fn(usize) -> Option<(crate::mesh::Builtin, DVec3, glam::DMat3)>,
) -> Bodies {
    Bodies {
        bodies: objects
            .iter()
            .enumerate()
            .map(|(i, obj)| {
                let spec = &scene.objects[i];
                Body::new(BodyInput {
                    beta: obj.beta,
                    origin: obj.origin,
                    motion: &obj.motion,
                    spin: spec
                        .turn(scene.c)
                        .map(|turn| crate::kinematics::SpinningBody {
                            origin: obj.origin,
                            beta: obj.beta,
                            spin: turn,
                            acceleration: spec.motion.carrier(),
                        }),
                    contracted: obj.contracted,
                    positions: &obj.rest,
                    triangles: &obj.triangles,
                    normals: normals(i),
                    exact: exact(i),
                    // Tessellated as the hull of their vertices, or flat: each lies on or
                    // below every facet's plane.
                    convex: matches!(spec.mesh, crate::scene::MeshSource::Builtin { .. }),
                })
            })
            .collect(),
    }
}

/// What a lit textured object's bake asks of each texel: the light count and the function that
/// lights it.
pub(super) type TexelLighting<'a> = (usize, Box<TexelLights<'a>>);

impl Plan {
    /// How the lights reach the texels of `obj` in the frame `out` seen from `observation`, if
    /// it is lit point by point: a texel at barycentric weights b of a triangle emitted at the
    /// corners' emission events mixed with b, moving as the body's point there does.
    pub(super) fn texel_light<'a>(
        &'a self,
        obj: &'a ObjectPlan,
        out: &ObjectFrame,
        observation: &Observation,
    ) -> Option<TexelLighting<'a>> {
        let (lit, field) = (obj.lit.as_ref()?, self.lights.as_deref()?);
        let c = self.scene.c;
        let events: Vec<Event> = out
            .positions
            .iter()
            .zip(out.light_time.iter())
            .map(|(p, l)| emission_event(observation, *p, l * c))
            .collect();
        // Each vertex's rest point and normal, for the texels' own shadow rays
        // ([`crate::occlusion::terminator_offset`]).
        let rests: Vec<DVec3> = events
            .iter()
            .map(|e| {
                obj.motion
                    .rest_offset(e.x, e.t, obj.contracted)
                    .unwrap_or(DVec3::ZERO)
            })
            .collect();
        let normals = out.rest_normals.clone().unwrap_or_default();
        let index = lit.index;
        let light = move |t: &[u32; 3], b: [f64; 3], normal: DVec3, inc: &mut [Incidence]| {
            let (mut time, mut x) = (0.0, DVec3::ZERO);
            for k in 0..3 {
                let e = events[t[k] as usize];
                time += e.t * b[k];
                x += e.x * b[k];
            }
            let r = obj
                .motion
                .rest_offset(x, time, obj.contracted)
                .unwrap_or(DVec3::ZERO);
            let velocity = obj.motion.point(r, time, obj.contracted).velocity;
            let beta = Beta::new(velocity).unwrap_or(Beta::ZERO);
            let rest = if normals.len() == rests.len() {
                crate::occlusion::terminator_offset(&rests, &normals, *t, b)
            } else {
                r
            };
            let own = Own {
                index,
                rest,
                turn: glam::DMat3::IDENTITY,
                facet: crate::occlusion::facet_of(&rests, *t),
            };
            field.incidences(Event::new(time, x), beta, normal, Some(own), inc);
        };
        Some((field.len(), Box::new(light)))
    }
}
