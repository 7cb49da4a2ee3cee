//! Baking what the observer sees of a textured surface into a texture, per texel.
//!
//! A texel's albedo a is uplifted like any RGB albedo (Smits 1999), and its reflectance
//! spectrum is linear in Smits' basis spectra, so the colour the observer sees at a surface point
//! is the object's colour model ([`ColourPlan::observed_at`]) at that point's rest-frame normal,
//! albedo and Doppler factor D — per texel, not per vertex. The bake rasterizes the frame's mesh
//! in texture space: every texel whose centre lies in a triangle's image in (u, v) takes that
//! point's barycentric weights b_k, with
//!
//! ```text
//! D = exp(Σ b_k ln D_k),   n̂ = normalize(Σ b_k n̂_k),   a = factor · texel
//! ```
//!
//! (D interpolated in ln D: the Doppler factor of a moving point varies by factors, and in ln D
//! a uniformly moving flat surface seen at a small angle is nearly linear), and the colour of
//! the model there — plus, with an emissive texture, what its texel e there emits
//! ([`ColourPlan::texel_emission`]: ρ_e(λ) · D65(λ), seen with the same D). Subdivision keeps
//! the triangles small where D and the geometry change fast,
//! so the bake follows the exact per-sample D of the reference tracer
//! ([`crate::trace`]) as closely as the mesh follows the surface.
//!
//! A texel claimed by several triangles (overlapping texture islands) takes the first in
//! triangle order. Texels no triangle covers take the colour of a covered neighbour within
//! [`DILATION`] texels (so that filtering across an island's border does not bring in black),
//! else zero. Rows are baked in parallel, each independent of the others: the result does not
//! depend on the thread count.

use super::{ColourPlan, Incidence};
use crate::mesh::Texture;
use glam::{DVec2, DVec3};
use rayon::prelude::*;

/// How many texels an island's colours are grown into the uncovered texels round it.
pub const DILATION: usize = 2;

/// Barycentric slack of the inside test, so that texel centres on a shared edge are covered by
/// one of the two triangles despite rounding.
const INSIDE_SLACK: f64 = 1e-9;

/// What a bake reads.
#[derive(Debug, Clone, Copy)]
pub struct BakeInput<'a> {
    /// The albedo texture.
    pub albedo: &'a Texture,
    /// An emissive texture (sampled at each texel's centre) and the colour model of its texels
    /// ([`ColourPlan::texel_emission`]).
    pub emission: Option<(&'a Texture, &'a ColourPlan)>,
    /// Multiplies every texel (the object's `albedo`, or white).
    pub factor: DVec3,
    /// Texture coordinates, one per vertex.
    pub uvs: &'a [DVec2],
    /// Rest-frame unit normals, one per vertex.
    pub normals: &'a [DVec3],
    /// Doppler factors, one per vertex.
    pub doppler: &'a [f64],
    /// Triangles as vertex indices.
    pub triangles: &'a [[u32; 3]],
    /// For a plan lit point by point ([`ColourPlan::lit_points`]): how each texel's lights
    /// reach it.
    pub lit: Option<TexelLight<'a>>,
}

/// How the lights reach a texel of a surface lit point by point.
#[derive(Clone, Copy)]
pub struct TexelLight<'a> {
    /// How many lights the scene has.
    pub lights: usize,
    /// For the texel at barycentric weights `b` of triangle `t`, with rest-frame unit normal
    /// `n`: one [`Incidence`] per light into the buffer.
    pub incidences: &'a TexelLights<'a>,
}

/// How a texel's lights are found ([`TexelLight::incidences`]).
pub type TexelLights<'a> = dyn Fn(&[u32; 3], [f64; 3], DVec3, &mut [Incidence]) + Sync + 'a;

impl std::fmt::Debug for TexelLight<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("TexelLight")
            .field("lights", &self.lights)
            .finish_non_exhaustive()
    }
}

/// The observed texture of a textured mesh: per texel, unclamped linear sRGB radiance, the same
/// size as the albedo texture (see the module docs).
pub fn bake(input: &BakeInput<'_>, plan: &ColourPlan) -> Texture {
    let tex = input.albedo;
    let (w, h) = (tex.width() as usize, tex.height() as usize);
    let texel_space = |uv: DVec2| DVec2::new(uv.x * w as f64 - 0.5, uv.y * h as f64 - 0.5);
    // Triangles by the texel rows their centres can reach (compressed rows, triangle order).
    let rows_of = |t: &[u32; 3]| -> Option<(usize, usize)> {
        let y = t.map(|v| texel_space(input.uvs[v as usize]).y);
        let lo = y[0].min(y[1]).min(y[2]).ceil().max(0.0);
        let hi = y[0].max(y[1]).max(y[2]).floor().min(h as f64 - 1.0);
        (lo <= hi).then_some((lo as usize, hi as usize))
    };
    let mut start = vec![0usize; h + 2];
    for t in input.triangles {
        if let Some((lo, hi)) = rows_of(t) {
            for y in lo..=hi {
                start[y + 2] += 1;
            }
        }
    }
    for y in 2..start.len() {
        start[y] += start[y - 1];
    }
    let mut bins = vec![0u32; start[h + 1]];
    for (i, t) in input.triangles.iter().enumerate() {
        if let Some((lo, hi)) = rows_of(t) {
            for y in lo..=hi {
                bins[start[y + 1]] = i as u32;
                start[y + 1] += 1;
            }
        }
    }
    let ln_d: Vec<f64> = input
        .doppler
        .par_iter()
        .map(|d| if *d > 0.0 { d.ln() } else { f64::NEG_INFINITY })
        .collect();
    let mut color = vec![[0f32; 3]; w * h];
    let mut covered = vec![false; w * h];
    color
        .par_chunks_mut(w)
        .zip(covered.par_chunks_mut(w))
        .enumerate()
        .for_each(|(y, (row, done))| {
            let cy = y as f64;
            let mut incidences = vec![Incidence::DARK; input.lit.map_or(0, |l| l.lights)];
            for &i in &bins[start[y]..start[y + 1]] {
                let t = input.triangles[i as usize];
                let p = t.map(|v| texel_space(input.uvs[v as usize]));
                let area = (p[1] - p[0]).perp_dot(p[2] - p[0]);
                if area == 0.0 || !area.is_finite() {
                    continue;
                }
                let lo = p[0].x.min(p[1].x).min(p[2].x).ceil().max(0.0) as usize;
                let hi = p[0].x.max(p[1].x).max(p[2].x).floor();
                if hi < 0.0 {
                    continue;
                }
                let hi = (hi as usize).min(w - 1);
                for x in lo..=hi {
                    if done[x] {
                        continue;
                    }
                    let q = DVec2::new(x as f64, cy);
                    let b = [
                        (p[2] - p[1]).perp_dot(q - p[1]) / area,
                        (p[0] - p[2]).perp_dot(q - p[2]) / area,
                        (p[1] - p[0]).perp_dot(q - p[0]) / area,
                    ];
                    if b.iter().any(|b| *b < -INSIDE_SLACK) {
                        continue;
                    }
                    let ln = (0..3).map(|k| b[k] * ln_d[t[k] as usize]).sum::<f64>();
                    let normal = (0..3)
                        .map(|k| input.normals[t[k] as usize] * b[k])
                        .sum::<DVec3>()
                        .try_normalize()
                        .unwrap_or(DVec3::Y);
                    let albedo = tex.texel(x as u32, y as u32) * input.factor;
                    let d = ln.exp();
                    let mut seen = match input.lit {
                        Some(light) => {
                            (light.incidences)(&t, b, normal, &mut incidences);
                            plan.observed_lit(normal, albedo, d, &incidences)
                        }
                        None => plan.observed_at(normal, albedo, d),
                    };
                    if let Some((glow, glow_plan)) = input.emission {
                        let uv = DVec2::new((x as f64 + 0.5) / w as f64, (cy + 0.5) / h as f64);
                        seen += glow_plan.observed_at(normal, glow.sample(uv), d);
                    }
                    row[x] = seen.as_vec3().to_array();
                    done[x] = true;
                }
            }
        });
    dilate(&mut color, &mut covered, w, h);
    Texture::baked(tex.width(), tex.height(), color)
}

/// Grows covered texels into their uncovered neighbours, [`DILATION`] times: an uncovered texel
/// takes the first covered one of left, right, up, down.
fn dilate(color: &mut [[f32; 3]], covered: &mut [bool], w: usize, h: usize) {
    for _ in 0..DILATION {
        let (before, had) = (color.to_vec(), covered.to_vec());
        color
            .par_chunks_mut(w)
            .zip(covered.par_chunks_mut(w))
            .enumerate()
            .for_each(|(y, (row, done))| {
                for x in 0..w {
                    if had[y * w + x] {
                        continue;
                    }
                    let neighbours = [
                        (x > 0).then(|| y * w + x - 1),
                        (x + 1 < w).then(|| y * w + x + 1),
                        (y > 0).then(|| (y - 1) * w + x),
                        (y + 1 < h).then(|| (y + 1) * w + x),
                    ];
                    if let Some(j) = neighbours.into_iter().flatten().find(|&j| had[j]) {
                        row[x] = before[j];
                        done[x] = true;
                    }
                }
            });
    }
}
