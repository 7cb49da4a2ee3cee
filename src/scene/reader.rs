//! The TOML reader: scene text → [`SceneDescription`], every error located in the file.
//!
//! Serde reads the text into `Raw*` mirrors that keep each value's span; each value then goes
//! through its rule in [`super::rules`] (the same rules the programmatic constructors apply), and
//! a broken rule becomes a [`SceneError`] with the [`FileLoc`] of the value at fault.

use super::lights::{parse_lighting, RawAmbient, RawLight};
use super::rules::{self, Checked};
use super::schema::Spanned;
use super::turns::{parse_pattern, parse_spin, RawPattern, RawSpin};
use super::*;
use crate::kinematics::{Beta, Motion};
use crate::mesh::Builtin;
use glam::DVec3;
use schemars::JsonSchema;
use serde::Deserialize;

// Raw (as written) structures: the scene format's one definition. Their doc comments are the
// descriptions of `relexport schema`, their `schemars` attributes its ranges and defaults (the
// constants the rules and the model use).

pub(super) type F = Spanned<f64>;
pub(super) type V3 = Spanned<[f64; 3]>;

/// A relexport scene: objects with their motion and colour, the observer, lights, the frame
/// times and what accuracy to draw them to. Lengths in any unit, `c` in length per time unit,
/// velocities as fractions of c, positions at world time 0.
#[derive(Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub(super) struct RawScene {
    /// The scene's name (the frames' glTF scene name).
    #[schemars(extend("default" = SceneDescription::DEFAULT_NAME))]
    name: Option<String>,
    /// The speed of light, scene length per scene time.
    #[schemars(extend("default" = SceneDescription::DEFAULT_C,
        "minimum" = *rules::SPEED_OF_LIGHT.start(), "maximum" = *rules::SPEED_OF_LIGHT.end()))]
    c: Option<F>,
    /// The frame times (the observer's proper time).
    time: Option<RawTime>,
    /// The observer and its camera.
    observer: Option<RawObserver>,
    /// Which physical effects to draw; each defaults to true.
    effects: Option<Effects>,
    /// Distant lights and point lamps.
    #[serde(rename = "light", default)]
    lights: Vec<Spanned<RawLight>>,
    /// Ambient light (D65 daylight, isotropic in each object's rest frame).
    ambient: Option<RawAmbient>,
    /// How spectra become the frames' colours.
    colour: Option<RawColour>,
    /// How finely edges are subdivided so that they follow their curved images.
    accuracy: Option<RawAccuracy>,
    /// The objects (at least one).
    #[serde(rename = "object", default)]
    #[schemars(length(min = 1))]
    objects: Vec<Spanned<RawObject>>,
}

/// How spectra become the frames' colours.
#[derive(Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
struct RawColour {
    /// "spectral": reflectances and lights as spectra, shifted and integrated against the CIE
    /// observer; "bands": Betts' five reflectance bands (IR, R, G, B, UV).
    #[schemars(extend("default" = "spectral", "enum" = ["spectral", "bands"]))]
    model: Option<Spanned<String>>,
    /// Scale of the output colours (linear).
    #[schemars(extend("default" = ColourSpec::DEFAULT.exposure,
        "exclusiveMinimum" = 0.0, "maximum" = rules::MAX_INTENSITY))]
    exposure: Option<F>,
    /// Compresses the Doppler factor's logarithm before colour (1: the true shift).
    #[schemars(extend("default" = ColourSpec::DEFAULT.shift_compress,
        "exclusiveMinimum" = 0.0, "maximum" = rules::MAX_SHIFT_COMPRESS))]
    shift_compress: Option<F>,
    /// "lights": white balance to the scene's lights, as a camera would; "none": to D65.
    #[schemars(extend("default" = "none", "enum" = ["none", "lights"]))]
    white_balance: Option<Spanned<String>>,
}

/// How finely edges are subdivided so that they follow their curved images.
#[derive(Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
struct RawAccuracy {
    /// Subdivide long edges (false: the mesh's own vertices only).
    #[schemars(extend("default" = AccuracySpec::DEFAULT.subdivide))]
    subdivide: Option<bool>,
    /// Largest distance, in pixels of the observer's image, between a drawn edge and the true
    /// curved image of the edge. Not together with tolerance_arcmin.
    #[schemars(extend("default" = 0.5, "minimum" = rules::MIN_TOLERANCE_PX))]
    tolerance_px: Option<F>,
    /// The tolerance as an angle on the observer's sky, arc minutes (camera-free). Not together
    /// with tolerance_px.
    #[schemars(extend("minimum" = rules::MIN_TOLERANCE_ARCMIN))]
    tolerance_arcmin: Option<F>,
    /// Deepest subdivision of one edge (halvings).
    #[schemars(extend("default" = AccuracySpec::DEFAULT.max_depth,
        "minimum" = *rules::MAX_DEPTH.start(), "maximum" = *rules::MAX_DEPTH.end()))]
    max_depth: Option<Spanned<i64>>,
    /// Most triangles a frame of one object may have (past it, subdivision stops and says so).
    #[schemars(extend("default" = AccuracySpec::DEFAULT.max_triangles,
        "minimum" = *rules::MAX_TRIANGLES.start(), "maximum" = *rules::MAX_TRIANGLES.end()))]
    max_triangles: Option<Spanned<i64>>,
    /// Largest change of ln D (the Doppler factor) along a drawn edge (0: off).
    #[schemars(extend("default" = AccuracySpec::DEFAULT.doppler_tolerance,
        "minimum" = *rules::DOPPLER_TOLERANCE.start(),
        "maximum" = *rules::DOPPLER_TOLERANCE.end()))]
    doppler_tolerance: Option<F>,
    /// "adaptive": triangles follow each frame's splits; "fixed": one triangulation for the
    /// whole sequence (the same vertex count every frame).
    #[schemars(extend("default" = "adaptive", "enum" = ["adaptive", "fixed"]))]
    topology: Option<Spanned<String>>,
}

/// A blackbody emission.
#[derive(Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub(super) struct RawEmission {
    /// Temperature in the emitter's rest frame, kelvin.
    #[schemars(extend("minimum" = *rules::TEMPERATURE_K.start(),
        "maximum" = *rules::TEMPERATURE_K.end()))]
    blackbody_k: f64,
    /// Radiance scale (1: a surface of that temperature as bright as a white one lit by an
    /// intensity-1 light).
    #[schemars(extend("default" = EmissionSpec::DEFAULT_RADIANCE, "minimum" = 0.0,
        "maximum" = rules::MAX_INTENSITY))]
    radiance: Option<f64>,
}

/// The frame times.
#[derive(Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
struct RawTime {
    /// Observer proper time of frame 0.
    #[schemars(extend("default" = TimeSpec::DEFAULT.start))]
    start: Option<F>,
    /// Observer proper time of the last frame (default: start).
    end: Option<F>,
    /// Number of frames; frame k is seen at start + k (end − start)/(frames − 1).
    #[schemars(extend("default" = TimeSpec::DEFAULT.frames, "minimum" = 1,
        "maximum" = rules::MAX_FRAMES))]
    frames: Option<Spanned<i64>>,
    /// Playback rate for renderers, frames per second.
    #[schemars(extend("default" = TimeSpec::DEFAULT.fps, "exclusiveMinimum" = 0.0))]
    fps: Option<F>,
}

/// The observer and its camera.
#[derive(Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
struct RawObserver {
    /// World position at world time 0 (its clock reads 0 there). Not with keyframed motion.
    #[schemars(extend("default" = ObserverSpec::DEFAULT.position.to_array()))]
    position: Option<V3>,
    /// Velocity, world frame, fraction of c (|velocity| < 1). Not with a motion other than
    /// inertial.
    #[schemars(extend("default" = [0.0, 0.0, 0.0]))]
    velocity: Option<V3>,
    /// A world line other than constant velocity: accelerated or keyframed.
    motion: Option<Spanned<RawMotion>>,
    /// Camera turns: [τ, look x, y, z, up x, y, z] at observer proper times τ (slerped).
    turns: Option<Spanned<Vec<[f64; 7]>>>,
    /// Viewing direction in the observer's frame.
    #[schemars(extend("default" = ObserverSpec::DEFAULT.look.to_array()))]
    look: Option<V3>,
    /// Up direction (made perpendicular to look).
    #[schemars(extend("default" = ObserverSpec::DEFAULT.up.to_array()))]
    up: Option<V3>,
    /// Vertical field of view, degrees.
    #[schemars(extend("default" = ObserverSpec::DEFAULT.fov_deg, "minimum" = rules::MIN_FOV_DEG,
        "exclusiveMaximum" = 180.0))]
    fov_deg: Option<F>,
    /// Image width and height, pixels.
    #[schemars(extend("default" = ObserverSpec::DEFAULT.resolution,
        "items" = { "type": "integer", "minimum": 1, "maximum": rules::MAX_RESOLUTION }))]
    resolution: Option<Spanned<[i64; 2]>>,
}

/// One scale for every axis, or one per axis.
#[derive(Deserialize, JsonSchema)]
#[serde(untagged)]
enum RawScale {
    /// The same scale on every axis.
    Uniform(f64),
    /// A scale per axis.
    PerAxis([f64; 3]),
}

/// An object: a mesh, how it moves and what it looks like.
#[derive(Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
struct RawObject {
    /// Unique name; the glTF node's name.
    name: Spanned<String>,
    /// "builtin:sphere", "builtin:cube", "builtin:plane", "builtin:cylinder", or a path to an
    /// .obj, .gltf or .glb file relative to the scene file.
    mesh: Spanned<String>,
    /// Resolution of a builtin mesh (default: the builtin's own); only for builtins.
    segments: Option<Spanned<i64>>,
    /// Rest-frame scale, before the rotation.
    #[schemars(extend("default" = [1.0, 1.0, 1.0]))]
    scale: Option<Spanned<RawScale>>,
    /// Rest-frame orientation, XYZ Euler angles in degrees (about X, then Y, then Z).
    #[schemars(extend("default" = [0.0, 0.0, 0.0]))]
    rotation_deg: Option<V3>,
    /// World position of the object's origin at world time 0. Not with keyframed motion.
    #[schemars(extend("default" = [0.0, 0.0, 0.0]))]
    position: Option<V3>,
    /// Velocity, world frame, fraction of c (|velocity| < 1). Not with a motion other than
    /// inertial.
    #[schemars(extend("default" = [0.0, 0.0, 0.0]))]
    velocity: Option<V3>,
    /// Linear RGB reflectance (default: the mesh file's colours, else grey); multiplies a
    /// texture.
    #[schemars(extend("items" = { "type": "number", "minimum": 0.0,
        "maximum": rules::MAX_ALBEDO }))]
    albedo: Option<V3>,
    /// Betts' five reflectance bands (IR, R, G, B, UV); not with albedo or a texture.
    #[schemars(extend("items" = { "type": "number", "minimum": 0.0,
        "maximum": rules::MAX_ALBEDO }))]
    bands: Option<Spanned<[f64; 5]>>,
    /// The surface glows as a blackbody.
    emission: Option<Spanned<RawEmission>>,
    /// An image (PNG, JPEG, EXR) whose texels are the albedo, path relative to the scene file.
    texture: Option<Spanned<String>>,
    /// An emissive image, path relative to the scene file.
    emission_texture: Option<Spanned<String>>,
    /// A world line other than constant velocity: accelerated or keyframed.
    motion: Option<Spanned<RawMotion>>,
    /// Clock hands drawn on the surface, turning in the object's proper time.
    pattern: Option<Vec<Spanned<RawPattern>>>,
    /// The body spins rigidly about an axis through its origin.
    spin: Option<Spanned<RawSpin>>,
    /// Orientation keys [τ, axis x, y, z, angle°] at the object's proper times τ (slerped);
    /// not with spin.
    rotation_keys: Option<Spanned<Vec<[f64; 5]>>>,
}

/// A world line: "inertial" (position and velocity), "accelerated" (Born-rigid, constant proper
/// acceleration from position at world time 0) or "keyframes" (straight paths between keys).
#[derive(Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub(super) struct RawMotion {
    /// "inertial", "accelerated" or "keyframes".
    #[schemars(extend("enum" = ["inertial", "accelerated", "keyframes"]))]
    kind: Spanned<String>,
    /// Proper acceleration, c per scene time, world axes ("accelerated").
    acceleration: Option<V3>,
    /// Velocity at world time 0, fraction of c, parallel to the acceleration ("accelerated").
    #[schemars(extend("default" = [0.0, 0.0, 0.0]))]
    start_velocity: Option<V3>,
    /// [t, x, y, z] keys at world times t, strictly increasing ("keyframes").
    keys: Option<Spanned<Vec<[f64; 4]>>>,
}

pub(super) struct Ctx<'a> {
    text: &'a str,
    file: &'a str,
}

impl Ctx<'_> {
    pub(super) fn loc(&self, offset: usize) -> FileLoc {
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

    pub(super) fn err<T>(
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

    /// A rule's verdict on the value at `offset`.
    pub(super) fn at<T>(&self, offset: usize, checked: Checked<T>) -> Result<T, SceneError> {
        checked.or_else(|r| self.err(r.kind, offset, r.message))
    }

    pub(super) fn positive(&self, v: &F, what: &str) -> Result<f64, SceneError> {
        self.at(v.span().start, rules::positive(*v.get_ref(), what))
    }

    pub(super) fn vec3(&self, v: &V3, what: &str) -> Result<DVec3, SceneError> {
        self.at(
            v.span().start,
            rules::vec3(DVec3::from_array(*v.get_ref()), what),
        )
    }

    pub(super) fn length(
        &self,
        v: &Option<V3>,
        what: &str,
        default: DVec3,
    ) -> Result<DVec3, SceneError> {
        v.as_ref().map_or(Ok(default), |v| {
            self.at(
                v.span().start,
                rules::length(DVec3::from_array(*v.get_ref()), what),
            )
        })
    }

    pub(super) fn opt_vec3(
        &self,
        v: &Option<V3>,
        what: &str,
        default: DVec3,
    ) -> Result<DVec3, SceneError> {
        v.as_ref().map_or(Ok(default), |v| self.vec3(v, what))
    }

    pub(super) fn beta(&self, v: &Option<V3>, owner: &str) -> Result<Beta, SceneError> {
        let Some(v) = v else { return Ok(Beta::ZERO) };
        self.at(
            v.span().start,
            rules::beta(DVec3::from_array(*v.get_ref()), owner),
        )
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
        Some(c) => ctx.at(c.span().start, rules::speed_of_light(*c.get_ref()))?,
        None => SceneDescription::DEFAULT_C,
    };

    let time = parse_time(&ctx, raw.time.as_ref(), c)?;
    let observer = parse_observer(&ctx, raw.observer.as_ref(), c)?;

    let mut objects: Vec<ObjectSpec> = Vec::with_capacity(raw.objects.len());
    for o in &raw.objects {
        let spec = parse_object(&ctx, o, c)?;
        ctx.at(
            o.get_ref().name.span().start,
            rules::unique_name(objects.iter().map(|p| p.name.as_str()), &spec.name),
        )?;
        objects.push(spec);
    }
    if objects.is_empty() {
        return Err(SceneError::no_objects(file));
    }

    let lighting = parse_lighting(&ctx, &raw.lights, raw.ambient.as_ref(), &objects, c)?;
    let colour = parse_colour(&ctx, raw.colour.as_ref())?;
    let accuracy = parse_accuracy(&ctx, raw.accuracy.as_ref())?;

    Ok(SceneDescription {
        name: raw
            .name
            .unwrap_or_else(|| SceneDescription::DEFAULT_NAME.to_string()),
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
    let mut a = AccuracySpec::DEFAULT;
    let Some(r) = raw else {
        return Ok(a);
    };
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
            a.tolerance =
                ToleranceSpec::Pixels(ctx.at(px.span().start, rules::tolerance_px(*px.get_ref()))?)
        }
        (None, Some(am)) => {
            a.tolerance = ToleranceSpec::Arcmin(
                ctx.at(am.span().start, rules::tolerance_arcmin(*am.get_ref()))?,
            )
        }
        (None, None) => {}
    }
    if let Some(d) = &r.doppler_tolerance {
        a.doppler_tolerance = ctx.at(d.span().start, rules::doppler_tolerance(*d.get_ref()))?;
    }
    if let Some(d) = &r.max_depth {
        a.max_depth = ctx.at(d.span().start, rules::max_depth(*d.get_ref()))?;
    }
    if let Some(m) = &r.max_triangles {
        a.max_triangles = ctx.at(m.span().start, rules::max_triangles(*m.get_ref()))?;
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

fn parse_colour(ctx: &Ctx<'_>, raw: Option<&RawColour>) -> Result<ColourSpec, SceneError> {
    let d = ColourSpec::DEFAULT;
    let Some(r) = raw else {
        return Ok(d);
    };
    let model = match &r.model {
        None => d.model,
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
        exposure: r.exposure.as_ref().map_or(Ok(d.exposure), |v| {
            ctx.at(
                v.span().start,
                rules::intensity(*v.get_ref(), "colour.exposure", false),
            )
        })?,
        shift_compress: r
            .shift_compress
            .as_ref()
            .map_or(Ok(d.shift_compress), |v| {
                let x = ctx.positive(v, "colour.shift_compress")?;
                ctx.at(
                    v.span().start,
                    rules::at_most(x, rules::MAX_SHIFT_COMPRESS, "colour.shift_compress"),
                )
            })?,
        white_balance: match &r.white_balance {
            None => d.white_balance,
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

fn parse_time(ctx: &Ctx<'_>, t: Option<&RawTime>, c: f64) -> Result<TimeSpec, SceneError> {
    let d = TimeSpec::DEFAULT;
    let Some(t) = t else {
        return Ok(d);
    };
    let time = |v: &F, what: &str| ctx.at(v.span().start, rules::time(*v.get_ref(), c, what));
    let start = t
        .start
        .as_ref()
        .map_or(Ok(d.start), |v| time(v, "time.start"))?;
    let end = t.end.as_ref().map_or(Ok(start), |v| time(v, "time.end"))?;
    let end_at = t.end.as_ref().map_or(0, |v| v.span().start);
    ctx.at(end_at, rules::time_order(start, end))?;
    let frames = match &t.frames {
        Some(f) => ctx.at(f.span().start, rules::frames(*f.get_ref()))?,
        None => d.frames,
    };
    let fps = match &t.fps {
        Some(f) => ctx.positive(f, "time.fps")?,
        None => d.fps,
    };
    Ok(TimeSpec {
        start,
        end,
        frames,
        fps,
    })
}

fn parse_observer(
    ctx: &Ctx<'_>,
    o: Option<&RawObserver>,
    c: f64,
) -> Result<ObserverSpec, SceneError> {
    let d = ObserverSpec::DEFAULT;
    let Some(o) = o else { return Ok(d) };
    let position = ctx.length(&o.position, "observer.position", d.position)?;
    let beta = ctx.beta(&o.velocity, "observer")?;
    let given = Given {
        motion: o.motion.as_ref(),
        position: o.position.is_some(),
        velocity: o.velocity.is_some(),
    };
    let (motion, position, beta) = parse_motion(ctx, given, "observer", position, beta, c)?;
    let motion = (!motion.is_inertial()).then_some(motion);
    let look = ctx.opt_vec3(&o.look, "observer.look", d.look)?;
    let up = ctx.opt_vec3(&o.up, "observer.up", d.up)?;
    let look_at = o.look.as_ref().map_or(0, |v| v.span().start);
    let look = ctx.at(look_at, rules::look(look))?;
    let up_at = o.up.as_ref().map_or(look_at, |v| v.span().start);
    let up = ctx.at(up_at, rules::up(up, look))?;
    let mut turns = Vec::new();
    if let Some(keys) = &o.turns {
        let at = keys.span().start;
        for k in keys.get_ref() {
            if k.iter().any(|x| !x.is_finite()) {
                return ctx.err(
                    SceneErrorKind::NonFinite,
                    at,
                    format!("observer.turns must be finite, got {k:?}"),
                );
            }
            let t = ctx.at(at, rules::time(k[0], c, "observer.turns time"))?;
            if turns.last().is_some_and(|(last, _, _)| t <= *last) {
                return ctx.err(
                    SceneErrorKind::OutOfRange,
                    at,
                    format!("observer.turns times must increase strictly (at τ = {t})"),
                );
            }
            let key_look = ctx.at(at, rules::look(DVec3::new(k[1], k[2], k[3])))?;
            let key_up = ctx.at(at, rules::up(DVec3::new(k[4], k[5], k[6]), key_look))?;
            turns.push((t, key_look, key_up));
        }
    }
    let fov_deg = match &o.fov_deg {
        Some(f) => ctx.at(f.span().start, rules::fov_deg(*f.get_ref()))?,
        None => d.fov_deg,
    };
    let resolution = match &o.resolution {
        Some(r) => ctx.at(r.span().start, rules::resolution(*r.get_ref()))?,
        None => d.resolution,
    };
    Ok(ObserverSpec {
        position,
        beta,
        motion,
        look,
        up,
        turns,
        fov_deg,
        resolution,
    })
}

fn parse_object(ctx: &Ctx<'_>, o: &Spanned<RawObject>, c: f64) -> Result<ObjectSpec, SceneError> {
    let location = ctx.loc(o.span().start);
    let o = o.get_ref();
    let name = ctx.at(o.name.span().start, rules::object_name(o.name.get_ref()))?;
    let owner = ObjectSpec::label(&name);
    let mesh_text = o.mesh.get_ref().trim();
    let mesh = if let Some(b) = mesh_text.strip_prefix("builtin:") {
        let Some(shape) = Builtin::from_name(b) else {
            let names: Vec<&str> = Builtin::ALL.iter().map(|(n, _)| *n).collect();
            return ctx.err(
                SceneErrorKind::BadMesh,
                o.mesh.span().start,
                format!(
                    "{owner}: unknown builtin mesh {} (builtins: {})",
                    rules::quoted(mesh_text),
                    names.join(", ")
                ),
            );
        };
        let segments = match &o.segments {
            Some(s) => ctx.at(s.span().start, rules::segments(shape, *s.get_ref(), &owner))?,
            None => shape.default_segments(),
        };
        MeshSource::Builtin { shape, segments }
    } else {
        ctx.at(o.mesh.span().start, rules::mesh_file(mesh_text, &owner))?;
        if let Some(s) = &o.segments {
            return ctx.err(
                SceneErrorKind::BadMesh,
                s.span().start,
                format!("{owner}: segments applies only to builtin meshes"),
            );
        }
        MeshSource::File(mesh_text.to_string())
    };
    let d = ObjectSpec::new(name.clone(), mesh.clone());
    let scale = match &o.scale {
        Some(s) => {
            let v = match s.get_ref() {
                RawScale::Uniform(x) => DVec3::splat(*x),
                RawScale::PerAxis(a) => DVec3::from_array(*a),
            };
            ctx.at(s.span().start, rules::scale(v, &owner))?
        }
        None => d.scale,
    };
    let rotation_deg = ctx.opt_vec3(
        &o.rotation_deg,
        &format!("{owner}: rotation_deg"),
        d.rotation_deg,
    )?;
    let position = ctx.length(&o.position, &format!("{owner}: position"), d.position)?;
    let beta = ctx.beta(&o.velocity, &owner)?;
    let albedo = match &o.albedo {
        Some(a) => Some(ctx.at(
            a.span().start,
            rules::albedo(DVec3::from_array(*a.get_ref()), &owner),
        )?),
        None => None,
    };
    let bands = match &o.bands {
        Some(b) => Some(ctx.at(
            b.span().start,
            rules::bands(*b.get_ref(), &owner, albedo.is_some()),
        )?),
        None => None,
    };
    let emission = match &o.emission {
        Some(e) => Some(ctx.at(
            e.span().start,
            raw_emission(e.get_ref(), &format!("{owner}: emission")),
        )?),
        None => None,
    };
    let textured = |t: &Option<Spanned<String>>| -> Result<Option<String>, SceneError> {
        match t {
            Some(t) => {
                ctx.at(
                    t.span().start,
                    rules::texture(
                        t.get_ref(),
                        &mesh,
                        bands.is_some(),
                        o.pattern.as_ref().is_some_and(|p| !p.is_empty()),
                        &owner,
                    ),
                )?;
                Ok(Some(t.get_ref().clone()))
            }
            None => Ok(None),
        }
    };
    let texture = textured(&o.texture)?;
    let emission_texture = textured(&o.emission_texture)?;
    let given = Given {
        motion: o.motion.as_ref(),
        position: o.position.is_some(),
        velocity: o.velocity.is_some(),
    };
    let (motion, position, beta) = parse_motion(ctx, given, &owner, position, beta, c)?;
    let mut patterns = Vec::new();
    for p in o.pattern.iter().flatten() {
        patterns.push(parse_pattern(ctx, p, &owner)?);
    }
    let spin = match &o.spin {
        Some(s) => {
            ctx.at(s.span().start, rules::spin_fits(&motion, &owner))?;
            Some(parse_spin(ctx, s, &owner)?)
        }
        None => None,
    };
    let rotation_keys = match &o.rotation_keys {
        Some(k) => {
            let keys: Vec<RotationKeySpec> = k
                .get_ref()
                .iter()
                .map(|k| RotationKeySpec {
                    time: k[0],
                    axis: DVec3::new(k[1], k[2], k[3]),
                    angle: k[4].to_radians(),
                })
                .collect();
            let at = k.span().start;
            ctx.at(at, rules::spin_fits(&motion, &owner))?;
            ctx.at(at, rules::rotation_keys(&keys, spin.is_some(), &owner))?;
            keys
        }
        None => Vec::new(),
    };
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
        texture,
        emission_texture,
        motion,
        patterns,
        spin,
        rotation_keys,
        location: Some(location),
    })
}

pub(super) fn raw_emission(e: &RawEmission, what: &str) -> Checked<EmissionSpec> {
    rules::emission(
        e.blackbody_k,
        e.radiance.unwrap_or(EmissionSpec::DEFAULT_RADIANCE),
        what,
    )
}

/// `[object.motion]`: the motion, and the reference point's position and velocity at world
/// time 0. `c` converts scene time to internal units.
/// What an object or the observer gives besides its motion.
pub(super) struct Given<'a> {
    pub(super) motion: Option<&'a Spanned<RawMotion>>,
    pub(super) position: bool,
    pub(super) velocity: bool,
}

pub(super) fn parse_motion(
    ctx: &Ctx<'_>,
    o: Given<'_>,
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
    let Some(m) = o.motion else {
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
            if o.velocity {
                return ctx.err(
                    SceneErrorKind::OutOfRange,
                    at,
                    format!(
                        "{owner}: an accelerated world line takes motion.start_velocity, not velocity"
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
            if o.velocity || o.position {
                return ctx.err(
                    SceneErrorKind::OutOfRange,
                    at,
                    format!("{owner}: a keyframed world line takes its positions from motion.keys, not position or velocity"),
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
                ctx.at(
                    kat,
                    rules::time(k[0], c, &format!("{owner}: motion.keys time")),
                )?;
                ctx.at(
                    kat,
                    rules::length(
                        DVec3::new(k[1], k[2], k[3]),
                        &format!("{owner}: motion.keys position"),
                    ),
                )?;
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
