//! Colour in the frame: each vertex's observed colour from its own Doppler factor and, for
//! objects with clock patterns, its clock reading at emission ([`crate::shading::ColourPlan`]);
//! the colours of vertices subdivision added, as their corners' rest-frame data seen with the
//! new vertex's own D (colour is linear in the rest-frame data at a fixed D).

use super::lighting::{emission_event, LightField, ShadowMask, Wanted};
use super::spin::spin_colour;
use super::{reuse, ObjectFrame, ObjectPlan, Observation, PARALLEL_CHUNK};
use crate::occlusion::{facet_of, terminator_offset};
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
/// `observation` (`c` converts the stored light times to internal units). With shadows on, the
/// shadow mask of each vertex of an object lit point by point goes to `out.shadow_masks`.
pub(super) fn colour_originals(
    obj: &ObjectPlan,
    observation: &Observation,
    lights: Option<&LightField>,
    c: f64,
    out: &mut ObjectFrame,
) {
    let lights = lights.filter(|_| obj.lit.is_some());
    let n = obj.rest.len();
    let record = lights.is_some_and(|l| l.shadows_on()) && obj.constant.is_none();
    out.shadow_masks.clear();
    out.shadow_masks.resize(if record { n } else { 0 }, 0);
    match &obj.constant {
        Some(rgb) => {
            out.rgb_hdr = rgb.clone();
        }
        None => {
            let doppler: &[f64] = &out.doppler;
            let clock: &[f64] = &out.clock;
            let (positions, light_time): (&[DVec3], &[f64]) = (&out.positions, &out.light_time);
            let rgb = reuse(&mut out.rgb_hdr, n);
            // `masks` is empty or as long as `rgb`.
            let shade = |start: usize, rgb: &mut [DVec3], masks: &mut [ShadowMask]| {
                for (j, out) in rgb.iter_mut().enumerate() {
                    let v = start + j;
                    let seen = lights.map(|lights| Seen {
                        observation,
                        lights: Some(lights),
                        position: positions[v],
                        light: light_time[v] * c,
                    });
                    let (colour, mask) = if let Some(spin) = &obj.spinning {
                        let surface = (spin.normals[v], spin.albedo(v));
                        let point = (Some(v), obj.rest[v]);
                        let at = (seen, Wanted::Colour);
                        spin_colour(obj, spin, surface, point, (clock[v], doppler[v]), at)
                    } else {
                        let lit = match (&obj.lit, lit_at(&seen)) {
                            (Some(lit), Some((field, e))) => lit.colour(
                                obj,
                                field,
                                (obj.rest[v], lit.normals[v], lit.albedo(v)),
                                (e, glam::DMat3::IDENTITY, obj.rest[v], lit.facets[v]),
                                (doppler[v], Wanted::Colour),
                            ),
                            _ => (obj.colour.observed(v, doppler[v]), 0),
                        };
                        match obj.patterns.is_empty() {
                            true => lit,
                            false => {
                                let pattern = obj.pattern_colour(obj.rest[v], clock[v], doppler[v]);
                                (lit.0 + pattern, lit.1)
                            }
                        }
                    };
                    *out = colour;
                    if let Some(m) = masks.get_mut(j) {
                        *m = mask;
                    }
                }
            };
            let masks = &mut out.shadow_masks;
            if n <= PARALLEL_CHUNK {
                shade(0, rgb, masks);
            } else if record {
                rgb.par_chunks_mut(PARALLEL_CHUNK)
                    .zip(masks.par_chunks_mut(PARALLEL_CHUNK))
                    .enumerate()
                    .for_each(|(k, (r, m))| shade(k * PARALLEL_CHUNK, r, m));
            } else {
                rgb.par_chunks_mut(PARALLEL_CHUNK)
                    .enumerate()
                    .for_each(|(k, r)| shade(k * PARALLEL_CHUNK, r, &mut []));
            }
        }
    }
}

/// The colour of vertex `v` that subdivision added at rest point `r`, whose clock read `clock` at
/// emission, seen with its own Doppler factor `d` where `seen` says: its corners' colours seen
/// with `d`, mixed with its weights, plus its clock patterns (lit point by point: the corners'
/// normals and albedos interpolated, lit at its own emission event); and its shadow mask (with
/// [`Wanted::Mask`], of a point lit point by point, the mask alone).
#[inline]
pub(super) fn added_colour(
    obj: &ObjectPlan,
    v: &NewVertex,
    r: DVec3,
    (clock, d): (f64, f64),
    (seen, wanted): (Option<Seen<'_>>, Wanted),
) -> (DVec3, ShadowMask) {
    let mix = |normals: &[DVec3], albedo: &dyn Fn(usize) -> DVec3| {
        let (mut normal, mut mixed) = (DVec3::ZERO, DVec3::ZERO);
        for k in 0..3 {
            let c = v.corners[k] as usize;
            normal += normals[c] * v.weights[k];
            mixed += albedo(c) * v.weights[k];
        }
        (normal.try_normalize().unwrap_or(DVec3::Y), mixed)
    };
    if let Some(spin) = &obj.spinning {
        // The corners' normals and albedos interpolated, then seen as the body had turned.
        let surface = mix(&spin.normals, &|c| spin.albedo(c));
        return spin_colour(obj, spin, surface, (None, r), (clock, d), (seen, wanted));
    }
    let (mut colour, mask) = match (&obj.lit, lit_at(&seen)) {
        (Some(lit), Some((field, e))) => {
            let (normal, albedo) = mix(&lit.normals, &|c| lit.albedo(c));
            let from = terminator_offset(&obj.rest, &lit.normals, v.corners, v.weights);
            lit.colour(
                obj,
                field,
                (r, normal, albedo),
                (
                    e,
                    glam::DMat3::IDENTITY,
                    from,
                    facet_of(&obj.rest, v.corners),
                ),
                (d, wanted),
            )
        }
        _ => (
            obj.colour
                .observed_mix(v.corners.map(|c| c as usize), v.weights, d),
            0,
        ),
    };
    if !obj.patterns.is_empty() && wanted == Wanted::Colour {
        colour += obj.pattern_colour(r, clock, d);
    }
    (colour, mask)
}
