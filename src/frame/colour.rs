//! Colour in the frame: each vertex's observed colour from its own Doppler factor and, for
//! objects with clock patterns, its clock reading at emission ([`crate::shading::ColourPlan`]);
//! the colours of vertices subdivision added, as their corners' rest-frame data seen with the
//! new vertex's own D (colour is linear in the rest-frame data at a fixed D).

use super::spin::spin_colour;
use super::{reuse, ObjectFrame, ObjectPlan, PARALLEL_CHUNK};
use crate::subdivision::NewVertex;
use glam::DVec3;
use rayon::prelude::*;

/// The colours of the original vertices of `obj`, whose D and clock `out` holds: shared from the
/// plan when they cannot change between frames.
pub(super) fn colour_originals(obj: &ObjectPlan, out: &mut ObjectFrame) {
    let n = obj.rest.len();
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
                    if let Some(spin) = &obj.spinning {
                        let surface = (spin.normals[v], spin.albedo(v));
                        let point = (Some(v), obj.rest[v]);
                        *out = spin_colour(obj, spin, surface, point, clock[v], doppler[v]);
                        continue;
                    }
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
}

/// The colour of vertex `v` that subdivision added at rest point `r`, whose clock read `clock` at
/// emission, seen with its own Doppler factor `d`: its corners' colours seen with `d`, mixed with
/// its weights, plus its clock patterns.
#[inline]
pub(super) fn added_colour(obj: &ObjectPlan, v: &NewVertex, r: DVec3, clock: f64, d: f64) -> DVec3 {
    if let Some(spin) = &obj.spinning {
        // The corners' normals and albedos interpolated, then seen as the body had turned.
        let (mut normal, mut albedo) = (DVec3::ZERO, DVec3::ZERO);
        for k in 0..3 {
            let c = v.corners[k] as usize;
            normal += spin.normals[c] * v.weights[k];
            albedo += spin.albedo(c) * v.weights[k];
        }
        let normal = normal.try_normalize().unwrap_or(DVec3::Y);
        return spin_colour(obj, spin, (normal, albedo), (None, r), clock, d);
    }
    let mut seen = obj
        .colour
        .observed_mix(v.corners.map(|c| c as usize), v.weights, d);
    if !obj.patterns.is_empty() {
        seen += obj.pattern_colour(r, clock, d);
    }
    seen
}
