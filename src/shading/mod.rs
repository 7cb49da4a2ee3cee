//! Rest-frame illumination and the colour the observer sees, per vertex — and per texel of a
//! textured surface ([`bake`], same model at every texel).
//!
//! ## Illumination (once per object while its velocity is constant)
//!
//! This section is the model of distant lights on inertial bodies without shadows; point lamps,
//! shadows and bodies whose rest frame changes are lit point by point ([`lamps`], the same
//! colour model with each point's own incidence of every light).
//!
//! Lights are infinitely distant and given in the world frame. In the rest frame of an object
//! moving with β, a light in direction l̂ (towards the light) is seen in the aberrated direction
//! l̂' — the photon 4-momentum (1, −l̂) boosted into the rest frame — so that
//! cos α' = (cos α + β)/(1 + β cos α) (Betts 1998, eq. 13, here in 3-D), and its frequencies are
//! multiplied by D_l = γ(1 + β·l̂). Its spectral irradiance becomes E'_λ(λ) = D_l³ E_λ(λ D_l)
//! ([`Spectrum::beam_shifted`], bolometric D_l² as for any plane wave): a Rayleigh–Jeans light
//! (λ⁻⁴ over the whole grid) keeps its colour and only dims by 1/D_l; blackbody and flat
//! (CIE illuminant E, 360–830 nm) lights change colour. Lambert shading uses the rest-frame normal: weight max(0, n̂·l̂').
//! With `illumination_aberration = false` the world-frame direction and spectrum are used.
//!
//! ## What is seen (per frame)
//!
//! The emitted spectral radiance of a vertex is
//! L(λ) = ρ(λ) [Σ_k I_k max(0, n̂·l̂'_k) S'_k(λ) + A · D65(λ)] + E(λ), with ρ the reflectance
//! (RGB albedo uplifted by Smits 1999, or Betts' bands interpolated), S_k each light normalised
//! so that a white surface facing it at rest has Y = 1, A the ambient intensity and E the
//! blackbody emission. It is a fixed linear mix of a few basis spectra per object, so each basis
//! gets one [`DopplerTable`] and per vertex only a weighted sum of table look-ups remains.
//!
//! The observed radiance with colour Doppler factor D_c = D^(1/shift_compress) is
//! D_c⁵ L(λ D_c) with `searchlight`, L(λ D_c) without; with `doppler = false` the spectrum is
//! not shifted and `searchlight` scales it by the bolometric D⁴; with both off the colour is
//! computed once. Betts' five-band model does the same on five samples of L_ν at the band
//! frequencies (infrared, red, green, blue, ultraviolet), interpolating linearly in frequency
//! between bands and reading red, green and blue at their own frequencies; there the
//! per-frequency law L_ν,obs(ν) = D³ L_ν(ν/D) applies.

mod bake;
mod bands;
pub mod lamps;

pub use bake::{bake, BakeInput, TexelLight, TexelLights, DILATION};
pub use bands::{albedo_bands, band_value, bands_reflectance, BAND_FREQUENCIES_THZ};
use bands::{bands, light_bands, BandTerms};
use lamps::LampModel;
pub use lamps::{Incidence, LAMP_PER_OCTAVE, SEEN_PER_OCTAVE};

use crate::kinematics::{Beta, Boost, Event};
use crate::scene::{
    ColourModel, ColourSpec, Effects, EmissionSpec, LightSpec, LightSpectrum, Lighting,
};
use crate::spectrum::{
    d65, smits_basis, smits_weights, xyz_to_linear_srgb, DopplerTable, Spectrum,
};
use glam::DVec3;
use rayon::prelude::*;
use std::sync::{Arc, OnceLock};

/// The default albedo of an object whose scene entry and mesh give none.
pub const DEFAULT_ALBEDO: DVec3 = DVec3::new(0.8, 0.8, 0.8);

/// CIE illuminant E: equal energy per wavelength over the visible range 360–830 nm, none outside.
/// Unlike a power law spanning the whole grid, a shift moves part of it out of view, so its colour
/// changes with D.
pub fn equal_energy() -> Spectrum {
    Spectrum::from_fn(|l| {
        if (360.0..=830.0).contains(&l) {
            1.0
        } else {
            0.0
        }
    })
}

/// A light's world-frame spectrum normalised so that a white surface facing it has Y = 1.
pub fn light_spectrum(s: LightSpectrum) -> Spectrum {
    let raw = match s {
        LightSpectrum::RayleighJeans => Spectrum::rayleigh_jeans(),
        LightSpectrum::Flat => equal_energy(),
        LightSpectrum::Blackbody { temperature_k } => Spectrum::blackbody(temperature_k),
    };
    let y = raw.xyz().y;
    raw.scaled(1.0 / y)
}

/// D65 normalised to Y = 1: the ambient illuminant.
pub fn ambient_spectrum() -> &'static Spectrum {
    static S: OnceLock<Spectrum> = OnceLock::new();
    S.get_or_init(|| {
        let d = d65();
        d.scaled(1.0 / d.xyz().y)
    })
}

/// Luminance of Planck's law at 6504 K: the unit of emission `radiance`.
fn emission_unit() -> f64 {
    static Y: OnceLock<f64> = OnceLock::new();
    *Y.get_or_init(|| Spectrum::blackbody(6504.0).xyz().y)
}

/// The emission spectrum of a self-luminous surface.
pub fn emission_spectrum(e: EmissionSpec) -> Spectrum {
    Spectrum::blackbody(e.temperature_k).scaled(e.radiance / emission_unit())
}

/// Per-channel factors that make a white surface at rest, facing every light, neutral: the
/// luminance of its linear sRGB divided by each channel.
pub fn white_balance(lighting: &Lighting) -> DVec3 {
    // Every light counts, a point lamp as it lights a surface at rest at distance 1.
    let mut white = ambient_spectrum().scaled(lighting.ambient);
    for l in &lighting.lights {
        white = Spectrum::mix(&[white, light_spectrum(l.spectrum)], &[1.0, l.intensity]);
    }
    let xyz = white.xyz();
    let rgb = xyz_to_linear_srgb(xyz);
    if rgb.min_element() > 0.0 {
        DVec3::splat(xyz.y) / rgb
    } else {
        DVec3::ONE
    }
}

/// A light as seen in the rest frame of an object moving with `beta`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RestFrameLight {
    /// Unit vector towards the light, rest frame.
    pub direction: DVec3,
    /// Frequency ratio ν_rest/ν_world = γ(1 + β·l̂).
    pub doppler: f64,
}

/// Aberration and Doppler shift of a distant light for an object moving with `beta`.
pub fn rest_frame_light(direction: DVec3, beta: Beta) -> RestFrameLight {
    // Photon 4-momentum (1, −l̂) boosted into the rest frame.
    let k = Boost::new(beta).apply(Event::new(1.0, -direction));
    RestFrameLight {
        direction: -k.x / k.t,
        doppler: k.t,
    }
}

/// Per-vertex inputs of the colour plan.
#[derive(Debug, Clone, Copy)]
pub struct SurfaceInput<'a> {
    /// Rest-frame unit normals, one per vertex.
    pub normals: &'a [DVec3],
    /// Uniform reflectance: RGB albedo or bands (bands win). `None` with `vertex_albedo`.
    pub albedo: Option<DVec3>,
    /// Betts' bands of the object, if it gives them.
    pub bands: Option<[f64; 5]>,
    /// Per-vertex RGB albedo (mesh colours), used when `albedo` and `bands` are `None`.
    pub vertex_albedo: Option<&'a [DVec3]>,
    /// Self-luminous emission.
    pub emission: Option<EmissionSpec>,
    /// Object velocity.
    pub beta: Beta,
}

/// How a vertex's colour follows from its Doppler factor.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Law {
    /// Shifted spectrum × D_c^power.
    Shift { power: i32 },
    /// Rest colour × D⁴ (searchlight without Doppler colour).
    Brightness,
}

/// Where a basis spectrum's weight comes from.
#[derive(Debug, Clone, Copy)]
enum Source {
    /// A light: intensity × Lambert factor with its rest-frame direction.
    Light { direction: DVec3, intensity: f64 },
    /// Ambient light of this intensity.
    Ambient(f64),
    /// Self-luminous emission (weight 1).
    Emission,
}

/// How a surface point's reflectance weights follow from its albedo.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Reflectance {
    /// One reflectance for the whole object (weight 1).
    Uniform,
    /// Per-point RGB albedo as Smits' seven basis weights.
    Smits,
}

/// The weights of a spectral plan's basis spectra at a surface point: one function for mesh
/// vertices and for traced points alike.
#[derive(Debug, Clone)]
struct Terms {
    reflectance: Reflectance,
    /// Per basis spectrum: its reflectance index (Smits basis j, or 0) and its source.
    terms: Vec<(usize, Source)>,
}

impl Terms {
    fn weights(&self, normal: DVec3, albedo: DVec3, out: &mut [f64]) {
        let smits = (self.reflectance == Reflectance::Smits).then(|| smits_weights(albedo));
        for (w, (j, source)) in out.iter_mut().zip(&self.terms) {
            let r = smits.map_or(1.0, |s| s[*j]);
            *w = match *source {
                Source::Light {
                    direction,
                    intensity,
                } => intensity * lambert(normal, direction) * r,
                Source::Ambient(a) => a * r,
                Source::Emission => 1.0,
            };
        }
    }
}

#[derive(Debug, Clone)]
enum Model {
    /// Σ_b weights[v·k + b] · table_b(D_c), the k basis tables interleaved sample by sample
    /// and already turned into exposed linear sRGB (the colour transform is linear), so a vertex
    /// reads one contiguous run of the table.
    Spectral {
        k: usize,
        table: Vec<DVec3>,
        /// Only the samples D = 1 interpolates are in `table` ([`DopplerTable::at_rest`]).
        at_rest: bool,
        weights: Vec<f64>,
        terms: Terms,
    },
    /// Five emitted bands per vertex.
    Bands {
        emitted: Vec<[f64; 5]>,
        terms: BandTerms,
    },
}

/// The per-object colour plan: built once, evaluated per frame from each vertex's D.
#[derive(Debug, Clone)]
pub struct ColourPlan {
    model: Model,
    /// Colours cannot change between frames (no Doppler colour, no searchlight).
    constant: bool,
    law: Law,
    compress: f64,
    /// Per-channel factor on linear sRGB: exposure × white balance.
    exposure: DVec3,
    /// Colour at D = 1 (linear sRGB × exposure), per vertex (shared with frames when colours
    /// cannot change).
    rest: Arc<Vec<DVec3>>,
    /// Lights whose incidence each point brings ([`ColourPlan::lit_points`]); `None` when the
    /// lights are bases of the plan.
    lamps: Option<Arc<LampModel>>,
}

/// Shared Doppler tables, keyed by the exact bits of their spectrum.
#[derive(Debug, Default)]
pub struct TableCache {
    tables: std::collections::HashMap<u64, Vec<(Spectrum, Arc<DopplerTable>)>>,
    /// Lamp tables (reflectance × light over D_l and D_c), compared whole.
    lamps: Vec<Arc<lamps::LampTable>>,
}

impl TableCache {
    /// The lamp table of `reflectance` under `light`, shared with every plan that needs it.
    fn lamp_table(
        &mut self,
        reflectance: &Spectrum,
        light: &Spectrum,
        at_rest: bool,
        exposure: DVec3,
    ) -> Arc<lamps::LampTable> {
        if let Some(t) = self
            .lamps
            .iter()
            .find(|t| t.is(reflectance, light, at_rest, exposure))
        {
            return t.clone();
        }
        let t = Arc::new(lamps::LampTable::new(
            reflectance.clone(),
            light.clone(),
            at_rest,
            exposure,
        ));
        self.lamps.push(t.clone());
        t
    }

    fn get(&mut self, s: Spectrum) -> Arc<DopplerTable> {
        use std::hash::{Hash, Hasher};
        let mut h = std::collections::hash_map::DefaultHasher::new();
        for i in (0..crate::spectrum::GRID_LEN).step_by(7) {
            s.sample(crate::spectrum::grid_wavelength_nm(i))
                .to_bits()
                .hash(&mut h);
        }
        let bucket = self.tables.entry(h.finish()).or_default();
        if let Some((_, t)) = bucket.iter().find(|(k, _)| *k == s) {
            return t.clone();
        }
        let t = Arc::new(DopplerTable::new(&s));
        bucket.push((s, t.clone()));
        t
    }
}

struct Lit {
    /// Per light: rest-frame direction and normalised rest-frame irradiance spectrum.
    lights: Vec<(DVec3, Spectrum, LightSpec, f64)>,
}

/// The distant lights of `lighting` (point lamps are never bases of a plan).
fn distant(lighting: &Lighting) -> impl Iterator<Item = (DVec3, &LightSpec)> {
    lighting
        .lights
        .iter()
        .filter_map(|l| l.direction().map(|d| (d, l)))
}

fn lit(lighting: &Lighting, beta: Beta, effects: &Effects) -> Lit {
    Lit {
        lights: distant(lighting)
            .map(|(direction, l)| {
                let s = light_spectrum(l.spectrum);
                if effects.illumination_aberration && !beta.is_zero() {
                    let r = rest_frame_light(direction, beta);
                    (r.direction, s.beam_shifted(r.doppler), l.clone(), r.doppler)
                } else {
                    (direction, s, l.clone(), 1.0)
                }
            })
            .collect(),
    }
}

fn lambert(n: DVec3, l: DVec3) -> f64 {
    n.dot(l).max(0.0)
}

impl ColourPlan {
    /// Builds the plan of one object.
    pub fn new(
        surface: &SurfaceInput<'_>,
        lighting: &Lighting,
        colour: &ColourSpec,
        effects: &Effects,
        cache: &mut TableCache,
    ) -> ColourPlan {
        ColourPlan::exposed(surface, lighting, lighting, colour, effects, cache)
    }

    /// The plan of what an emissive texture's texels send, for surface points
    /// ([`ColourPlan::observed_at`] with the texel's linear RGB as `albedo`): a texel e emits
    /// ρ_e(λ) · D65(λ), ρ_e its Smits uplift and D65 normalised to luminance 1, so that a white
    /// texel (1, 1, 1) emits daylight of luminance 1 — as bright as a white surface facing a light
    /// of intensity 1 — and is seen Doppler-shifted and searchlight-scaled like any emitter.
    /// Exposure and white balance are those of the object's own plan under `lighting`.
    pub fn texel_emission(
        lighting: &Lighting,
        colour: &ColourSpec,
        effects: &Effects,
        beta: Beta,
        cache: &mut TableCache,
    ) -> ColourPlan {
        let glow = Lighting {
            lights: Vec::new(),
            ambient: 1.0,
        };
        let surface = SurfaceInput {
            normals: &[],
            albedo: None,
            bands: None,
            vertex_albedo: Some(&[]),
            emission: None,
            beta,
        };
        ColourPlan::exposed(&surface, &glow, lighting, colour, effects, cache)
    }

    /// [`ColourPlan::new`] with the bases of `lighting` and the white balance of `balance`.
    fn exposed(
        surface: &SurfaceInput<'_>,
        lighting: &Lighting,
        balance: &Lighting,
        colour: &ColourSpec,
        effects: &Effects,
        cache: &mut TableCache,
    ) -> ColourPlan {
        let law = match (effects.doppler, effects.searchlight) {
            (true, true) => Law::Shift {
                power: if colour.model == ColourModel::Bands {
                    3
                } else {
                    5
                },
            },
            (true, false) => Law::Shift { power: 0 },
            (false, true) => Law::Brightness,
            (false, false) => Law::Brightness,
        };
        let varies = effects.doppler || effects.searchlight;
        let lit = lit(lighting, surface.beta, effects);
        let n = surface.normals.len();
        let mut exposure = DVec3::splat(colour.exposure);
        if colour.white_balance && colour.model == ColourModel::Spectral {
            exposure *= white_balance(balance);
        }
        let mut plan = match colour.model {
            ColourModel::Spectral => spectral(
                surface,
                lighting,
                &lit,
                cache,
                n,
                exposure,
                !effects.doppler,
            ),
            ColourModel::Bands => bands(surface, lighting, &lit, n),
        };
        plan.law = law;
        plan.exposure = exposure;
        plan.compress = colour.shift_compress;
        plan.rest = Arc::new(
            (0..n)
                .into_par_iter()
                .with_min_len(PARALLEL_CHUNK)
                .map(|v| plan.shifted(v, 1.0))
                .collect(),
        );
        plan.constant = !varies;
        plan
    }

    /// The plan of an object whose surface points are each lit their own way: every light (a
    /// point lamp, a distant light on a body whose rest frame changes, any light when shadows
    /// are on) reaches a point as the [`Incidence`] its caller computed at the point's emission
    /// event ([`ColourPlan::observed_lit`]). Ambient light and emission are as in
    /// [`ColourPlan::new`]; white balance and exposure are those of the whole `lighting`.
    pub fn lit_points(
        surface: &SurfaceInput<'_>,
        lighting: &Lighting,
        colour: &ColourSpec,
        effects: &Effects,
        cache: &mut TableCache,
    ) -> ColourPlan {
        let unlit = Lighting {
            lights: Vec::new(),
            ambient: lighting.ambient,
        };
        let points = SurfaceInput {
            normals: &[],
            vertex_albedo: surface.vertex_albedo.map(|_| &[][..]),
            ..*surface
        };
        let mut plan = ColourPlan::exposed(&points, &unlit, lighting, colour, effects, cache);
        let model = match &plan.model {
            Model::Spectral { at_rest, .. } => {
                let (reflectances, reflectance) = reflectance_bases(surface);
                LampModel::spectral(
                    &reflectances,
                    reflectance,
                    &lighting.lights,
                    (*at_rest, plan.exposure),
                    cache,
                )
            }
            Model::Bands { terms, .. } => LampModel::bands(terms, &lighting.lights),
        };
        plan.lamps = Some(Arc::new(model));
        plan
    }

    /// Whether the plan's points bring their own [`Incidence`]s ([`ColourPlan::lit_points`]).
    pub fn is_lit_per_point(&self) -> bool {
        self.lamps.is_some()
    }

    /// The observed colour of a surface point lit as `incidences` say (one per light of the
    /// scene, in its order), with rest-frame unit `normal` and `albedo`, seen with Doppler factor
    /// `d`: [`ColourPlan::observed_at`] with each light's direction, shift and strength the
    /// point's own. For a plan made by [`ColourPlan::lit_points`].
    pub fn observed_lit(
        &self,
        normal: DVec3,
        albedo: DVec3,
        d: f64,
        incidences: &[Incidence],
    ) -> DVec3 {
        let lamps = self
            .lamps
            .as_ref()
            .expect("a plan made by ColourPlan::lit_points");
        let at = |dc: f64| match &self.model {
            Model::Spectral { k, terms, .. } => {
                let mut w = [0.0; 64];
                terms.weights(normal, albedo, &mut w[..*k]);
                self.spectral_shifted(&w[..*k], dc)
                    + lamps.spectral_at(normal, albedo, dc, incidences)
            }
            Model::Bands { terms, .. } => {
                let mut e = terms.emitted(normal, albedo);
                let lit = lamps.bands_at(normal, albedo, incidences);
                for (e, l) in e.iter_mut().zip(lit) {
                    *e += l;
                }
                self.bands_shifted(&e, dc)
            }
        };
        if self.constant {
            return at(1.0);
        }
        self.apply_law(|| at(1.0), d, at)
    }

    /// True when colours cannot change between frames (no Doppler colour, no searchlight).
    pub fn is_constant(&self) -> bool {
        self.constant
    }

    /// The colour of every vertex at D = 1.
    pub fn rest_colors(&self) -> &[DVec3] {
        &self.rest
    }

    /// [`ColourPlan::rest_colors`], shared rather than borrowed.
    pub fn shared_rest_colors(&self) -> Arc<Vec<DVec3>> {
        self.rest.clone()
    }

    /// Linear sRGB × exposure of vertex `v` for the spectrum shifted by `dc` (no power of D).
    #[inline]
    fn shifted(&self, v: usize, dc: f64) -> DVec3 {
        match &self.model {
            Model::Spectral { k, weights, .. } => {
                self.spectral_shifted(&weights[v * k..(v + 1) * k], dc)
            }
            Model::Bands { emitted, .. } => self.bands_shifted(&emitted[v], dc),
        }
    }

    #[inline]
    fn spectral_shifted(&self, w: &[f64], dc: f64) -> DVec3 {
        let Model::Spectral {
            k, table, at_rest, ..
        } = &self.model
        else {
            unreachable!("spectral model")
        };
        assert!(
            !at_rest || dc == 1.0,
            "a table at rest looked up at D = {dc}"
        );
        let Some((i, t)) = DopplerTable::locate(dc) else {
            return DVec3::ZERO;
        };
        let k = *k;
        let (lo, hi) = (&table[i * k..(i + 1) * k], &table[(i + 1) * k..(i + 2) * k]);
        let mut rgb = DVec3::ZERO;
        for b in 0..k {
            rgb += w[b] * (lo[b] + (hi[b] - lo[b]) * t);
        }
        rgb
    }

    fn bands_shifted(&self, e: &[f64; 5], dc: f64) -> DVec3 {
        let rgb = [1, 2, 3].map(|c| band_value(e, BAND_FREQUENCIES_THZ[c] / dc));
        DVec3::from_array(rgb) * self.exposure
    }

    /// The observed colour of vertex `v` seen with Doppler factor `d`: unclamped linear sRGB.
    #[inline]
    pub fn observed(&self, v: usize, d: f64) -> DVec3 {
        if self.constant {
            return self.rest[v];
        }
        self.apply_law(|| self.rest[v], d, |dc| self.shifted(v, dc))
    }

    /// Σₖ `weights[k]` · [`ColourPlan::observed`]`(corners[k], d)`, bit for bit, with what the
    /// corners share at one D (the Doppler tables' values there) looked up once: the colour of
    /// a vertex the subdivision added.
    pub fn observed_mix(&self, corners: [usize; 3], weights: [f64; 3], d: f64) -> DVec3 {
        let separately = || {
            (0..3).fold(DVec3::ZERO, |sum, k| {
                sum + self.observed(corners[k], d) * weights[k]
            })
        };
        let Model::Spectral {
            k,
            table,
            weights: w,
            at_rest,
            ..
        } = &self.model
        else {
            return separately();
        };
        if self.constant || *at_rest || *k > 64 {
            return separately();
        }
        let dc = if self.compress == 1.0 {
            d
        } else {
            d.powf(1.0 / self.compress)
        };
        let Law::Shift { power } = self.law else {
            return separately();
        };
        if dc == 1.0 {
            return separately();
        }
        // The tables at dc, as `spectral_shifted` interpolates them.
        let k = *k;
        let mut at = [DVec3::ZERO; 64];
        if let Some((i, t)) = DopplerTable::locate(dc) {
            let (lo, hi) = (&table[i * k..(i + 1) * k], &table[(i + 1) * k..(i + 2) * k]);
            for b in 0..k {
                at[b] = lo[b] + (hi[b] - lo[b]) * t;
            }
        } else {
            return separately();
        }
        let scale = dc.powi(power);
        (0..3).fold(DVec3::ZERO, |sum, c| {
            let wv = &w[corners[c] * k..(corners[c] + 1) * k];
            let mut rgb = DVec3::ZERO;
            for b in 0..k {
                rgb += wv[b] * at[b];
            }
            let seen = rgb * scale;
            let seen = if seen.is_finite() { seen } else { DVec3::ZERO };
            sum + seen * weights[c]
        })
    }

    /// The observed colour of any surface point of the object, given its rest-frame unit normal
    /// and (for objects coloured per vertex) its RGB albedo, seen with Doppler factor `d`: the
    /// same model as [`ColourPlan::observed`], evaluated where no vertex is (the reference ray
    /// tracer's hit points). A plan built for points has every light's basis, whichever way
    /// the mesh's vertices face.
    pub fn observed_at(&self, normal: DVec3, albedo: DVec3, d: f64) -> DVec3 {
        assert!(
            self.lamps.is_none(),
            "a plan lit point by point is read with observed_lit"
        );
        let at = |dc: f64| match &self.model {
            Model::Spectral { k, terms, .. } => {
                let mut w = [0.0; 64];
                assert!(*k <= w.len(), "at most 64 basis spectra per object");
                terms.weights(normal, albedo, &mut w[..*k]);
                self.spectral_shifted(&w[..*k], dc)
            }
            Model::Bands { terms, .. } => self.bands_shifted(&terms.emitted(normal, albedo), dc),
        };
        if self.constant {
            return at(1.0);
        }
        self.apply_law(|| at(1.0), d, at)
    }

    /// Colour Doppler factor, then the law: `rest` is the colour at D = 1, `shifted(dc)` the
    /// spectrum shifted by D_c without any power of D.
    #[inline]
    fn apply_law(
        &self,
        rest: impl FnOnce() -> DVec3,
        d: f64,
        shifted: impl Fn(f64) -> DVec3,
    ) -> DVec3 {
        let dc = if self.compress == 1.0 {
            d
        } else {
            d.powf(1.0 / self.compress)
        };
        let c = match self.law {
            Law::Brightness => rest() * (dc * dc) * (dc * dc),
            Law::Shift { power } => {
                if dc == 1.0 {
                    rest() * dc.powi(power)
                } else {
                    shifted(dc) * dc.powi(power)
                }
            }
        };
        if c.is_finite() {
            c
        } else {
            DVec3::ZERO
        }
    }
}

/// Per vertex: normal and albedo (the object's, or the vertex's own).
/// The normal and albedo of every vertex, in parallel (vertex order kept where collected).
fn vertex_points<'a>(
    surface: &'a SurfaceInput<'_>,
) -> impl IndexedParallelIterator<Item = (DVec3, DVec3)> + 'a {
    let uniform = surface.albedo.unwrap_or(DEFAULT_ALBEDO);
    surface
        .normals
        .par_iter()
        .enumerate()
        .with_min_len(PARALLEL_CHUNK)
        .map(move |(v, n)| {
            let a = match (surface.bands, surface.albedo, surface.vertex_albedo) {
                (None, None, Some(c)) => c[v],
                _ => uniform,
            };
            (*n, a)
        })
}

/// Vertices per parallel task in the per-vertex passes.
const PARALLEL_CHUNK: usize = 4096;

/// Reflectance bases: one uniform reflectance, or Smits' seven for per-vertex albedo.
fn reflectance_bases(surface: &SurfaceInput<'_>) -> (Vec<Spectrum>, Reflectance) {
    match (surface.bands, surface.albedo, surface.vertex_albedo) {
        (Some(b), _, _) => (vec![bands_reflectance(&b)], Reflectance::Uniform),
        (None, Some(a), _) => (
            vec![crate::spectrum::uplift_reflectance(a)],
            Reflectance::Uniform,
        ),
        (None, None, Some(_)) => (
            (0..7).map(|j| smits_basis(j).clone()).collect(),
            Reflectance::Smits,
        ),
        (None, None, None) => (
            vec![crate::spectrum::uplift_reflectance(DEFAULT_ALBEDO)],
            Reflectance::Uniform,
        ),
    }
}

fn spectral(
    surface: &SurfaceInput<'_>,
    lighting: &Lighting,
    lit: &Lit,
    cache: &mut TableCache,
    n: usize,
    exposure: DVec3,
    at_rest: bool,
) -> ColourPlan {
    let (reflectances, reflectance) = reflectance_bases(surface);
    let mut candidates: Vec<(Spectrum, (usize, Source))> = Vec::new();
    for (j, rho) in reflectances.iter().enumerate() {
        for (dir, s, spec, _) in &lit.lights {
            let source = Source::Light {
                direction: *dir,
                intensity: spec.intensity,
            };
            candidates.push((rho.times(s), (j, source)));
        }
        if lighting.ambient > 0.0 {
            candidates.push((
                rho.times(ambient_spectrum()),
                (j, Source::Ambient(lighting.ambient)),
            ));
        }
    }
    if let Some(e) = surface.emission {
        if e.radiance > 0.0 {
            candidates.push((emission_spectrum(e), (0, Source::Emission)));
        }
    }
    // A mesh keeps only the bases some vertex uses; a plan for points (no vertices) keeps all.
    let all = Terms {
        reflectance,
        terms: candidates.iter().map(|(_, t)| *t).collect(),
    };
    // Whether some vertex uses each candidate: an order-free "or" over the vertices.
    let or = |mut a: Vec<bool>, b: Vec<bool>| {
        a.iter_mut().zip(b).for_each(|(a, b)| *a |= b);
        a
    };
    let used = vertex_points(surface)
        .fold(
            || (vec![false; candidates.len()], vec![0.0; candidates.len()]),
            |(mut used, mut column), (normal, albedo)| {
                all.weights(normal, albedo, &mut column);
                for (u, w) in used.iter_mut().zip(&column) {
                    *u |= *w != 0.0;
                }
                (used, column)
            },
        )
        .map(|(used, _)| used)
        .reduce(|| vec![n == 0; candidates.len()], or);
    let (bases, terms): (Vec<Spectrum>, Vec<(usize, Source)>) = candidates
        .into_iter()
        .zip(&used)
        .filter(|(_, u)| **u)
        .map(|(c, _)| c)
        .unzip();
    let terms = Terms { reflectance, terms };
    let k = bases.len();
    let mut weights = vec![0.0; n * k];
    if k > 0 {
        weights
            .par_chunks_mut(k)
            .zip(vertex_points(surface))
            .for_each(|(w, (normal, albedo))| terms.weights(normal, albedo, w));
    }
    // Without Doppler colour every law looks the tables up at D = 1 only.
    let tables: Vec<Arc<DopplerTable>> = bases
        .into_iter()
        .map(|s| {
            if at_rest {
                Arc::new(DopplerTable::at_rest(&s))
            } else {
                cache.get(s)
            }
        })
        .collect();
    let samples = DopplerTable::SAMPLES;
    let mut table = Vec::with_capacity(samples * k);
    for i in 0..samples {
        for t in &tables {
            table.push(xyz_to_linear_srgb(t.sample(i)) * exposure);
        }
    }
    ColourPlan {
        model: Model::Spectral {
            k,
            table,
            at_rest,
            weights,
            terms,
        },
        constant: false,
        law: Law::Shift { power: 5 },
        compress: 1.0,
        exposure: DVec3::ONE,
        rest: Arc::default(),
        lamps: None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn aberration_matches_betts_equation_13() {
        // Light at 90° to the motion: cos α = 0, so cos α' = β.
        let beta = Beta::new(DVec3::new(0.8, 0.0, 0.0)).unwrap();
        let r = rest_frame_light(DVec3::Y, beta);
        assert!((r.direction.x - 0.8).abs() < 1e-12);
        assert!((r.direction.length() - 1.0).abs() < 1e-12);
        // Head-on light (towards +x, the direction of motion): blue-shifted by √((1+β)/(1−β)).
        let r = rest_frame_light(DVec3::X, beta);
        assert!((r.doppler - 3.0).abs() < 1e-12);
        for cos_a in [-0.9, -0.3, 0.0, 0.4, 0.95] {
            let l = DVec3::new(cos_a, (1.0f64 - cos_a * cos_a).sqrt(), 0.0);
            let r = rest_frame_light(l, beta);
            let expected = (cos_a + 0.8) / (1.0 + 0.8 * cos_a);
            assert!((r.direction.x - expected).abs() < 1e-12);
        }
    }

    #[test]
    fn band_interpolation_is_linear_in_frequency() {
        let b = [0.0, 1.0, 2.0, 4.0, 8.0];
        assert_eq!(band_value(&b, 430.0), 1.0);
        assert!((band_value(&b, 490.0) - 1.5).abs() < 1e-12);
        assert_eq!(band_value(&b, 299.0), 0.0);
        assert_eq!(band_value(&b, 831.0), 0.0);
    }
}
