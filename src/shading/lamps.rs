//! Light that reaches each surface point its own way: point lamps on world lines, shadows, and
//! bodies whose rest frame changes along their world line.
//!
//! ## The light at one surface event
//!
//! A surface point emits (towards the observer) at event E with 4-velocity U_s. A light reaches
//! it there in its instantaneous rest frame as an [`Incidence`]: the unit direction towards the
//! light l̂′, the ratio D_l = ν_surface/ν_light of the frequencies the surface receives and the
//! light emitted, and a factor g on the light's intensity (0 in shadow).
//!
//! - A distant light (world direction l̂): the photon 4-momentum (1, −l̂) boosted into the rest
//!   frame gives l̂′ and D_l = γ(1 + β·l̂) (Betts 1998, eq. 13); g = 1.
//! - A point lamp on the world line L(t): the light that reaches E left the lamp at the event L
//!   on E's past light cone (the bracketed solve, [`crate::lightcone::retarded_time`], apex E).
//!   With the null vector k = E − L, the rest-frame distance is R′ = k·U_s (the light's travel
//!   time in the surface's frame), l̂′ = −k′/|k′| with k′ the spatial part of k boosted into that
//!   frame, and D_l = (k·U_s)/(k·U_lamp).
//!
//! ## The intensity of a moving isotropic lamp
//!
//! In its own rest frame the lamp emits Ṅ photons per unit proper time, isotropically: Ṅ/4π per
//! unit solid angle, each of energy hν′. In the surface's frame a photon that reaches the
//! surface has energy hν = D_l hν′; the solid angle it left the lamp in is compressed,
//! dΩ = dΩ′/D_l² (aberration: dΩ′/dΩ = D_l²); and the photons the lamp sent in a proper time
//! dτ arrive within dt = dτ/D_l (the pulse-compression that defines the Doppler factor). The
//! power per unit solid angle the surface receives is therefore
//! dP/dΩ = (hν′ D_l)(Ṅ/4π)(D_l²)(D_l) = D_l⁴ P′/4π, and the irradiance at distance R′ from the
//! *retarded* position is E = D_l⁴ P′/(4π R′²) — four powers of D_l, where a plane wave (a
//! distant light) gives two. Per wavelength, with λ = λ′/D_l and dλ = dλ′/D_l,
//! E_λ(λ) = D_l⁵ S(λ D_l) P′/(4π R′²) for a lamp of rest spectrum S: the plane wave's
//! D_l³ S(λ D_l) ([`crate::spectrum::Spectrum::beam_shifted`]) times g = D_l²/R′². A lamp of
//! intensity I lights a white surface at rest facing it at rest at distance 1 with luminance I
//! (R′ = 1, D_l = 1, g = 1). At rest (D_l = 1) this is the inverse-square law; a lamp approaching
//! at β along the line of sight brightens by D_l⁴ = ((1+β)/(1−β))² at the same R′, and a blackbody
//! lamp at T reaches the surface as a blackbody at D_l T (the Planck form is kept by the shift).
//!
//! ## Colour
//!
//! The reflected rest-frame radiance is ρ(λ) Σ_k I_k g_k max(0, n̂·l̂′_k) D_l,k³ S_k(λ D_l,k) (+
//! ambient and emission, as for every object), seen with the observer's D_c like any spectrum.
//! Because each point has its own D_l, the light bases are tabulated over two factors: per
//! reflectance basis and light, a table of ρ(λ) D_l³ S_k(λ D_l) seen with D_c, on a grid of
//! [`LAMP_PER_OCTAVE`] samples per octave of D_l times [`SEEN_PER_OCTAVE`] per octave of D_c
//! over 1/16 < D < 16, interpolated bilinearly (relative error below ~10⁻³ for smooth spectra),
//! each D_l row computed on first use. Betts' five bands take the lamp's bands at D_l directly.

use super::{albedo_bands, lambert, light_bands, light_spectrum, BandTerms, Reflectance};
use crate::scene::LightSpec;
use crate::spectrum::{shifted_xyz, smits_weights, xyz_to_linear_srgb, Spectrum};
use glam::DVec3;
use std::sync::{Arc, OnceLock};

/// How one light reaches one surface point, in the point's rest frame at its emission event.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Incidence {
    /// Unit vector towards the light (its retarded position for a lamp), rest frame.
    pub direction: DVec3,
    /// D_l = ν received by the surface / ν emitted by the light (in the light's rest frame; for a
    /// distant light, in the world frame).
    pub doppler: f64,
    /// Factor on the light's intensity: 1 for a distant light, D_l²/R′² for a point lamp at
    /// rest-frame distance R′, 0 in shadow.
    pub scale: f64,
}

impl Incidence {
    /// No light at all (shadowed, facing away, or shifted off the spectrum).
    pub const DARK: Incidence = Incidence {
        direction: DVec3::Y,
        doppler: 1.0,
        scale: 0.0,
    };
}

/// Samples per octave of D_l in the lamp tables.
pub const LAMP_PER_OCTAVE: usize = 128;
/// Samples per octave of the observer's D_c in the lamp tables.
pub const SEEN_PER_OCTAVE: usize = 512;
/// The tables cover 2^FIRST_OCTAVE ≤ D < 2^(FIRST_OCTAVE + OCTAVES).
const FIRST_OCTAVE: i32 = -4;
const OCTAVES: usize = 8;

/// Where `d` falls on a grid of `per_octave` samples per octave from 2^FIRST_OCTAVE: the index
/// and the fraction to the next sample, or `None` outside the grid. Read from the bits of `d`.
fn locate(d: f64, per_octave: usize) -> Option<(usize, f64)> {
    if !(d >= 2f64.powi(FIRST_OCTAVE) && d < 2f64.powi(FIRST_OCTAVE + OCTAVES as i32)) {
        return None;
    }
    let bits = d.to_bits();
    let exponent = ((bits >> 52) & 0x7ff) as i32 - 1023;
    let mantissa = f64::from_bits((bits & ((1u64 << 52) - 1)) | (1023u64 << 52));
    let x = (mantissa - 1.0) * per_octave as f64;
    let j = (x as usize).min(per_octave - 1);
    let octave = (exponent - FIRST_OCTAVE) as usize;
    Some((octave * per_octave + j, x - j as f64))
}

/// The factor at grid sample `i` of a grid of `per_octave` samples per octave.
fn sample_d(i: usize, per_octave: usize) -> f64 {
    let (octave, j) = (i / per_octave, i % per_octave);
    2f64.powi(FIRST_OCTAVE + octave as i32) * (1.0 + j as f64 / per_octave as f64)
}

/// Samples of D_c computed together on first use.
const CHUNK: usize = 64;

/// One reflectance basis under one light, over (D_l, D_c): exposed linear sRGB of
/// ρ(λ) D_l³ S(λ D_l) shifted by D_c, without any power of D_c. Computed on first use in chunks of
/// [`CHUNK`] samples of D_c per row of D_l, so that a surface seen with D_c = 1 only (at rest
/// relative to the observer) costs one chunk per row it reads.
#[derive(Debug)]
pub(super) struct LampTable {
    reflectance: Spectrum,
    light: Spectrum,
    /// Only D_c = 1 is ever looked up (no Doppler colour).
    at_rest: bool,
    exposure: DVec3,
    /// Per row of D_l, per chunk of D_c.
    chunks: Vec<OnceLock<Box<[DVec3]>>>,
}

/// Samples of D_c per row.
const SEEN_SAMPLES: usize = OCTAVES * SEEN_PER_OCTAVE + 1;
/// Chunks per row.
const ROW_CHUNKS: usize = SEEN_SAMPLES.div_ceil(CHUNK);

impl LampTable {
    pub(super) fn new(
        reflectance: Spectrum,
        light: Spectrum,
        at_rest: bool,
        exposure: DVec3,
    ) -> LampTable {
        LampTable {
            reflectance,
            light,
            at_rest,
            exposure,
            chunks: (0..(OCTAVES * LAMP_PER_OCTAVE + 1) * ROW_CHUNKS)
                .map(|_| OnceLock::new())
                .collect(),
        }
    }

    /// Sample `i` of D_c in row `b` of D_l.
    fn sample(&self, b: usize, i: usize) -> DVec3 {
        let chunk = self.chunks[b * ROW_CHUNKS + i / CHUNK].get_or_init(|| {
            let basis = self
                .reflectance
                .times(&self.light.beam_shifted(sample_d(b, LAMP_PER_OCTAVE)));
            let rest = locate(1.0, SEEN_PER_OCTAVE).map(|(i, _)| i);
            let first = (i / CHUNK) * CHUNK;
            (first..(first + CHUNK).min(SEEN_SAMPLES))
                .map(|i| {
                    if self.at_rest && rest != Some(i) {
                        DVec3::ZERO
                    } else {
                        xyz_to_linear_srgb(shifted_xyz(&basis, sample_d(i, SEEN_PER_OCTAVE)))
                            * self.exposure
                    }
                })
                .collect()
        });
        chunk[i % CHUNK]
    }

    /// The table at (D_l, D_c), bilinear; zero off the grid.
    fn at(&self, dl: f64, dc: f64) -> DVec3 {
        let (Some((b, tb)), Some((i, ti))) =
            (locate(dl, LAMP_PER_OCTAVE), locate(dc, SEEN_PER_OCTAVE))
        else {
            return DVec3::ZERO;
        };
        let read = |b: usize| {
            if ti == 0.0 {
                self.sample(b, i)
            } else {
                self.sample(b, i) * (1.0 - ti) + self.sample(b, i + 1) * ti
            }
        };
        let lo = read(b);
        if tb == 0.0 {
            lo
        } else {
            lo * (1.0 - tb) + read(b + 1) * tb
        }
    }

    /// Whether this table is the one `(reflectance, light, at_rest, exposure)` describe.
    pub(super) fn is(
        &self,
        reflectance: &Spectrum,
        light: &Spectrum,
        at_rest: bool,
        exposure: DVec3,
    ) -> bool {
        self.at_rest == at_rest
            && self.exposure == exposure
            && self.reflectance == *reflectance
            && self.light == *light
    }
}

/// The lights of a plan whose points are lit each their own way.
#[derive(Debug)]
pub(super) struct LampModel {
    reflectance: Reflectance,
    /// Per light: its intensity and spectrum.
    lights: Vec<LightSpec>,
    /// Spectral model: per reflectance basis j and light k, `tables[j * lights + k]` (shared
    /// between objects through the [`super::TableCache`]).
    tables: Vec<Arc<LampTable>>,
    /// Bands model: the uniform reflectance bands, or `None` for per-point albedo.
    band_reflect: Option<Option<[f64; 5]>>,
}

impl LampModel {
    /// The lamp model of a spectral plan with reflectance bases `reflectances`.
    pub(super) fn spectral(
        reflectances: &[Spectrum],
        reflectance: Reflectance,
        lights: &[LightSpec],
        (at_rest, exposure): (bool, DVec3),
        cache: &mut super::TableCache,
    ) -> LampModel {
        let mut tables = Vec::with_capacity(reflectances.len() * lights.len());
        for rho in reflectances {
            for l in lights {
                let light = light_spectrum(l.spectrum);
                tables.push(cache.lamp_table(rho, &light, at_rest, exposure));
            }
        }
        LampModel {
            reflectance,
            lights: lights.to_vec(),
            tables,
            band_reflect: None,
        }
    }

    /// The lamp model of a five-band plan.
    pub(super) fn bands(terms: &BandTerms, lights: &[LightSpec]) -> LampModel {
        LampModel {
            reflectance: Reflectance::Uniform,
            lights: lights.to_vec(),
            tables: Vec::new(),
            band_reflect: Some(terms.reflect),
        }
    }

    /// The lights' part of a spectral point's colour shifted by `dc` (no power of D_c).
    pub(super) fn spectral_at(
        &self,
        normal: DVec3,
        albedo: DVec3,
        dc: f64,
        incidences: &[Incidence],
    ) -> DVec3 {
        let n = self.lights.len();
        assert_eq!(incidences.len(), n, "one incidence per light");
        let smits = (self.reflectance == Reflectance::Smits).then(|| smits_weights(albedo));
        let mut rgb = DVec3::ZERO;
        for (k, (light, inc)) in self.lights.iter().zip(incidences).enumerate() {
            let w = light.intensity * inc.scale * lambert(normal, inc.direction);
            if w == 0.0 {
                continue;
            }
            match smits {
                Some(s) => {
                    for (j, r) in s.iter().enumerate() {
                        if *r != 0.0 {
                            rgb += self.tables[j * n + k].at(inc.doppler, dc) * (w * r);
                        }
                    }
                }
                None => rgb += self.tables[k].at(inc.doppler, dc) * w,
            }
        }
        rgb
    }

    /// The lights' part of a five-band point's emitted bands.
    pub(super) fn bands_at(
        &self,
        normal: DVec3,
        albedo: DVec3,
        incidences: &[Incidence],
    ) -> [f64; 5] {
        let reflect = self
            .band_reflect
            .flatten()
            .unwrap_or_else(|| albedo_bands(albedo));
        let mut e = [0.0; 5];
        for (light, inc) in self.lights.iter().zip(incidences) {
            let w = light.intensity * inc.scale * lambert(normal, inc.direction);
            if w == 0.0 {
                continue;
            }
            let b = light_bands(light, inc.doppler);
            for i in 0..5 {
                e[i] += reflect[i] * w * b[i];
            }
        }
        e
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grid_locates_its_own_samples() {
        for i in [0, 1, 63, 64, 255, 256, 511] {
            let d = sample_d(i, LAMP_PER_OCTAVE);
            assert_eq!(locate(d, LAMP_PER_OCTAVE), Some((i, 0.0)));
        }
        assert_eq!(
            locate(1.0, SEEN_PER_OCTAVE),
            Some((4 * SEEN_PER_OCTAVE, 0.0))
        );
        assert!(locate(16.0, LAMP_PER_OCTAVE).is_none());
        assert!(locate(0.0624, LAMP_PER_OCTAVE).is_none());
        assert!(locate(f64::NAN, LAMP_PER_OCTAVE).is_none());
    }

    #[test]
    fn table_matches_the_direct_integral_between_samples() {
        // A blackbody lamp on a white surface: between grid samples the bilinear table agrees
        // with the integral computed directly.
        let white = Spectrum::flat(1.0);
        let light = light_spectrum(crate::scene::LightSpectrum::Blackbody {
            temperature_k: 5000.0,
        });
        let t = LampTable::new(white.clone(), light.clone(), false, DVec3::ONE);
        for (dl, dc) in [(1.3, 0.8), (0.55, 1.7), (2.9, 1.0), (1.0, 1.0)] {
            let direct = xyz_to_linear_srgb(shifted_xyz(&white.times(&light.beam_shifted(dl)), dc));
            let table = t.at(dl, dc);
            let err = (table - direct).length() / direct.length();
            assert!(
                err < 1e-3,
                "D_l {dl}, D_c {dc}: {table} vs {direct} ({err:e})"
            );
        }
    }
}
