//! Sampled spectra, Planck's law, CIE 1931 colorimetry, RGB uplift and the Doppler shift of a
//! spectrum.
//!
//! ## The grid
//!
//! Spectra are sampled every 1 nm from 100 nm to 5000 nm (4901 samples, f64, linear interpolation
//! between samples, zero outside). The CIE 1931 2° observer covers 360–830 nm, so a spectrum keeps
//! contributing to what is seen for Doppler factors 100/830 ≈ 0.12 < D < 5000/360 ≈ 13.9; beyond
//! that it is shifted wholly off the grid and is black.
//!
//! ## Doppler shift and searchlight
//!
//! Spectral radiance per wavelength seen with Doppler factor D = ν_obs/ν_emit is
//! L_λ,obs(λ) = D⁵ L_λ,emit(λ D) (Weiskopf, Kraus & Ruder, "Searchlight and Doppler effects in the
//! visualization of special relativity", IEEE Visualization 1999). [`DopplerTable`] tabulates the
//! shift part, T(D) = ∫ x̄ȳz̄(λ) L(λD) dλ, over log D once per spectrum, so that per vertex only an
//! interpolation and the power of D remain. A blackbody at T seen with D is exactly a blackbody
//! at D·T — the oracle the tests use.
//!
//! ## Colour
//!
//! XYZ = Σ x̄ȳz̄(λ) L(λ) Δλ with the CIE 1931 2° tables of CIE 018:2019 (shipped as data, CC BY-SA
//! 4.0), then linear sRGB with the IEC 61966-2-1 matrix (D65 white). RGB reflectances are uplifted
//! to smooth spectra with B. Smits, "An RGB-to-spectrum conversion for reflectances", J. Graphics
//! Tools 4(4), 11–22 (1999): a mix of seven basis spectra (white, cyan, magenta, yellow, red,
//! green, blue) whose weights are piecewise linear in the RGB value, so the uplift is linear in
//! seven fixed spectra and Doppler tables can be built once per basis.

use glam::{DMat3, DVec3};
use std::sync::OnceLock;

/// Shortest wavelength of the grid, nm.
pub const GRID_MIN_NM: f64 = 100.0;
/// Longest wavelength of the grid, nm.
pub const GRID_MAX_NM: f64 = 5000.0;
/// Grid spacing, nm.
pub const GRID_STEP_NM: f64 = 1.0;
/// Number of grid samples.
pub const GRID_LEN: usize = 4901;

/// Planck's constant, J·s (CODATA 2018, exact).
pub const PLANCK_H: f64 = 6.626_070_15e-34;
/// Speed of light, m/s (exact).
pub const LIGHT_SPEED: f64 = 299_792_458.0;
/// Boltzmann's constant, J/K (CODATA 2018, exact).
pub const BOLTZMANN_K: f64 = 1.380_649e-23;
/// Wien's displacement constant b = hc/(k·4.965114…), m·K.
pub const WIEN_B: f64 = 2.897_771_955e-3;

/// Wavelength of grid sample `i`, nm.
pub fn grid_wavelength_nm(i: usize) -> f64 {
    GRID_MIN_NM + GRID_STEP_NM * i as f64
}

/// A spectrum sampled on the fixed grid (values per nm, in whatever radiometric unit its
/// constructor states).
#[derive(Clone, PartialEq)]
pub struct Spectrum {
    values: Vec<f64>,
}

impl std::fmt::Debug for Spectrum {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "Spectrum({} samples, Y = {:.6})",
            self.values.len(),
            self.xyz().y
        )
    }
}

impl Spectrum {
    /// Samples `f(λ_nm)` on the grid.
    pub fn from_fn(f: impl Fn(f64) -> f64) -> Spectrum {
        Spectrum {
            values: (0..GRID_LEN).map(|i| f(grid_wavelength_nm(i))).collect(),
        }
    }

    /// The same value everywhere on the grid.
    pub fn flat(value: f64) -> Spectrum {
        Spectrum {
            values: vec![value; GRID_LEN],
        }
    }

    /// Planck's spectral radiance of a blackbody at `temperature_k`, in W·sr⁻¹·m⁻²·nm⁻¹.
    pub fn blackbody(temperature_k: f64) -> Spectrum {
        Spectrum::from_fn(|l| planck(l, temperature_k))
    }

    /// The Rayleigh–Jeans shape λ⁻⁴ (λ in µm), the illuminant whose colour no Doppler shift
    /// changes.
    pub fn rayleigh_jeans() -> Spectrum {
        Spectrum::from_fn(|l| (l / 1000.0).powi(-4))
    }

    /// Value at `wavelength_nm` (linear interpolation, 0 off the grid).
    pub fn sample(&self, wavelength_nm: f64) -> f64 {
        let x = (wavelength_nm - GRID_MIN_NM) / GRID_STEP_NM;
        if !(0.0..=(GRID_LEN - 1) as f64).contains(&x) {
            return 0.0;
        }
        let i = (x as usize).min(GRID_LEN - 2);
        let t = x - i as f64;
        self.values[i] * (1.0 - t) + self.values[i + 1] * t
    }

    /// Sample-wise product.
    pub fn times(&self, other: &Spectrum) -> Spectrum {
        Spectrum {
            values: self
                .values
                .iter()
                .zip(&other.values)
                .map(|(a, b)| a * b)
                .collect(),
        }
    }

    /// Scaled copy.
    pub fn scaled(&self, k: f64) -> Spectrum {
        Spectrum {
            values: self.values.iter().map(|v| v * k).collect(),
        }
    }

    /// Sum of `weights[i] × spectra[i]`.
    pub fn mix(spectra: &[Spectrum], weights: &[f64]) -> Spectrum {
        let mut values = vec![0.0; GRID_LEN];
        for (s, w) in spectra.iter().zip(weights) {
            for (v, x) in values.iter_mut().zip(&s.values) {
                *v += w * x;
            }
        }
        Spectrum { values }
    }

    /// The spectrum a frame moving with Doppler factor `d` receives as spectral irradiance from
    /// a collimated beam of this spectrum: E'_λ(λ) = d³ E_λ(λd) (the total irradiance of a plane
    /// wave scales as d², and dλ' = dλ/d).
    pub fn beam_shifted(&self, d: f64) -> Spectrum {
        let k = d * d * d;
        Spectrum::from_fn(|l| k * self.sample(l * d))
    }

    /// CIE 1931 XYZ = Σ x̄ȳz̄(λ) S(λ) Δλ over 360–830 nm (Δλ = 1 nm).
    pub fn xyz(&self) -> DVec3 {
        shifted_xyz(self, 1.0)
    }
}

/// Planck's law: spectral radiance of a blackbody, W·sr⁻¹·m⁻²·nm⁻¹, at `wavelength_nm`.
pub fn planck(wavelength_nm: f64, temperature_k: f64) -> f64 {
    let l = wavelength_nm * 1e-9;
    let x = PLANCK_H * LIGHT_SPEED / (l * BOLTZMANN_K * temperature_k);
    if x > 700.0 {
        return 0.0;
    }
    2.0 * PLANCK_H * LIGHT_SPEED * LIGHT_SPEED / l.powi(5) / x.exp_m1() * 1e-9
}

struct Cmf {
    /// (x̄, ȳ, z̄) at 360 + i nm.
    rows: Vec<DVec3>,
}

const CMF_FIRST_NM: f64 = 360.0;

fn parse_table(text: &str, columns: usize) -> Vec<Vec<f64>> {
    text.lines()
        .filter(|l| !l.starts_with('#') && !l.trim().is_empty())
        .map(|l| {
            let v: Vec<f64> = l
                .split(',')
                .map(|x| x.trim().parse().expect("valid data file"))
                .collect();
            assert_eq!(v.len(), columns, "data file row: {l}");
            v
        })
        .collect()
}

fn cmf() -> &'static Cmf {
    static CMF: OnceLock<Cmf> = OnceLock::new();
    CMF.get_or_init(|| {
        let rows = parse_table(include_str!("data/cie1931_2deg_1nm.csv"), 4);
        for (i, r) in rows.iter().enumerate() {
            assert_eq!(
                r[0],
                CMF_FIRST_NM + i as f64,
                "CIE table is 1 nm from 360 nm"
            );
        }
        Cmf {
            rows: rows.iter().map(|r| DVec3::new(r[1], r[2], r[3])).collect(),
        }
    })
}

/// The CIE 1931 2° colour-matching functions (x̄, ȳ, z̄) at `wavelength_nm` (360–830 nm at 1 nm;
/// linear between samples, zero outside).
pub fn cie_1931(wavelength_nm: f64) -> DVec3 {
    let t = cmf();
    let x = wavelength_nm - CMF_FIRST_NM;
    if !(0.0..=(t.rows.len() - 1) as f64).contains(&x) {
        return DVec3::ZERO;
    }
    let i = (x as usize).min(t.rows.len() - 2);
    let f = x - i as f64;
    t.rows[i] * (1.0 - f) + t.rows[i + 1] * f
}

/// T(d) = Σ x̄ȳz̄(λ) S(λ d) Δλ: the XYZ of the spectrum shifted by Doppler factor `d`, without
/// any intensity factor.
pub fn shifted_xyz(s: &Spectrum, d: f64) -> DVec3 {
    cmf()
        .rows
        .iter()
        .enumerate()
        .map(|(i, c)| *c * s.sample((CMF_FIRST_NM + i as f64) * d))
        .sum()
}

/// CIE XYZ → linear sRGB (IEC 61966-2-1, D65 white).
pub fn xyz_to_linear_srgb(xyz: DVec3) -> DVec3 {
    const M: DMat3 = DMat3::from_cols_array(&[
        3.2406, -0.9689, 0.0557, -1.5372, 1.8758, -0.2040, -0.4986, 0.0415, 1.0570,
    ]);
    M * xyz
}

/// Chromaticity (x, y) of an XYZ colour.
pub fn chromaticity(xyz: DVec3) -> (f64, f64) {
    let s = xyz.x + xyz.y + xyz.z;
    (xyz.x / s, xyz.y / s)
}

/// CIE standard illuminant D65 (relative power, 100 at 560 nm), 300–780 nm from the CIE table;
/// beyond that a 6504 K blackbody matched to the table's end values, so that shifted views of
/// daylight-lit surfaces keep infrared and ultraviolet light.
pub fn d65() -> &'static Spectrum {
    static D65: OnceLock<Spectrum> = OnceLock::new();
    D65.get_or_init(|| {
        let rows = parse_table(include_str!("data/cie_d65_5nm.csv"), 2);
        let (first, last) = (rows[0].clone(), rows[rows.len() - 1].clone());
        let lo = first[1] / planck(first[0], 6504.0);
        let hi = last[1] / planck(last[0], 6504.0);
        Spectrum::from_fn(|l| {
            if l < first[0] {
                lo * planck(l, 6504.0)
            } else if l > last[0] {
                hi * planck(l, 6504.0)
            } else {
                let x = (l - first[0]) / 5.0;
                let i = (x as usize).min(rows.len() - 2);
                let t = x - i as f64;
                rows[i][1] * (1.0 - t) + rows[i + 1][1] * t
            }
        })
    })
}

/// The seven Smits (1999) basis reflectances, tabulated in ten bins over 380–720 nm: white, cyan,
/// magenta, yellow, red, green, blue. The white basis is exactly 1 (Smits' published white
/// differs from 1 by less than 10⁻³), so that RGB (1, 1, 1) uplifts to a flat spectrum.
const SMITS: [[f64; 10]; 7] = [
    [1.0; 10],
    [
        0.9710, 0.9426, 1.0007, 1.0007, 1.0007, 1.0007, 0.1564, 0.0000, 0.0000, 0.0000,
    ],
    [
        1.0000, 1.0000, 0.9685, 0.2229, 0.0000, 0.0458, 0.8369, 1.0000, 1.0000, 0.9959,
    ],
    [
        0.0001, 0.0000, 0.1088, 0.6651, 1.0000, 1.0000, 0.9996, 0.9586, 0.9685, 0.9840,
    ],
    [
        0.1012, 0.0515, 0.0000, 0.0000, 0.0000, 0.0000, 0.8325, 1.0149, 1.0149, 1.0149,
    ],
    [
        0.0000, 0.0000, 0.0273, 0.7937, 1.0000, 0.9418, 0.1719, 0.0000, 0.0000, 0.0025,
    ],
    [
        1.0000, 1.0000, 0.8916, 0.3323, 0.0000, 0.0000, 0.0003, 0.0369, 0.0483, 0.0496,
    ],
];

/// Smits basis spectrum `j` (0 white … 6 blue): the ten bin values at the bin centres
/// (397 … 703 nm), linear between centres and constant beyond the outer centres.
pub fn smits_basis(j: usize) -> &'static Spectrum {
    static BASIS: OnceLock<Vec<Spectrum>> = OnceLock::new();
    &BASIS.get_or_init(|| {
        (0..7)
            .map(|j| {
                let v = SMITS[j];
                Spectrum::from_fn(|l| {
                    let x = ((l - 380.0) / 34.0 - 0.5).clamp(0.0, 9.0);
                    let i = (x as usize).min(8);
                    let t = x - i as f64;
                    v[i] * (1.0 - t) + v[i + 1] * t
                })
            })
            .collect()
    })[j]
}

/// Smits' weights of the seven basis spectra for a linear RGB reflectance (components ≥ 0): the
/// smallest component times white, then the middle difference times the matching secondary
/// (cyan, magenta or yellow), then the remainder times the largest primary.
pub fn smits_weights(rgb: DVec3) -> [f64; 7] {
    let [r, g, b] = rgb.max(DVec3::ZERO).to_array();
    const WHITE: usize = 0;
    const CYAN: usize = 1;
    const MAGENTA: usize = 2;
    const YELLOW: usize = 3;
    const RED: usize = 4;
    const GREEN: usize = 5;
    const BLUE: usize = 6;
    let mut w = [0.0; 7];
    if r <= g && r <= b {
        w[WHITE] = r;
        if g <= b {
            w[CYAN] = g - r;
            w[BLUE] = b - g;
        } else {
            w[CYAN] = b - r;
            w[GREEN] = g - b;
        }
    } else if g <= r && g <= b {
        w[WHITE] = g;
        if r <= b {
            w[MAGENTA] = r - g;
            w[BLUE] = b - r;
        } else {
            w[MAGENTA] = b - g;
            w[RED] = r - b;
        }
    } else {
        w[WHITE] = b;
        if r <= g {
            w[YELLOW] = r - b;
            w[GREEN] = g - r;
        } else {
            w[YELLOW] = g - b;
            w[RED] = r - g;
        }
    }
    w
}

/// The smooth reflectance spectrum of a linear RGB albedo (Smits 1999).
pub fn uplift_reflectance(rgb: DVec3) -> Spectrum {
    let w = smits_weights(rgb);
    let basis: Vec<Spectrum> = (0..7).map(|j| smits_basis(j).clone()).collect();
    Spectrum::mix(&basis, &w)
}

/// Linear sRGB of a reflectance seen under D65 normalised to Y = 1: the inverse of
/// [`uplift_reflectance`] up to the uplift's own error.
pub fn reflectance_to_rgb(reflectance: &Spectrum) -> DVec3 {
    let white = d65().xyz().y;
    xyz_to_linear_srgb(reflectance.times(d65()).xyz() / white)
}

/// Tabulated shifted XYZ, T(D) = Σ x̄ȳz̄(λ) S(λD) Δλ, for one spectrum.
///
/// The table covers D from 2⁻⁴ to 2⁴ in octaves of 512 samples each, evenly spaced in D within an
/// octave (relative spacing 1/512 to 1/1024), so a look-up needs no logarithm: the octave and the
/// position in it come straight from the bits of D. Outside [`DopplerTable::D_MIN`],
/// [`DopplerTable::D_MAX`] any spectrum on the grid is shifted off the observer's range and
/// T = 0 exactly. Linear interpolation: relative error below 2·10⁻⁴ for smooth spectra,
/// blackbody tails included.
#[derive(Debug, Clone, PartialEq)]
pub struct DopplerTable {
    values: Vec<DVec3>,
}

impl DopplerTable {
    /// Below this D everything is off the grid (830 nm · D < 100 nm).
    pub const D_MIN: f64 = 0.1;
    /// Above this D everything is off the grid (360 nm · D > 5000 nm).
    pub const D_MAX: f64 = 15.0;
    const FIRST_OCTAVE: i32 = -4;
    const OCTAVES: usize = 8;
    const PER_OCTAVE: usize = 512;
    /// Number of samples; [`Self::locate`] returns indices below `SAMPLES - 1`.
    pub const SAMPLES: usize = Self::OCTAVES * Self::PER_OCTAVE + 1;

    fn sample_d(i: usize) -> f64 {
        let (octave, j) = (i / Self::PER_OCTAVE, i % Self::PER_OCTAVE);
        2f64.powi(Self::FIRST_OCTAVE + octave as i32) * (1.0 + j as f64 / Self::PER_OCTAVE as f64)
    }

    /// Builds the table of `s` (its samples in parallel).
    pub fn new(s: &Spectrum) -> DopplerTable {
        use rayon::prelude::*;
        DopplerTable {
            values: (0..Self::SAMPLES)
                .into_par_iter()
                .with_min_len(256)
                .map(|i| shifted_xyz(s, Self::sample_d(i)))
                .collect(),
        }
    }

    /// The table of `s` with only the two samples D = 1 interpolates computed (as [`Self::new`]
    /// computes them), every other sample zero: for colours that are only ever looked up at
    /// D = 1 (no Doppler colour), it costs two integrals instead of [`Self::SAMPLES`].
    pub fn at_rest(s: &Spectrum) -> DopplerTable {
        let (i, _) = Self::locate(1.0).expect("D = 1 is tabulated");
        let mut values = vec![DVec3::ZERO; Self::SAMPLES];
        for j in [i, i + 1] {
            values[j] = shifted_xyz(s, Self::sample_d(j));
        }
        DopplerTable { values }
    }

    /// T(d); zero outside the tabulated range and for non-finite or non-positive d.
    pub fn eval(&self, d: f64) -> DVec3 {
        Self::locate(d).map_or(DVec3::ZERO, |at| self.at(at))
    }

    /// Where `d` falls in every table: the sample index and the fraction to the next sample, or
    /// `None` outside [`Self::D_MIN`, `Self::D_MAX`] (where every table is zero). The same for all
    /// tables, so one look-up serves every basis of a vertex.
    #[inline]
    pub fn locate(d: f64) -> Option<(usize, f64)> {
        if !(d > Self::D_MIN && d < Self::D_MAX) {
            return None;
        }
        let bits = d.to_bits();
        let exponent = ((bits >> 52) & 0x7ff) as i32 - 1023;
        let mantissa = f64::from_bits((bits & ((1u64 << 52) - 1)) | (1023u64 << 52));
        let x = (mantissa - 1.0) * Self::PER_OCTAVE as f64;
        let j = x as usize;
        let octave = (exponent - Self::FIRST_OCTAVE) as usize;
        Some((octave * Self::PER_OCTAVE + j, x - j as f64))
    }

    /// Sample `i` of the table.
    pub fn sample(&self, i: usize) -> DVec3 {
        self.values[i]
    }

    /// T at a location found by [`Self::locate`].
    #[inline]
    pub fn at(&self, (i, t): (usize, f64)) -> DVec3 {
        self.values[i] * (1.0 - t) + self.values[i + 1] * t
    }
}

/// Maps a linear HDR colour to a display colour in [0, 1]: negative components become 0, then if
/// any component exceeds 1 the colour is scaled down as a whole, which keeps its hue.
pub fn display_color(rgb: DVec3) -> DVec3 {
    let c = rgb.max(DVec3::ZERO);
    let m = c.max_element();
    if m > 1.0 {
        c / m
    } else {
        c
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grid_constants_agree() {
        assert_eq!(grid_wavelength_nm(GRID_LEN - 1), GRID_MAX_NM);
    }

    #[test]
    fn smits_white_is_flat() {
        let s = uplift_reflectance(DVec3::ONE);
        assert!((0..GRID_LEN).all(|i| (s.values[i] - 1.0).abs() < 1e-15));
    }

    #[test]
    fn doppler_table_matches_direct_sum() {
        let s = Spectrum::blackbody(4000.0);
        let t = DopplerTable::new(&s);
        for d in [0.3, 0.95, 1.0, 1.7, 6.0] {
            let a = t.eval(d);
            let b = shifted_xyz(&s, d);
            assert!(
                (a - b).length() <= 2e-4 * b.length(),
                "d = {d}: {a:?} vs {b:?}"
            );
        }
        assert_eq!(t.eval(0.05), DVec3::ZERO);
        assert_eq!(t.eval(20.0), DVec3::ZERO);
        assert_eq!(t.eval(f64::NAN), DVec3::ZERO);
    }

    #[test]
    fn a_table_at_rest_is_the_full_table_at_d_1() {
        for s in [
            Spectrum::blackbody(4000.0),
            uplift_reflectance(DVec3::new(0.8, 0.2, 0.1)),
        ] {
            let (full, rest) = (DopplerTable::new(&s), DopplerTable::at_rest(&s));
            let at = DopplerTable::locate(1.0).expect("D = 1 is tabulated");
            assert_eq!(rest.at(at).to_array(), full.at(at).to_array());
            for i in [at.0, at.0 + 1] {
                assert_eq!(rest.sample(i).to_array(), full.sample(i).to_array());
                assert!(rest.sample(i).length() > 0.0);
            }
            assert_eq!(rest.eval(1.01), DVec3::ZERO, "only D = 1 is computed");
        }
    }

    #[test]
    fn display_color_keeps_hue() {
        let c = display_color(DVec3::new(4.0, 2.0, -1.0));
        assert_eq!(c, DVec3::new(1.0, 0.5, 0.0));
    }
}
