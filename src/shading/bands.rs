//! Betts' five-band model: reflectance and light at five frequencies (infrared, red, green,
//! blue, ultraviolet), linear in frequency between them (Betts 1998, §4).

use super::{lambert, vertex_points, ColourPlan, Law, Lit, Model, SurfaceInput, DEFAULT_ALBEDO};
use crate::scene::{LightSpec, LightSpectrum, Lighting};
use crate::spectrum::{planck, Spectrum, LIGHT_SPEED};
use glam::DVec3;
use rayon::prelude::*;
use std::sync::Arc;

/// Frequencies of Betts' five bands (infrared, red, green, blue, ultraviolet), THz: equally
/// spaced ≈ 130 THz apart around the eye's red, green and blue (697, 545, 434 nm), with one band
/// each side so that shifted light can move in from outside the visible range.
pub const BAND_FREQUENCIES_THZ: [f64; 5] = [300.0, 430.0, 550.0, 690.0, 830.0];

/// Wavelength (nm) of a frequency (THz).
pub(super) fn wavelength_nm(frequency_thz: f64) -> f64 {
    LIGHT_SPEED / (frequency_thz * 1e12) * 1e9
}

/// Betts' interpolation: the value of a five-band spectrum at `frequency_thz`, linear between
/// neighbouring bands, zero outside the infrared–ultraviolet range.
pub fn band_value(bands: &[f64; 5], frequency_thz: f64) -> f64 {
    let f = BAND_FREQUENCIES_THZ;
    if !(frequency_thz >= f[0] && frequency_thz <= f[4]) {
        return 0.0;
    }
    let i = (0..4).find(|&i| frequency_thz <= f[i + 1]).unwrap_or(3);
    let t = (frequency_thz - f[i]) / (f[i + 1] - f[i]);
    bands[i] * (1.0 - t) + bands[i + 1] * t
}

/// A five-band reflectance as a spectrum: Betts' interpolation in frequency, held constant
/// beyond the outer bands.
pub fn bands_reflectance(bands: &[f64; 5]) -> Spectrum {
    let f = BAND_FREQUENCIES_THZ;
    Spectrum::from_fn(|l| {
        let nu = LIGHT_SPEED / (l * 1e-9) / 1e12;
        band_value(bands, nu.clamp(f[0], f[4]))
    })
}

/// An RGB albedo as Betts' bands: infrared as red, ultraviolet as blue.
pub fn albedo_bands(rgb: DVec3) -> [f64; 5] {
    [rgb.x, rgb.x, rgb.y, rgb.z, rgb.z]
}

/// Betts' five bands at a surface point.
#[derive(Debug, Clone)]
pub(super) struct BandTerms {
    pub(super) emission: [f64; 5],
    /// Uniform reflectance bands, or `None` for per-point albedo.
    pub(super) reflect: Option<[f64; 5]>,
    pub(super) ambient: f64,
    /// Per light: rest-frame direction, intensity, rest-frame irradiance bands.
    pub(super) lights: Vec<(DVec3, f64, [f64; 5])>,
}

impl BandTerms {
    pub(super) fn emitted(&self, normal: DVec3, albedo: DVec3) -> [f64; 5] {
        let reflect = self.reflect.unwrap_or_else(|| albedo_bands(albedo));
        let mut e = self.emission;
        for (i, value) in e.iter_mut().enumerate() {
            let mut irradiance = self.ambient;
            for (dir, intensity, lb) in &self.lights {
                irradiance += intensity * lambert(normal, *dir) * lb[i];
            }
            *value += reflect[i] * irradiance;
        }
        e
    }
}

/// A light's per-frequency irradiance at the five bands in the rest frame, normalised so the
/// green band is 1 at rest: E'_ν(ν) = D_l E_ν(ν/D_l), E_ν ∝ E_λ λ².
pub(super) fn light_bands(spec: &LightSpec, doppler: f64) -> [f64; 5] {
    let per_frequency = |l_nm: f64| -> f64 {
        let s = match spec.spectrum {
            LightSpectrum::RayleighJeans => (l_nm / 1000.0).powi(-4),
            LightSpectrum::Flat => {
                if (360.0..=830.0).contains(&l_nm) {
                    1.0
                } else {
                    0.0
                }
            }
            LightSpectrum::Blackbody { temperature_k } => planck(l_nm, temperature_k),
        };
        s * l_nm * l_nm
    };
    let green = per_frequency(wavelength_nm(BAND_FREQUENCIES_THZ[2]));
    BAND_FREQUENCIES_THZ.map(|f| doppler * per_frequency(wavelength_nm(f) * doppler) / green)
}

pub(super) fn bands(
    surface: &SurfaceInput<'_>,
    lighting: &Lighting,
    lit: &Lit,
    _n: usize,
) -> ColourPlan {
    let emission: [f64; 5] = match surface.emission {
        Some(e) => {
            let unit = planck(wavelength_nm(BAND_FREQUENCIES_THZ[2]), 6504.0)
                * wavelength_nm(BAND_FREQUENCIES_THZ[2]).powi(2);
            BAND_FREQUENCIES_THZ.map(|f| {
                let l = wavelength_nm(f);
                e.radiance * planck(l, e.temperature_k) * l * l / unit
            })
        }
        None => [0.0; 5],
    };
    let terms = BandTerms {
        emission,
        reflect: match (surface.bands, surface.albedo, surface.vertex_albedo) {
            (Some(b), _, _) => Some(b),
            (None, Some(a), _) => Some(albedo_bands(a)),
            (None, None, Some(_)) => None,
            (None, None, None) => Some(albedo_bands(DEFAULT_ALBEDO)),
        },
        ambient: lighting.ambient,
        lights: lit
            .lights
            .iter()
            .map(|(dir, _, spec, d)| (*dir, spec.intensity, light_bands(spec, *d)))
            .collect(),
    };
    let emitted = vertex_points(surface)
        .map(|(normal, albedo)| terms.emitted(normal, albedo))
        .collect();
    ColourPlan {
        model: Model::Bands { emitted, terms },
        constant: false,
        law: Law::Shift { power: 3 },
        compress: 1.0,
        exposure: DVec3::ONE,
        rest: Arc::default(),
        lamps: None,
    }
}
