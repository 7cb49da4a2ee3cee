//! The scene file: a TOML description of objects, their motion and the observer, parsed and
//! validated at the boundary into a [`SceneDescription`].
//!
//! Every error carries the location it comes from ([`FileLoc`]: file, line, column), in the
//! manner of pbrt-v4's `FileLoc`: malformed TOML, unknown keys, non-finite numbers, |β| ≥ 1,
//! duplicate object names, empty time ranges, bad camera settings. This module reads no files: the
//! caller hands it the text and the name to report.
//!
//! The format (keys and meanings) is documented in the README; units: lengths in any unit, `c`
//! in scene length per scene time, velocities as fractions of c.

use crate::kinematics::{Beta, BetaError, Motion};
use crate::mesh::Builtin;
use glam::{DMat3, DVec3};
use serde::Deserialize;
use std::fmt;
use toml::Spanned;

/// A position in a scene file (1-based line and column).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FileLoc {
    /// The file name as given by the caller.
    pub file: String,
    /// 1-based line.
    pub line: usize,
    /// 1-based column (in characters).
    pub column: usize,
}

impl fmt::Display for FileLoc {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}:{}:{}", self.file, self.line, self.column)
    }
}

/// What kind of problem a [`SceneError`] reports.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SceneErrorKind {
    /// Malformed TOML, an unknown key, or a value of the wrong type.
    Syntax,
    /// NaN or infinity where a finite number is needed.
    NonFinite,
    /// A velocity at or above the speed of light.
    NotSubluminal,
    /// A value outside its allowed range (frames = 0, end < start, fov, resolution, …).
    OutOfRange,
    /// Two objects with the same name.
    DuplicateName,
    /// A `mesh` value that is not a builtin or a supported file type.
    BadMesh,
}

/// A scene-file error with its location.
#[derive(Debug, Clone, PartialEq)]
pub struct SceneError {
    /// What went wrong, in general.
    pub kind: SceneErrorKind,
    /// Where, when known.
    pub location: Option<FileLoc>,
    /// The message, naming the key, object and value at fault.
    pub message: String,
}

impl fmt::Display for SceneError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match &self.location {
            Some(loc) => write!(f, "{loc}: {}", self.message),
            None => write!(f, "{}", self.message),
        }
    }
}

impl std::error::Error for SceneError {}

/// Which physical effects the scene calls for. Each defaults to `true`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, serde::Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct Effects {
    /// Lorentz contraction of moving objects. Off: objects keep their rest shape in the world
    /// frame (a non-physical teaching mode).
    pub contraction: bool,
    /// Light travel time. Off: the observer sees the simultaneous (measured) picture in its own
    /// frame.
    pub light_delay: bool,
    /// Doppler shift of colour.
    pub doppler: bool,
    /// Searchlight (D⁵ radiance) scaling.
    pub searchlight: bool,
    /// Aberration of the illumination in each object's rest frame.
    pub illumination_aberration: bool,
}

impl Effects {
    /// Everything on.
    pub const ALL: Effects = Effects {
        contraction: true,
        light_delay: true,
        doppler: true,
        searchlight: true,
        illumination_aberration: true,
    };
}

impl Default for Effects {
    fn default() -> Self {
        Effects::ALL
    }
}

/// The frame times.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TimeSpec {
    /// Observer proper time of frame 0 (scene time units).
    pub start: f64,
    /// Observer proper time of the last frame.
    pub end: f64,
    /// Number of frames, ≥ 1.
    pub frames: u32,
    /// Playback rate for renderers (frames per second of playback). Default value: 24.
    pub fps: f64,
}

impl TimeSpec {
    /// Observer proper time of frame `k`: start + k (end − start)/(frames − 1).
    pub fn observer_time(&self, k: u32) -> f64 {
        if self.frames <= 1 {
            self.start
        } else {
            self.start + (self.end - self.start) * f64::from(k) / f64::from(self.frames - 1)
        }
    }
}

/// The observer and its camera.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ObserverSpec {
    /// World position at world time 0 (its clock reads 0 there).
    pub position: DVec3,
    /// World-frame velocity.
    pub beta: Beta,
    /// Viewing direction inside the observer frame (unit).
    pub look: DVec3,
    /// Up direction (unit, orthogonal to `look`).
    pub up: DVec3,
    /// Vertical field of view in degrees, in (0, 180).
    pub fov_deg: f64,
    /// Image size in pixels (width, height), both ≥ 1.
    pub resolution: [u32; 2],
}

/// Where an object's mesh comes from.
#[derive(Debug, Clone, PartialEq)]
pub enum MeshSource {
    /// `builtin:<name>`.
    Builtin {
        /// The shape.
        shape: Builtin,
        /// Its resolution.
        segments: u32,
    },
    /// A path to an .obj, .gltf or .glb file, relative to the scene file.
    File(String),
}

/// Rest-frame orientation from XYZ Euler angles in degrees: rotate about X, then Y, then Z.
pub fn euler_xyz_deg(angles: DVec3) -> DMat3 {
    let r = angles * (std::f64::consts::PI / 180.0);
    DMat3::from_rotation_z(r.z) * DMat3::from_rotation_y(r.y) * DMat3::from_rotation_x(r.x)
}

/// One object of the scene.
#[derive(Debug, Clone, PartialEq)]
pub struct ObjectSpec {
    /// Unique name; becomes the glTF node name.
    pub name: String,
    /// Mesh source.
    pub mesh: MeshSource,
    /// Rest-frame scale per axis (non-zero).
    pub scale: DVec3,
    /// Rest-frame orientation, XYZ Euler angles in degrees (rotate about X, then Y, then Z).
    pub rotation_deg: DVec3,
    /// World position of the object origin at world time 0.
    pub position: DVec3,
    /// World-frame velocity.
    pub beta: Beta,
    /// Linear RGB albedo; `None` uses `bands`, the mesh file's colours or a neutral grey.
    pub albedo: Option<DVec3>,
    /// Betts' five-band reflectance (infrared, red, green, blue, ultraviolet).
    pub bands: Option<[f64; 5]>,
    /// Self-luminous blackbody emission, added to reflected light.
    pub emission: Option<EmissionSpec>,
    /// How the object moves (internal units). Default: inertial from `position` with `beta`.
    /// For the other kinds `position` and `beta` are the reference point's at world time 0.
    pub motion: Motion,
    /// Marks on the surface lit as functions of the object's proper time (Betts' LCD clock).
    pub patterns: Vec<PatternSpec>,
    /// Where the object's table starts in the scene file.
    pub location: FileLoc,
}

impl ObjectSpec {
    /// The rest-frame orientation: [`euler_xyz_deg`] of `rotation_deg`.
    pub fn rotation(&self) -> DMat3 {
        euler_xyz_deg(self.rotation_deg)
    }
}

/// A clock hand on an object's surface: the surface points within a strip of `length` ×
/// `width` from the object's origin, in the plane perpendicular to `axis`, pointing at angle
/// `phase + 2π τ / period` (counter-clockwise about `axis`, from the in-plane direction
/// `axis × z` — or `axis × x` when `axis` is along z), emit `emission` while τ — each point's
/// own clock reading at emission — puts the hand over them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PatternSpec {
    /// Hand length from the origin (rest frame, after scale).
    pub length: f64,
    /// Hand width.
    pub width: f64,
    /// Proper time per turn (scene time units); negative turns clockwise.
    pub period: f64,
    /// Angle at τ = 0, radians.
    pub phase: f64,
    /// Unit rotation axis (rest frame, after rotation). Default value: +Y.
    pub axis: DVec3,
    /// What a lit point emits.
    pub emission: EmissionSpec,
}

impl PatternSpec {
    /// Whether a clock hand covers rest point `r` at proper time `clock` (scene time units): see
    /// the type's docs. Each point is judged at its own clock reading at emission, so a rotating
    /// hand seen across a light-travel difference appears bent, and one whose image sweeps faster
    /// than light is seen in several places at once.
    pub fn covers(&self, r: DVec3, clock: f64) -> bool {
        let p = self;
        let axis = p.axis;
        let e1 = axis
            .cross(DVec3::Z)
            .try_normalize()
            .unwrap_or_else(|| axis.cross(DVec3::X).normalize());
        let e2 = axis.cross(e1);
        let angle = p.phase + std::f64::consts::TAU * clock / p.period;
        let u = e1 * angle.cos() + e2 * angle.sin();
        let q = r - axis * r.dot(axis);
        let along = q.dot(u);
        let across = (q - u * along).length();
        (0.0..=p.length).contains(&along) && across <= 0.5 * p.width
    }
}

/// The spectrum of a light, as given in the world frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum LightSpectrum {
    /// Power ∝ λ⁻⁴: its colour survives every Doppler shift (Betts' choice).
    RayleighJeans,
    /// Equal power per wavelength over the visible range 360–830 nm (CIE illuminant E).
    Flat,
    /// Planck's law at this temperature.
    Blackbody {
        /// Temperature in kelvin.
        temperature_k: f64,
    },
}

/// An infinitely distant light.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LightSpec {
    /// Unit vector towards the light, world frame.
    pub direction: DVec3,
    /// Spectrum in the world frame.
    pub spectrum: LightSpectrum,
    /// Irradiance scale: a white Lambertian surface facing a light of intensity 1 at rest has
    /// luminance Y = 1. Default value: 1.
    pub intensity: f64,
}

/// How colours are computed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ColourModel {
    /// Full spectra on the 100 nm – 5 µm grid, CIE 1931 colorimetry.
    Spectral,
    /// Betts' five bands (infrared, red, green, blue, ultraviolet) with linear interpolation.
    Bands,
}

/// The `[colour]` table.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ColourSpec {
    /// Spectral or five-band model. Default value: spectral.
    pub model: ColourModel,
    /// Multiplies every radiance. Default value: 1.
    pub exposure: f64,
    /// Betts' false colour: the Doppler factor used for colour is D^(1/shift_compress), so
    /// frequency shifts are compressed by this factor in log frequency. Default value: 1 (none).
    pub shift_compress: f64,
    /// White balance like a camera's: with `true`, linear sRGB is scaled per channel so that a
    /// white surface at rest lit by the scene's lights and ambient looks neutral grey (spectral
    /// model only). Default value: false.
    pub white_balance: bool,
}

impl ColourSpec {
    /// The defaults.
    pub const DEFAULT: ColourSpec = ColourSpec {
        model: ColourModel::Spectral,
        exposure: 1.0,
        shift_compress: 1.0,
        white_balance: false,
    };
}

/// A self-luminous surface.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EmissionSpec {
    /// Blackbody temperature in kelvin.
    pub temperature_k: f64,
    /// Scale on Planck's law, normalised so that radiance 1 at 6504 K has luminance Y = 1: every
    /// temperature shares one absolute scale, so a 3000 K emitter seen with D = 2 equals a
    /// 6000 K emitter of the same radiance at rest. Default value: 1.
    pub radiance: f64,
}

/// The scene's lights and ambient term.
#[derive(Debug, Clone, PartialEq)]
pub struct Lighting {
    /// Distant lights.
    pub lights: Vec<LightSpec>,
    /// Ambient (D65 daylight, isotropic in each object's rest frame) intensity. Default value: 1
    /// when the scene has no `[[light]]` and no `[ambient]`, so that objects show their albedo;
    /// otherwise 0 unless `[ambient] intensity` says.
    pub ambient: f64,
}

/// How the subdivision tolerance is measured.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ToleranceSpec {
    /// Pixels of the observer camera.
    Pixels(f64),
    /// Arc minutes on the observer's sky (camera-free).
    Arcmin(f64),
}

/// Whether frames may differ in connectivity.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Topology {
    /// Each frame is refined where it needs it.
    Adaptive,
    /// Every frame gets, per edge and face, the deepest refinement any frame needs: same vertex
    /// count and connectivity in every frame.
    Fixed,
}

/// The `[accuracy]` table: adaptive subdivision of long edges and large faces.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AccuracySpec {
    /// Subdivide at all. Default value: true.
    pub subdivide: bool,
    /// The tolerance. Default value: 0.5 pixels.
    pub tolerance: ToleranceSpec,
    /// Deepest recursion. Default value: 12.
    pub max_depth: u32,
    /// Triangles allowed per frame. Default value: 5 000 000.
    pub max_triangles: usize,
    /// Largest change of ln D along an output edge (colour accuracy), 0 to refine for geometry
    /// only. Default value: 0.05.
    pub doppler_tolerance: f64,
    /// Adaptive or fixed. Default value: adaptive.
    pub topology: Topology,
}

impl AccuracySpec {
    /// The defaults.
    pub const DEFAULT: AccuracySpec = AccuracySpec {
        subdivide: true,
        tolerance: ToleranceSpec::Pixels(0.5),
        max_depth: 12,
        max_triangles: 5_000_000,
        doppler_tolerance: 0.05,
        topology: Topology::Adaptive,
    };
}

/// A parsed, validated scene.
#[derive(Debug, Clone, PartialEq)]
pub struct SceneDescription {
    /// Scene name.
    pub name: String,
    /// Speed of light in scene length per scene time. Default value: 1.
    pub c: f64,
    /// Frame times.
    pub time: TimeSpec,
    /// The observer.
    pub observer: ObserverSpec,
    /// Effects called for.
    pub effects: Effects,
    /// Lights and ambient.
    pub lighting: Lighting,
    /// Colour model and exposure.
    pub colour: ColourSpec,
    /// Subdivision.
    pub accuracy: AccuracySpec,
    /// Objects, in file order.
    pub objects: Vec<ObjectSpec>,
}

// ---------------------------------------------------------------------------------------------
// Raw (as written) structures.

type F = Spanned<f64>;
type V3 = Spanned<[f64; 3]>;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawScene {
    name: Option<String>,
    c: Option<F>,
    time: Option<RawTime>,
    observer: Option<RawObserver>,
    effects: Option<Effects>,
    #[serde(rename = "light", default)]
    lights: Vec<Spanned<RawLight>>,
    ambient: Option<RawAmbient>,
    colour: Option<RawColour>,
    accuracy: Option<RawAccuracy>,
    #[serde(rename = "object", default)]
    objects: Vec<Spanned<RawObject>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawBlackbody {
    blackbody_k: f64,
}

#[derive(Deserialize)]
#[serde(untagged)]
enum RawSpectrum {
    Named(String),
    Blackbody(RawBlackbody),
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawLight {
    direction: V3,
    spectrum: Option<Spanned<RawSpectrum>>,
    intensity: Option<F>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawAmbient {
    intensity: F,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawColour {
    model: Option<Spanned<String>>,
    exposure: Option<F>,
    shift_compress: Option<F>,
    white_balance: Option<Spanned<String>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawAccuracy {
    subdivide: Option<bool>,
    tolerance_px: Option<F>,
    tolerance_arcmin: Option<F>,
    max_depth: Option<Spanned<i64>>,
    max_triangles: Option<Spanned<i64>>,
    doppler_tolerance: Option<F>,
    topology: Option<Spanned<String>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawEmission {
    blackbody_k: f64,
    radiance: Option<f64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawTime {
    start: Option<F>,
    end: Option<F>,
    frames: Option<Spanned<i64>>,
    fps: Option<F>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawObserver {
    position: Option<V3>,
    velocity: Option<V3>,
    look: Option<V3>,
    up: Option<V3>,
    fov_deg: Option<F>,
    resolution: Option<Spanned<[i64; 2]>>,
}

#[derive(Deserialize)]
#[serde(untagged)]
enum RawScale {
    Uniform(f64),
    PerAxis([f64; 3]),
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawObject {
    name: Spanned<String>,
    mesh: Spanned<String>,
    segments: Option<Spanned<i64>>,
    scale: Option<Spanned<RawScale>>,
    rotation_deg: Option<V3>,
    position: Option<V3>,
    velocity: Option<V3>,
    albedo: Option<V3>,
    bands: Option<Spanned<[f64; 5]>>,
    emission: Option<Spanned<RawEmission>>,
    motion: Option<Spanned<RawMotion>>,
    pattern: Option<Vec<Spanned<RawPattern>>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawMotion {
    kind: Spanned<String>,
    acceleration: Option<V3>,
    start_velocity: Option<V3>,
    keys: Option<Spanned<Vec<[f64; 4]>>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawPattern {
    kind: Option<Spanned<String>>,
    length: F,
    width: F,
    period: F,
    phase_deg: Option<F>,
    axis: Option<V3>,
    emission: Spanned<RawEmission>,
}

struct Ctx<'a> {
    text: &'a str,
    file: &'a str,
}

impl Ctx<'_> {
    fn loc(&self, offset: usize) -> FileLoc {
        let offset = offset.min(self.text.len());
        let before = &self.text[..offset];
        let line = before.matches('\n').count() + 1;
        let line_start = before.rfind('\n').map_or(0, |i| i + 1);
        FileLoc {
            file: self.file.to_string(),
            line,
            column: before[line_start..].chars().count() + 1,
        }
    }

    fn err<T>(
        &self,
        kind: SceneErrorKind,
        offset: usize,
        message: String,
    ) -> Result<T, SceneError> {
        Err(SceneError {
            kind,
            location: Some(self.loc(offset)),
            message,
        })
    }

    fn finite(&self, v: &F, what: &str) -> Result<f64, SceneError> {
        let x = *v.get_ref();
        if x.is_finite() {
            Ok(x)
        } else {
            self.err(
                SceneErrorKind::NonFinite,
                v.span().start,
                format!("{what} must be a finite number, got {x}"),
            )
        }
    }

    fn vec3(&self, v: &V3, what: &str) -> Result<DVec3, SceneError> {
        let a = *v.get_ref();
        if a.iter().all(|x| x.is_finite()) {
            Ok(DVec3::from_array(a))
        } else {
            self.err(
                SceneErrorKind::NonFinite,
                v.span().start,
                format!("{what} must be finite, got {a:?}"),
            )
        }
    }

    fn positive(&self, v: &F, what: &str) -> Result<f64, SceneError> {
        let x = self.finite(v, what)?;
        if x > 0.0 {
            Ok(x)
        } else {
            self.err(
                SceneErrorKind::OutOfRange,
                v.span().start,
                format!("{what} must be positive, got {x}"),
            )
        }
    }

    fn non_negative(&self, v: &F, what: &str) -> Result<f64, SceneError> {
        let x = self.finite(v, what)?;
        if x < 0.0 {
            return self.err(
                SceneErrorKind::OutOfRange,
                v.span().start,
                format!("{what} must not be negative, got {x}"),
            );
        }
        Ok(x)
    }

    fn temperature(&self, t: f64, at: usize, what: &str) -> Result<f64, SceneError> {
        if t.is_finite() && (1.0..=1e6).contains(&t) {
            Ok(t)
        } else {
            self.err(
                SceneErrorKind::OutOfRange,
                at,
                format!("{what} must be a temperature between 1 and 1e6 K, got {t}"),
            )
        }
    }

    fn opt_vec3(&self, v: &Option<V3>, what: &str, default: DVec3) -> Result<DVec3, SceneError> {
        v.as_ref().map_or(Ok(default), |v| self.vec3(v, what))
    }

    fn beta(&self, v: &Option<V3>, owner: &str) -> Result<Beta, SceneError> {
        let Some(v) = v else { return Ok(Beta::ZERO) };
        let b = self.vec3(v, &format!("{owner}: velocity"))?;
        Beta::new(b).or_else(|e| match e {
            BetaError::NotSubluminal { speed } => self.err(
                SceneErrorKind::NotSubluminal,
                v.span().start,
                format!(
                    "{owner}: velocity {:?} has speed |β| = {speed}, which is not below the speed \
                     of light (velocities are fractions of c and need |β| < 1)",
                    b.to_array()
                ),
            ),
            BetaError::NotFinite(a) => self.err(
                SceneErrorKind::NonFinite,
                v.span().start,
                format!("{owner}: velocity must be finite, got {a:?}"),
            ),
        })
    }
}

/// Parses and validates scene text. `file` is the name used in error locations.
///
/// # Errors
/// The first problem found, with its location.
pub fn parse(text: &str, file: &str) -> Result<SceneDescription, SceneError> {
    let ctx = Ctx { text, file };
    let raw: RawScene = toml::from_str(text).map_err(|e| SceneError {
        kind: SceneErrorKind::Syntax,
        location: e.span().map(|s| ctx.loc(s.start)),
        message: e.message().trim_end().to_string(),
    })?;

    let c = match &raw.c {
        Some(c) => ctx.positive(c, "c (the speed of light)")?,
        None => 1.0,
    };

    let time = parse_time(&ctx, raw.time.as_ref())?;
    let observer = parse_observer(&ctx, raw.observer.as_ref())?;

    let mut objects: Vec<ObjectSpec> = Vec::with_capacity(raw.objects.len());
    for o in &raw.objects {
        let spec = parse_object(&ctx, o, c)?;
        if objects.iter().any(|p| p.name == spec.name) {
            return ctx.err(
                SceneErrorKind::DuplicateName,
                o.get_ref().name.span().start,
                format!(
                    "duplicate object name \"{}\" (object names must be unique: they become glTF node names)",
                    spec.name
                ),
            );
        }
        objects.push(spec);
    }
    if objects.is_empty() {
        return Err(SceneError {
            kind: SceneErrorKind::OutOfRange,
            location: None,
            message: format!("{file}: the scene has no [[object]]"),
        });
    }

    let lighting = parse_lighting(&ctx, &raw.lights, raw.ambient.as_ref())?;
    let colour = parse_colour(&ctx, raw.colour.as_ref())?;
    let accuracy = parse_accuracy(&ctx, raw.accuracy.as_ref())?;

    Ok(SceneDescription {
        name: raw.name.unwrap_or_else(|| "untitled".to_string()),
        c,
        time,
        observer,
        effects: raw.effects.unwrap_or_default(),
        lighting,
        colour,
        accuracy,
        objects,
    })
}

fn parse_accuracy(ctx: &Ctx<'_>, raw: Option<&RawAccuracy>) -> Result<AccuracySpec, SceneError> {
    let Some(r) = raw else {
        return Ok(AccuracySpec::DEFAULT);
    };
    let mut a = AccuracySpec::DEFAULT;
    if let Some(s) = r.subdivide {
        a.subdivide = s;
    }
    match (&r.tolerance_px, &r.tolerance_arcmin) {
        (Some(_), Some(am)) => {
            return ctx.err(
                SceneErrorKind::OutOfRange,
                am.span().start,
                "accuracy: give tolerance_px or tolerance_arcmin, not both".to_string(),
            )
        }
        (Some(px), None) => {
            a.tolerance = ToleranceSpec::Pixels(ctx.positive(px, "accuracy.tolerance_px")?)
        }
        (None, Some(am)) => {
            a.tolerance = ToleranceSpec::Arcmin(ctx.positive(am, "accuracy.tolerance_arcmin")?)
        }
        (None, None) => {}
    }
    if let Some(d) = &r.doppler_tolerance {
        let v = *d.get_ref();
        if !(v.is_finite() && (0.0..=10.0).contains(&v)) {
            return ctx.err(
                SceneErrorKind::OutOfRange,
                d.span().start,
                format!("accuracy.doppler_tolerance must be in 0..=10 (0: off), got {v}"),
            );
        }
        a.doppler_tolerance = v;
    }
    if let Some(d) = &r.max_depth {
        let v = *d.get_ref();
        if !(0..=24).contains(&v) {
            return ctx.err(
                SceneErrorKind::OutOfRange,
                d.span().start,
                format!("accuracy.max_depth must be in 0..=24, got {v}"),
            );
        }
        a.max_depth = v as u32;
    }
    if let Some(m) = &r.max_triangles {
        let v = *m.get_ref();
        if !(1..=1_000_000_000).contains(&v) {
            return ctx.err(
                SceneErrorKind::OutOfRange,
                m.span().start,
                format!("accuracy.max_triangles must be in 1..=1000000000, got {v}"),
            );
        }
        a.max_triangles = v as usize;
    }
    if let Some(t) = &r.topology {
        a.topology = match t.get_ref().as_str() {
            "adaptive" => Topology::Adaptive,
            "fixed" => Topology::Fixed,
            other => {
                return ctx.err(
                    SceneErrorKind::OutOfRange,
                    t.span().start,
                    format!("accuracy.topology must be \"adaptive\" or \"fixed\", got \"{other}\""),
                )
            }
        };
    }
    Ok(a)
}

fn parse_lighting(
    ctx: &Ctx<'_>,
    raw: &[Spanned<RawLight>],
    ambient: Option<&RawAmbient>,
) -> Result<Lighting, SceneError> {
    let mut lights = Vec::with_capacity(raw.len());
    for (i, l) in raw.iter().enumerate() {
        let l = l.get_ref();
        let what = format!("light {}", i + 1);
        let d = ctx.vec3(&l.direction, &format!("{what}: direction"))?;
        if d.length() == 0.0 {
            return ctx.err(
                SceneErrorKind::OutOfRange,
                l.direction.span().start,
                format!("{what}: direction must be a non-zero vector (towards the light)"),
            );
        }
        let spectrum = match &l.spectrum {
            None => LightSpectrum::RayleighJeans,
            Some(sp) => match sp.get_ref() {
                RawSpectrum::Named(n) if n == "rayleigh-jeans" => LightSpectrum::RayleighJeans,
                RawSpectrum::Named(n) if n == "flat" => LightSpectrum::Flat,
                RawSpectrum::Named(n) => {
                    return ctx.err(
                        SceneErrorKind::OutOfRange,
                        sp.span().start,
                        format!(
                            "{what}: unknown spectrum \"{n}\" (use \"rayleigh-jeans\", \"flat\" or \
                             {{ blackbody_k = 5800 }})"
                        ),
                    )
                }
                RawSpectrum::Blackbody(b) => LightSpectrum::Blackbody {
                    temperature_k: ctx.temperature(
                        b.blackbody_k,
                        sp.span().start,
                        &format!("{what}: blackbody_k"),
                    )?,
                },
            },
        };
        let intensity = match &l.intensity {
            Some(v) => ctx.non_negative(v, &format!("{what}: intensity"))?,
            None => 1.0,
        };
        lights.push(LightSpec {
            direction: d.normalize(),
            spectrum,
            intensity,
        });
    }
    let ambient = match ambient {
        Some(a) => ctx.non_negative(&a.intensity, "ambient.intensity")?,
        None if lights.is_empty() => 1.0,
        None => 0.0,
    };
    Ok(Lighting { lights, ambient })
}

fn parse_colour(ctx: &Ctx<'_>, raw: Option<&RawColour>) -> Result<ColourSpec, SceneError> {
    let Some(r) = raw else {
        return Ok(ColourSpec::DEFAULT);
    };
    let model = match &r.model {
        None => ColourModel::Spectral,
        Some(m) => match m.get_ref().as_str() {
            "spectral" => ColourModel::Spectral,
            "bands" => ColourModel::Bands,
            other => {
                return ctx.err(
                    SceneErrorKind::OutOfRange,
                    m.span().start,
                    format!("colour.model must be \"spectral\" or \"bands\", got \"{other}\""),
                )
            }
        },
    };
    Ok(ColourSpec {
        model,
        exposure: r
            .exposure
            .as_ref()
            .map_or(Ok(1.0), |v| ctx.positive(v, "colour.exposure"))?,
        shift_compress: r
            .shift_compress
            .as_ref()
            .map_or(Ok(1.0), |v| ctx.positive(v, "colour.shift_compress"))?,
        white_balance: match &r.white_balance {
            None => false,
            Some(w) => match w.get_ref().as_str() {
                "none" => false,
                "lights" => true,
                other => {
                    return ctx.err(
                        SceneErrorKind::OutOfRange,
                        w.span().start,
                        format!(
                            "colour.white_balance must be \"none\" or \"lights\", got \"{other}\""
                        ),
                    )
                }
            },
        },
    })
}

fn parse_time(ctx: &Ctx<'_>, t: Option<&RawTime>) -> Result<TimeSpec, SceneError> {
    let Some(t) = t else {
        return Ok(TimeSpec {
            start: 0.0,
            end: 0.0,
            frames: 1,
            fps: 24.0,
        });
    };
    let start = t
        .start
        .as_ref()
        .map_or(Ok(0.0), |v| ctx.finite(v, "time.start"))?;
    let end = t
        .end
        .as_ref()
        .map_or(Ok(start), |v| ctx.finite(v, "time.end"))?;
    if end < start {
        let at = t.end.as_ref().map_or(0, |v| v.span().start);
        return ctx.err(
            SceneErrorKind::OutOfRange,
            at,
            format!("time.end = {end} is before time.start = {start}"),
        );
    }
    let frames = match &t.frames {
        Some(f) => {
            let n = *f.get_ref();
            if !(1..=10_000_000).contains(&n) {
                return ctx.err(
                    SceneErrorKind::OutOfRange,
                    f.span().start,
                    format!("time.frames must be between 1 and 10000000, got {n}"),
                );
            }
            n as u32
        }
        None => 1,
    };
    let fps = match &t.fps {
        Some(f) => ctx.positive(f, "time.fps")?,
        None => 24.0,
    };
    Ok(TimeSpec {
        start,
        end,
        frames,
        fps,
    })
}

fn parse_observer(ctx: &Ctx<'_>, o: Option<&RawObserver>) -> Result<ObserverSpec, SceneError> {
    let default = ObserverSpec {
        position: DVec3::ZERO,
        beta: Beta::ZERO,
        look: DVec3::NEG_Z,
        up: DVec3::Y,
        fov_deg: 60.0,
        resolution: [1280, 720],
    };
    let Some(o) = o else { return Ok(default) };
    let position = ctx.opt_vec3(&o.position, "observer.position", DVec3::ZERO)?;
    let beta = ctx.beta(&o.velocity, "observer")?;
    let look = ctx.opt_vec3(&o.look, "observer.look", DVec3::NEG_Z)?;
    let up = ctx.opt_vec3(&o.up, "observer.up", DVec3::Y)?;
    let look_at = o.look.as_ref().map_or(0, |v| v.span().start);
    if look.length() == 0.0 {
        return ctx.err(
            SceneErrorKind::OutOfRange,
            look_at,
            "observer.look must be a non-zero vector".to_string(),
        );
    }
    let look = look.normalize();
    let up_ortho = up - look * up.dot(look);
    if up.length() == 0.0 || up_ortho.length() <= 1e-9 * up.length() {
        let at = o.up.as_ref().map_or(look_at, |v| v.span().start);
        return ctx.err(
            SceneErrorKind::OutOfRange,
            at,
            format!(
                "observer.up {:?} must be non-zero and not parallel to observer.look {:?}",
                up.to_array(),
                look.to_array()
            ),
        );
    }
    let fov_deg = match &o.fov_deg {
        Some(f) => {
            let v = ctx.finite(f, "observer.fov_deg")?;
            if !(v > 0.0 && v < 180.0) {
                return ctx.err(
                    SceneErrorKind::OutOfRange,
                    f.span().start,
                    format!("observer.fov_deg must be in (0, 180) degrees, got {v}"),
                );
            }
            v
        }
        None => default.fov_deg,
    };
    let resolution = match &o.resolution {
        Some(r) => {
            let [w, h] = *r.get_ref();
            if !(1..=65_536).contains(&w) || !(1..=65_536).contains(&h) {
                return ctx.err(
                    SceneErrorKind::OutOfRange,
                    r.span().start,
                    format!(
                        "observer.resolution must be two sizes in 1..=65536 pixels, got [{w}, {h}]"
                    ),
                );
            }
            [w as u32, h as u32]
        }
        None => default.resolution,
    };
    Ok(ObserverSpec {
        position,
        beta,
        look,
        up: up_ortho.normalize(),
        fov_deg,
        resolution,
    })
}

fn parse_object(ctx: &Ctx<'_>, o: &Spanned<RawObject>, c: f64) -> Result<ObjectSpec, SceneError> {
    let location = ctx.loc(o.span().start);
    let o = o.get_ref();
    let name = o.name.get_ref().trim().to_string();
    if name.is_empty() {
        return ctx.err(
            SceneErrorKind::OutOfRange,
            o.name.span().start,
            "object name must not be empty".to_string(),
        );
    }
    let owner = format!("object \"{name}\"");
    let mesh_text = o.mesh.get_ref().trim();
    let mesh = if let Some(b) = mesh_text.strip_prefix("builtin:") {
        let Some(shape) = Builtin::from_name(b) else {
            let names: Vec<&str> = Builtin::ALL.iter().map(|(n, _)| *n).collect();
            return ctx.err(
                SceneErrorKind::BadMesh,
                o.mesh.span().start,
                format!(
                    "{owner}: unknown builtin mesh \"{mesh_text}\" (builtins: {})",
                    names.join(", ")
                ),
            );
        };
        let segments = match &o.segments {
            Some(s) => {
                let n = *s.get_ref();
                let n = u32::try_from(n).unwrap_or(0);
                if let Err(e) = shape.mesh_check(n) {
                    return ctx.err(
                        SceneErrorKind::OutOfRange,
                        s.span().start,
                        format!("{owner}: {e}"),
                    );
                }
                n
            }
            None => shape.default_segments(),
        };
        MeshSource::Builtin { shape, segments }
    } else {
        let lower = mesh_text.to_ascii_lowercase();
        if !(lower.ends_with(".obj") || lower.ends_with(".gltf") || lower.ends_with(".glb")) {
            return ctx.err(
                SceneErrorKind::BadMesh,
                o.mesh.span().start,
                format!(
                    "{owner}: mesh \"{mesh_text}\" is neither builtin:<shape> nor an .obj, .gltf \
                     or .glb file"
                ),
            );
        }
        if let Some(s) = &o.segments {
            return ctx.err(
                SceneErrorKind::BadMesh,
                s.span().start,
                format!("{owner}: segments applies only to builtin meshes"),
            );
        }
        MeshSource::File(mesh_text.to_string())
    };
    let scale = match &o.scale {
        Some(s) => {
            let v = match s.get_ref() {
                RawScale::Uniform(x) => DVec3::splat(*x),
                RawScale::PerAxis(a) => DVec3::from_array(*a),
            };
            if !v.is_finite() || v.x == 0.0 || v.y == 0.0 || v.z == 0.0 {
                return ctx.err(
                    SceneErrorKind::OutOfRange,
                    s.span().start,
                    format!(
                        "{owner}: scale must be finite and non-zero, got {:?}",
                        v.to_array()
                    ),
                );
            }
            v
        }
        None => DVec3::ONE,
    };
    let rotation_deg = ctx.opt_vec3(
        &o.rotation_deg,
        &format!("{owner}: rotation_deg"),
        DVec3::ZERO,
    )?;
    let position = ctx.opt_vec3(&o.position, &format!("{owner}: position"), DVec3::ZERO)?;
    let beta = ctx.beta(&o.velocity, &owner)?;
    let albedo = match &o.albedo {
        Some(a) => {
            let v = ctx.vec3(a, &format!("{owner}: albedo"))?;
            if v.min_element() < 0.0 {
                return ctx.err(
                    SceneErrorKind::OutOfRange,
                    a.span().start,
                    format!(
                        "{owner}: albedo must not be negative, got {:?}",
                        v.to_array()
                    ),
                );
            }
            Some(v)
        }
        None => None,
    };
    let bands = match &o.bands {
        Some(b) => {
            let v = *b.get_ref();
            if v.iter().any(|x| !x.is_finite() || *x < 0.0) {
                return ctx.err(
                    SceneErrorKind::OutOfRange,
                    b.span().start,
                    format!("{owner}: bands must be five finite, non-negative values, got {v:?}"),
                );
            }
            if albedo.is_some() {
                return ctx.err(
                    SceneErrorKind::OutOfRange,
                    b.span().start,
                    format!("{owner}: give either albedo or bands, not both"),
                );
            }
            Some(v)
        }
        None => None,
    };
    let emission = match &o.emission {
        Some(e) => {
            let r = e.get_ref();
            let at = e.span().start;
            let temperature_k =
                ctx.temperature(r.blackbody_k, at, &format!("{owner}: emission.blackbody_k"))?;
            let radiance = r.radiance.unwrap_or(1.0);
            if !radiance.is_finite() || radiance < 0.0 {
                return ctx.err(
                    SceneErrorKind::OutOfRange,
                    at,
                    format!("{owner}: emission.radiance must be finite and non-negative, got {radiance}"),
                );
            }
            Some(EmissionSpec {
                temperature_k,
                radiance,
            })
        }
        None => None,
    };
    let (motion, position, beta) = parse_motion(ctx, o, &owner, position, beta, c)?;
    let mut patterns = Vec::new();
    for p in o.pattern.iter().flatten() {
        patterns.push(parse_pattern(ctx, p, &owner)?);
    }
    Ok(ObjectSpec {
        name,
        mesh,
        scale,
        rotation_deg,
        position,
        beta,
        albedo,
        bands,
        emission,
        motion,
        patterns,
        location,
    })
}

/// `[object.motion]`: the motion, and the reference point's position and velocity at world
/// time 0. `c` converts scene time to internal units.
fn parse_motion(
    ctx: &Ctx<'_>,
    o: &RawObject,
    owner: &str,
    position: DVec3,
    beta: Beta,
    c: f64,
) -> Result<(Motion, DVec3, Beta), SceneError> {
    let inertial = |position, beta| {
        Motion::Inertial(crate::kinematics::Inertial {
            origin: position,
            beta,
        })
    };
    let Some(m) = &o.motion else {
        return Ok((inertial(position, beta), position, beta));
    };
    let at = m.span().start;
    let m = m.get_ref();
    let kind = m.kind.get_ref().trim();
    let conflict = |what: &str, field: &str| {
        ctx.err::<(Motion, DVec3, Beta)>(
            SceneErrorKind::OutOfRange,
            at,
            format!("{owner}: {field} does not apply to motion kind \"{what}\""),
        )
    };
    match kind {
        "inertial" => {
            if m.acceleration.is_some() || m.start_velocity.is_some() || m.keys.is_some() {
                return conflict(kind, "acceleration, start_velocity or keys");
            }
            Ok((inertial(position, beta), position, beta))
        }
        "accelerated" => {
            if m.keys.is_some() {
                return conflict(kind, "keys");
            }
            if o.velocity.is_some() {
                return ctx.err(
                    SceneErrorKind::OutOfRange,
                    at,
                    format!(
                        "{owner}: an accelerated object takes motion.start_velocity, not velocity"
                    ),
                );
            }
            let Some(a) = &m.acceleration else {
                return ctx.err(
                    SceneErrorKind::OutOfRange,
                    at,
                    format!(
                        "{owner}: motion kind \"accelerated\" needs acceleration = [ax, ay, az]"
                    ),
                );
            };
            let acc = ctx.vec3(a, &format!("{owner}: motion.acceleration"))?;
            let start = ctx.beta(
                &m.start_velocity,
                &format!("{owner}: motion.start_velocity"),
            )?;
            // Proper acceleration in c per scene time unit: per internal time unit, divide by c.
            match crate::kinematics::Hyperbolic::new(position, acc / c, start) {
                Ok(h) => Ok((Motion::Accelerated(h), position, start)),
                Err(e) => ctx.err(
                    SceneErrorKind::OutOfRange,
                    a.span().start,
                    format!("{owner}: motion: {e}"),
                ),
            }
        }
        "keyframes" => {
            if m.acceleration.is_some() || m.start_velocity.is_some() {
                return conflict(kind, "acceleration or start_velocity");
            }
            if o.velocity.is_some() || o.position.is_some() {
                return ctx.err(
                    SceneErrorKind::OutOfRange,
                    at,
                    format!("{owner}: a keyframed object takes its positions from motion.keys, not position or velocity"),
                );
            }
            let Some(keys) = &m.keys else {
                return ctx.err(
                    SceneErrorKind::OutOfRange,
                    at,
                    format!("{owner}: motion kind \"keyframes\" needs keys = [[t, x, y, z], ...]"),
                );
            };
            let kat = keys.span().start;
            let mut list = Vec::new();
            for k in keys.get_ref() {
                if k.iter().any(|x| !x.is_finite()) {
                    return ctx.err(
                        SceneErrorKind::NonFinite,
                        kat,
                        format!("{owner}: motion.keys must be finite, got {k:?}"),
                    );
                }
                list.push((k[0] * c, DVec3::new(k[1], k[2], k[3])));
            }
            let path = crate::kinematics::Keyframed::new(&list).or_else(|e| {
                let e = match e {
                    crate::kinematics::MotionError::Superluminal { time, speed } => format!(
                        "the path reaches speed {speed:.6} c (not below c) at t = {:.6}",
                        time / c
                    ),
                    crate::kinematics::MotionError::BadKeys(t) => format!(
                        "keys need at least two entries with strictly increasing times (at t = {})",
                        t / c
                    ),
                    other => other.to_string(),
                };
                ctx.err(
                    SceneErrorKind::NotSubluminal,
                    kat,
                    format!("{owner}: motion.keys: {e}"),
                )
            })?;
            let start = Beta::new(path.velocity(0.0)).unwrap_or(Beta::ZERO);
            Ok((Motion::Keyframes(path.clone()), path.position(0.0), start))
        }
        other => ctx.err(
            SceneErrorKind::OutOfRange,
            m.kind.span().start,
            format!(
                "{owner}: motion kind \"{other}\" is not one of inertial, accelerated, keyframes"
            ),
        ),
    }
}

fn parse_pattern(
    ctx: &Ctx<'_>,
    p: &Spanned<RawPattern>,
    owner: &str,
) -> Result<PatternSpec, SceneError> {
    let at = p.span().start;
    let p = p.get_ref();
    if let Some(k) = &p.kind {
        if k.get_ref().trim() != "hand" {
            return ctx.err(
                SceneErrorKind::OutOfRange,
                k.span().start,
                format!("{owner}: pattern kind \"{}\" is not \"hand\"", k.get_ref()),
            );
        }
    }
    let length = ctx.positive(&p.length, &format!("{owner}: pattern.length"))?;
    let width = ctx.positive(&p.width, &format!("{owner}: pattern.width"))?;
    let period = *p.period.get_ref();
    if !(period.is_finite() && period != 0.0) {
        return ctx.err(
            SceneErrorKind::OutOfRange,
            p.period.span().start,
            format!("{owner}: pattern.period must be finite and non-zero, got {period}"),
        );
    }
    let phase = p.phase_deg.as_ref().map_or(0.0, |x| *x.get_ref());
    if !phase.is_finite() {
        return ctx.err(
            SceneErrorKind::NonFinite,
            at,
            format!("{owner}: pattern.phase_deg must be finite"),
        );
    }
    let axis = ctx.opt_vec3(&p.axis, &format!("{owner}: pattern.axis"), DVec3::Y)?;
    let Some(axis) = axis.try_normalize() else {
        return ctx.err(
            SceneErrorKind::OutOfRange,
            at,
            format!("{owner}: pattern.axis must not be zero"),
        );
    };
    let e = p.emission.get_ref();
    let eat = p.emission.span().start;
    let temperature_k = ctx.temperature(
        e.blackbody_k,
        eat,
        &format!("{owner}: pattern.emission.blackbody_k"),
    )?;
    let radiance = e.radiance.unwrap_or(1.0);
    if !(radiance.is_finite() && radiance >= 0.0) {
        return ctx.err(
            SceneErrorKind::OutOfRange,
            eat,
            format!("{owner}: pattern.emission.radiance must be finite and non-negative, got {radiance}"),
        );
    }
    Ok(PatternSpec {
        length,
        width,
        period,
        phase: phase.to_radians(),
        axis,
        emission: EmissionSpec {
            temperature_k,
            radiance,
        },
    })
}
