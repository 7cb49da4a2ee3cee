//! Colour in the frame: each vertex's observed colour from its own Doppler factor and, for
//! objects with clock patterns, its clock reading at emission ([`crate::shading::ColourPlan`]);
//! the colours of vertices subdivision added, as their corners' rest-frame data seen with the
//! new vertex's own D (colour is linear in the rest-frame data at a fixed D).

use super::lighting::{emission_event, LightField};
use super::spin::spin_colour;
use super::{reuse, ObjectFrame, ObjectPlan, Observation, PARALLEL_CHUNK};
use crate::subdivision::NewVertex;
use glam::DVec3;
use rayon::prelude::*;

/// Where a vertex was emitted, for the lights that reach it there: the observation, the frame's
/// lights, and the vertex's observer-frame position and light time (internal units).
#[derive(Clone, Copy)]
pub(super) struct Seen<'a> {
    pub(super) observation: &'a Observation,
    pub(super) lights: Option<&'a LightField>,
    pub(super) position: DVec3,
    pub(super) light: f64,
}

/// The lights and emission event of a vertex lit point by point, if it is.
pub(super) fn lit_at<'a>(
    seen: &Option<Seen<'a>>,
) -> Option<(&'a LightField, crate::kinematics::Event)> {
    seen.as_ref().and_then(|s| {
        s.lights
            .map(|l| (l, emission_event(s.observation, s.position, s.light)))
    })
}
/// The colours of the original vertices of `obj`, whose D and clock `out` holds: shared from the
/// plan when they cannot change between frames. `lights` are the frame's, seen from
/// `observation` (`c` converts the stored light times to internal units).
pub(super) fn colour_originals(
    obj: &ObjectPlan,
    observation: &Observation,
    lights: Option<&LightField>,
    c: f64,
    out: &mut ObjectFrame,
) {
    let lights = lights.filter(|_| obj.lit.is_some());
    let n = obj.rest.len();
    match &obj.constant {
        Some(rgb) => {
            out.rgb_hdr = rgb.clone();
        }
        None => {
            let doppler: &[f64] = &out.doppler;
            let clock: &[f64] = &out.clock;
            let (positions, light_time): (&[DVec3], &[f64]) = (&out.positions, &out.light_time);
            let rgb = reuse(&mut out.rgb_hdr, n);
            let shade = |start: usize, rgb: &mut [DVec3]| {
                for (j, out) in rgb.iter_mut().enumerate() {
                    let v = start + j;
                    let seen = lights.map(|lights| Seen {
                        observation,
                        lights: Some(lights),
                        position: positions[v],
                        light: light_time[v] * c,
                    });
                    if let Some(spin) = &obj.spinning {
                        let surface = (spin.normals[v], spin.albedo(v));
                        let point = (Some(v), obj.rest[v]);
                        *out = spin_colour(obj, spin, surface, point, (clock[v], doppler[v]), seen);
                        continue;
                    }
                    let mut c = match (&obj.lit, lit_at(&seen)) {
                        (Some(lit), Some((field, e))) => lit.colour(
                            obj,
                            field,
                            (obj.rest[v], lit.normals[v], lit.albedo(v)),
                            (e, glam::DMat3::IDENTITY),
                            doppler[v],
                        ),
                        _ => obj.colour.observed(v, doppler[v]),
                    };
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
}

/// The colour of vertex `v` that subdivision added at rest point `r`, whose clock read `clock` at
/// emission, seen with its own Doppler factor `d` where `seen` says: its corners' colours seen
/// with `d`, mixed with its weights, plus its clock patterns (lit point by point: the corners'
/// normals and albedos interpolated, lit at its own emission event).
#[inline]
pub(super) fn added_colour(
    obj: &ObjectPlan,
    v: &NewVertex,
    r: DVec3,
    (clock, d): (f64, f64),
    seen: Option<Seen<'_>>,
) -> DVec3 {
    if let Some(spin) = &obj.spinning {
        // The corners' normals and albedos interpolated, then seen as the body had turned.
        let (mut normal, mut albedo) = (DVec3::ZERO, DVec3::ZERO);
        for k in 0..3 {
            let c = v.corners[k] as usize;
            normal += spin.normals[c] * v.weights[k];
            albedo += spin.albedo(c) * v.weights[k];
        }
        let normal = normal.try_normalize().unwrap_or(DVec3::Y);
        return spin_colour(obj, spin, (normal, albedo), (None, r), (clock, d), seen);
    }
    let mut colour = match (&obj.lit, lit_at(&seen)) {
        (Some(lit), Some((field, e))) => {
            let (mut normal, mut albedo) = (DVec3::ZERO, DVec3::ZERO);
            for k in 0..3 {
                let c = v.corners[k] as usize;
                normal += lit.normals[c] * v.weights[k];
                albedo += lit.albedo(c) * v.weights[k];
            }
            let normal = normal.try_normalize().unwrap_or(DVec3::Y);
            lit.colour(
                obj,
                field,
                (r, normal, albedo),
                (e, glam::DMat3::IDENTITY),
                d,
            )
        }
        _ => obj
            .colour
            .observed_mix(v.corners.map(|c| c as usize), v.weights, d),
    };
    if !obj.patterns.is_empty() {
        colour += obj.pattern_colour(r, clock, d);
    }
    colour
}
