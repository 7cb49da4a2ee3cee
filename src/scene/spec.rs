//! The scene model: what a validated scene holds, each default once (`DEFAULT` constants and
//! the constructors), and the `checked` methods that apply the rules of [`super::rules`] to a
//! scene built in code — the same rules, with the same messages, as the TOML reader.

use super::rules;
use super::{FileLoc, Lamp, LightKind, LightSpec, Lighting, SceneError};
use crate::kinematics::{Beta, Inertial, Motion};
use crate::mesh::Builtin;
use glam::{DMat3, DVec3};
use serde::Deserialize;

/// Which physical effects the scene calls for. Each defaults to `true`.
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, Deserialize, serde::Serialize, schemars::JsonSchema,
)]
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
    /// Shadows: a surface point is lit by a light only where the light's null ray to it meets no
    /// body (each tested in its own rest frame at the time the light passes it). Off: every
    /// light reaches every surface that faces it (the frames of a lit scene without shadows,
    /// byte for byte). Default value: true (a scene without lights has nothing to shade).
    pub shadows: bool,
}

impl Effects {
    /// Everything on.
    pub const ALL: Effects = Effects {
        contraction: true,
        light_delay: true,
        doppler: true,
        searchlight: true,
        illumination_aberration: true,
        shadows: true,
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
#[derive(Debug, Clone, PartialEq)]
pub struct ObserverSpec {
    /// World position at world time 0 (its clock reads 0 there).
    pub position: DVec3,
    /// World-frame velocity (at world time 0 when the observer accelerates).
    pub beta: Beta,
    /// The observer's world line when it is not inertial (`[observer] motion`, the same kinds
    /// as an object's): frame k is seen from the event where its clock reads the frame's
    /// observer time, in its instantaneous rest frame there. `None`: inertial, from `position`
    /// with `beta`.
    pub motion: Option<Motion>,
    /// Viewing direction inside the observer frame (unit).
    pub look: DVec3,
    /// Up direction (unit, orthogonal to `look`).
    pub up: DVec3,
    /// A turning camera (`[observer] turns`): (observer proper time τ, look, up) keys, τ strictly
    /// increasing, each look and up as `look` and `up` (unit, orthogonal) in the observer's
    /// instantaneous rest frame; between keys the camera rotation is slerped, outside them held.
    /// Empty: `look` and `up` in every frame.
    pub turns: Vec<(f64, DVec3, DVec3)>,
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
#[derive(Clone, PartialEq)]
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
    /// An albedo texture (.png or .jpg path, relative to the scene file) over the mesh's
    /// texture coordinates; it replaces the mesh file's own texture and, multiplied by `albedo`
    /// when that is given, its colours.
    pub texture: Option<String>,
    /// An emissive texture (.png or .jpg path, relative to the scene file) over the mesh's
    /// texture coordinates: linear RGB, a white texel emitting daylight of luminance 1
    /// ([`crate::shading::ColourPlan::texel_emission`]), added to what the surface reflects; it
    /// replaces the mesh file's own emissive texture. Default: none.
    pub emission_texture: Option<String>,
    /// How the object moves (internal units). Default: inertial from `position` with `beta`.
    /// For the other kinds `position` and `beta` are the reference point's at world time 0.
    pub motion: Motion,
    /// Marks on the surface lit as functions of the object's proper time (Betts' LCD clock).
    pub patterns: Vec<PatternSpec>,
    /// The body turns rigidly about an axis through its origin. Default: `None`.
    pub spin: Option<SpinSpec>,
    /// Or its orientation is keyed in the origin's proper time, slerped. Default: none.
    pub rotation_keys: Vec<RotationKeySpec>,
    /// Where the object's table starts in the scene file, for a scene read from one.
    pub location: Option<FileLoc>,
}

/// The derived form, with `spin` only where there is one: a scene's `Debug` form is part of
/// its manifests' fingerprint, which stays what it was for scenes without spin.
impl std::fmt::Debug for ObjectSpec {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let mut s = f.debug_struct("ObjectSpec");
        s.field("name", &self.name)
            .field("mesh", &self.mesh)
            .field("scale", &self.scale)
            .field("rotation_deg", &self.rotation_deg)
            .field("position", &self.position)
            .field("beta", &self.beta)
            .field("albedo", &self.albedo)
            .field("bands", &self.bands)
            .field("emission", &self.emission)
            .field("texture", &self.texture);
        if let Some(glow) = &self.emission_texture {
            s.field("emission_texture", glow);
        }
        s.field("motion", &self.motion)
            .field("patterns", &self.patterns);
        if let Some(spin) = &self.spin {
            s.field("spin", spin);
        }
        if !self.rotation_keys.is_empty() {
            s.field("rotation_keys", &self.rotation_keys);
        }
        s.field("location", &self.location).finish()
    }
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
// Defaults and constructors.

impl TimeSpec {
    /// One frame at time 0, played at 24 frames per second.
    pub const DEFAULT: TimeSpec = TimeSpec {
        start: 0.0,
        end: 0.0,
        frames: 1,
        fps: 24.0,
    };

    /// `frames` frames from `start` to `end` (observer proper time, scene units), at the default
    /// playback rate.
    pub fn new(start: f64, end: f64, frames: u32) -> TimeSpec {
        TimeSpec {
            start,
            end,
            frames,
            ..TimeSpec::DEFAULT
        }
    }

    /// Applies the rules: finite times, `end` not before `start`, 1 to 10 000 000 frames, a
    /// positive `fps`.
    ///
    /// # Errors
    /// The first rule broken.
    pub fn checked(self) -> Result<TimeSpec, SceneError> {
        self.checked_with_c(SceneDescription::DEFAULT_C)
    }

    /// [`TimeSpec::checked`] for a scene whose speed of light is `c` (times are limited as
    /// lengths c·t).
    ///
    /// # Errors
    /// The first rule broken.
    pub fn checked_with_c(self, c: f64) -> Result<TimeSpec, SceneError> {
        rules::time(self.start, c, "time.start")?;
        rules::time(self.end, c, "time.end")?;
        rules::time_order(self.start, self.end)?;
        rules::frames(i64::from(self.frames))?;
        rules::positive(self.fps, "time.fps")?;
        Ok(self)
    }
}

impl Default for TimeSpec {
    fn default() -> Self {
        TimeSpec::DEFAULT
    }
}

impl ObserverSpec {
    /// At rest at the origin, looking along −Z with +Y up, 60° vertical field of view, 1280×720.
    pub const DEFAULT: ObserverSpec = ObserverSpec {
        position: DVec3::ZERO,
        beta: Beta::ZERO,
        motion: None,
        look: DVec3::NEG_Z,
        up: DVec3::Y,
        turns: Vec::new(),
        fov_deg: 60.0,
        resolution: [1280, 720],
    };

    /// The observer's world line: `motion`, or the inertial line from `position` with `beta`.
    pub fn world_line(&self) -> Motion {
        self.motion.clone().unwrap_or(Motion::Inertial(Inertial {
            origin: self.position,
            beta: self.beta,
        }))
    }

    /// Applies the rules (finite position, non-zero `look`, `up` not parallel to it, field of
    /// view in (0, 180)°, sizes in 1..=65536) and normalises `look` and `up` (made orthogonal
    /// to `look`).
    ///
    /// # Errors
    /// The first rule broken.
    pub fn checked(self) -> Result<ObserverSpec, SceneError> {
        let position = rules::length(self.position, "observer.position")?;
        let look = rules::look(rules::vec3(self.look, "observer.look")?)?;
        let up = rules::up(rules::vec3(self.up, "observer.up")?, look)?;
        let fov_deg = rules::fov_deg(self.fov_deg)?;
        let resolution = rules::resolution(self.resolution.map(i64::from))?;
        Ok(ObserverSpec {
            position,
            look,
            up,
            fov_deg,
            resolution,
            ..self
        })
    }
}

impl Default for ObserverSpec {
    fn default() -> Self {
        ObserverSpec::DEFAULT
    }
}

impl MeshSource {
    /// A builtin shape at its default resolution.
    pub fn builtin(shape: Builtin) -> MeshSource {
        MeshSource::Builtin {
            shape,
            segments: shape.default_segments(),
        }
    }
}

impl ObjectSpec {
    /// An object at rest at the origin with unit scale, no rotation, no colour of its own (the
    /// mesh's colours or [`crate::shading::DEFAULT_ALBEDO`]), no emission and no patterns.
    pub fn new(name: impl Into<String>, mesh: MeshSource) -> ObjectSpec {
        ObjectSpec {
            name: name.into(),
            mesh,
            scale: DVec3::ONE,
            rotation_deg: DVec3::ZERO,
            position: DVec3::ZERO,
            beta: Beta::ZERO,
            albedo: None,
            bands: None,
            emission: None,
            texture: None,
            emission_texture: None,
            motion: Motion::Inertial(Inertial {
                origin: DVec3::ZERO,
                beta: Beta::ZERO,
            }),
            patterns: Vec::new(),
            spin: None,
            rotation_keys: Vec::new(),
            location: None,
        }
    }

    /// Moves inertially: at `position` at world time 0 with velocity `beta`.
    pub fn moving(self, position: DVec3, beta: Beta) -> ObjectSpec {
        ObjectSpec {
            position,
            beta,
            motion: Motion::Inertial(Inertial {
                origin: position,
                beta,
            }),
            ..self
        }
    }

    /// How messages name the object.
    pub(crate) fn label(name: &str) -> String {
        format!("object {}", rules::quoted(name))
    }

    /// Applies the rules: a non-empty name (trimmed), a valid builtin resolution or a mesh
    /// file's type, a finite non-zero scale, finite rotation and position, a non-negative albedo
    /// or five bands (not both), blackbody emission and patterns in range.
    ///
    /// # Errors
    /// The first rule broken.
    pub fn checked(self) -> Result<ObjectSpec, SceneError> {
        let name = rules::object_name(&self.name)?;
        let owner = ObjectSpec::label(&name);
        match &self.mesh {
            MeshSource::Builtin { shape, segments } => {
                rules::segments(*shape, i64::from(*segments), &owner)?;
            }
            MeshSource::File(path) => rules::mesh_file(path, &owner)?,
        }
        rules::scale(self.scale, &owner)?;
        rules::vec3(self.rotation_deg, &format!("{owner}: rotation_deg"))?;
        rules::length(self.position, &format!("{owner}: position"))?;
        if let Some(a) = self.albedo {
            rules::albedo(a, &owner)?;
        }
        if let Some(b) = self.bands {
            rules::bands(b, &owner, self.albedo.is_some())?;
        }
        if let Some(e) = self.emission {
            rules::emission(e.temperature_k, e.radiance, &format!("{owner}: emission"))?;
        }
        for t in self.texture.iter().chain(&self.emission_texture) {
            rules::texture(
                t,
                &self.mesh,
                self.bands.is_some(),
                !self.patterns.is_empty(),
                &owner,
            )?;
        }
        let mut patterns = Vec::with_capacity(self.patterns.len());
        for p in self.patterns {
            patterns.push(p.checked(&owner)?);
        }
        let spin = match self.spin {
            Some(s) => {
                rules::spin_fits(&self.motion, &owner)?;
                Some(s.checked(&owner)?)
            }
            None => None,
        };
        if !self.rotation_keys.is_empty() {
            rules::spin_fits(&self.motion, &owner)?;
            rules::rotation_keys(&self.rotation_keys, spin.is_some(), &owner)?;
        }
        Ok(ObjectSpec {
            name,
            patterns,
            spin,
            ..self
        })
    }
}

/// A body turning rigidly about an axis through its origin (`spin = { axis, period, phase_deg }`):
/// in the origin's rest frame the point at rest offset x₀ is at R(â, 2πτ/P + φ) x₀ at the
/// origin's proper time τ ([`crate::kinematics::spin`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpinSpec {
    /// Unit axis through the origin, in the rest frame's axes (the mesh already turned by
    /// `rotation_deg`).
    pub axis: DVec3,
    /// The origin's proper time per turn (scene time units); negative turns the other way
    /// (right-hand rule about `axis`).
    pub period: f64,
    /// Angle at proper time 0, radians.
    pub phase: f64,
}

/// One orientation key (`rotation_keys = [[τ, axis_x, axis_y, axis_z, angle_deg], ...]`): the body
/// turned by `angle` about `axis` (rest-frame axes) at the origin's proper time `time`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RotationKeySpec {
    /// The origin's proper time (scene time units).
    pub time: f64,
    /// The axis (non-zero).
    pub axis: DVec3,
    /// The angle, radians.
    pub angle: f64,
}

impl ObjectSpec {
    /// How the body turns, in internal units (time × c), if it does: its `spin` or its
    /// `rotation_keys`.
    pub fn turn(&self, c: f64) -> Option<crate::kinematics::Turn> {
        use crate::kinematics::{RotationKeys, Turn};
        if let Some(s) = &self.spin {
            return Some(Turn::Steady(s.spin(c)));
        }
        if self.rotation_keys.is_empty() {
            return None;
        }
        let keys: Vec<(f64, DVec3, f64)> = self
            .rotation_keys
            .iter()
            .map(|k| (k.time * c, k.axis, k.angle))
            .collect();
        RotationKeys::new(&keys).ok().map(Turn::Keyed)
    }
}

impl SpinSpec {
    /// The rotation in internal units (time × c) for a scene whose speed of light is `c`.
    pub fn spin(&self, c: f64) -> crate::kinematics::Spin {
        crate::kinematics::Spin {
            axis: self.axis,
            omega: std::f64::consts::TAU / (self.period * c),
            phase: self.phase,
        }
    }

    fn checked(self, owner: &str) -> Result<SpinSpec, SceneError> {
        rules::turn_period(self.period, &format!("{owner}: spin.period"))?;
        rules::turn_phase(self.phase, &format!("{owner}: spin.phase_deg"))?;
        let axis = rules::turn_axis(self.axis, &format!("{owner}: spin.axis"))?;
        Ok(SpinSpec { axis, ..self })
    }
}

impl PatternSpec {
    /// The axis of a pattern that names none.
    pub const DEFAULT_AXIS: DVec3 = DVec3::Y;

    fn checked(self, owner: &str) -> Result<PatternSpec, SceneError> {
        for (x, what) in [(self.length, "length"), (self.width, "width")] {
            let what = format!("{owner}: pattern.{what}");
            rules::at_most(rules::positive(x, &what)?, rules::MAX_LENGTH, &what)?;
        }
        rules::turn_period(self.period, &format!("{owner}: pattern.period"))?;
        rules::turn_phase(self.phase, &format!("{owner}: pattern.phase_deg"))?;
        let axis = rules::turn_axis(self.axis, &format!("{owner}: pattern.axis"))?;
        let e = self.emission;
        rules::emission(
            e.temperature_k,
            e.radiance,
            &format!("{owner}: pattern.emission"),
        )?;
        Ok(PatternSpec { axis, ..self })
    }
}

impl EmissionSpec {
    /// The radiance of an emission that names none.
    pub const DEFAULT_RADIANCE: f64 = 1.0;
}

impl ColourSpec {
    /// Applies the rules: positive `exposure` and `shift_compress`.
    ///
    /// # Errors
    /// The first rule broken.
    pub fn checked(self) -> Result<ColourSpec, SceneError> {
        rules::intensity(self.exposure, "colour.exposure", false)?;
        let s = rules::positive(self.shift_compress, "colour.shift_compress")?;
        rules::at_most(s, 1e3, "colour.shift_compress")?;
        Ok(self)
    }
}

impl AccuracySpec {
    /// Applies the rules: a positive tolerance, `doppler_tolerance` in 0..=10, `max_depth` in
    /// 0..=24, `max_triangles` in 1..=10⁹.
    ///
    /// # Errors
    /// The first rule broken.
    pub fn checked(self) -> Result<AccuracySpec, SceneError> {
        match self.tolerance {
            ToleranceSpec::Pixels(px) => rules::tolerance_px(px)?,
            ToleranceSpec::Arcmin(am) => rules::tolerance_arcmin(am)?,
        };
        rules::doppler_tolerance(self.doppler_tolerance)?;
        rules::max_depth(i64::from(self.max_depth))?;
        rules::max_triangles(i64::try_from(self.max_triangles).unwrap_or(i64::MAX))?;
        Ok(self)
    }
}

impl SceneDescription {
    /// The speed of light of a scene that gives none.
    pub const DEFAULT_C: f64 = 1.0;
    /// The name of a scene that gives none.
    pub const DEFAULT_NAME: &'static str = "untitled";

    /// A scene of these objects with every other setting at its default (c = 1, one frame at
    /// time 0, the default observer, every effect, no lights and ambient 1, spectral colour,
    /// default accuracy). Not yet checked: finish with [`SceneDescription::checked`].
    pub fn new(objects: Vec<ObjectSpec>) -> SceneDescription {
        SceneDescription {
            name: SceneDescription::DEFAULT_NAME.to_string(),
            c: SceneDescription::DEFAULT_C,
            time: TimeSpec::DEFAULT,
            observer: ObserverSpec::DEFAULT,
            effects: Effects::ALL,
            lighting: Lighting::DEFAULT,
            colour: ColourSpec::DEFAULT,
            accuracy: AccuracySpec::DEFAULT,
            objects,
        }
    }

    /// Applies every rule the TOML reader applies to a scene built in code, with the same
    /// messages (without file locations): see the `checked` method of each part, plus a
    /// positive finite `c`, at least one object and unique object names.
    ///
    /// # Errors
    /// The first rule broken.
    pub fn checked(self) -> Result<SceneDescription, SceneError> {
        let c = rules::speed_of_light(self.c)?;
        let time = self.time.checked_with_c(c)?;
        let observer = self.observer.checked()?;
        let mut objects: Vec<ObjectSpec> = Vec::with_capacity(self.objects.len());
        for o in self.objects {
            let o = o.checked()?;
            rules::unique_name(objects.iter().map(|p| p.name.as_str()), &o.name)?;
            objects.push(o);
        }
        if objects.is_empty() {
            return Err(SceneError::no_objects(&self.name));
        }
        let lighting = self.lighting.checked()?;
        for (i, l) in lighting.lights.iter().enumerate() {
            if let LightKind::Point(Lamp::Attached { object, .. }) = l.kind {
                rules::lamp_carrier(objects.get(object), &LightSpec::label(i))?;
            }
        }
        Ok(SceneDescription {
            c,
            time,
            observer,
            lighting,
            colour: self.colour.checked()?,
            accuracy: self.accuracy.checked()?,
            objects,
            ..self
        })
    }
}
