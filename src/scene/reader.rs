//! The TOML reader: scene text → [`SceneDescription`], every error located in the file.
//!
//! Serde reads the text into `Raw*` mirrors that keep each value's span; each value then goes
//! through its rule in [`super::rules`] (the same rules the programmatic constructors apply), and
//! a broken rule becomes a [`SceneError`] with the [`FileLoc`] of the value at fault.

use super::lights::{parse_lighting, RawAmbient, RawLight};
use super::rules::{self, Checked};
use super::turns::{parse_pattern, parse_spin, RawPattern, RawSpin};
use super::*;
use crate::kinematics::{Beta, Motion};
use crate::mesh::Builtin;
use glam::DVec3;
use serde::Deserialize;
use toml::Spanned;

// Raw (as written) structures.

pub(super) type F = Spanned<f64>;
pub(super) type V3 = Spanned<[f64; 3]>;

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
pub(super) struct RawEmission {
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
    motion: Option<Spanned<RawMotion>>,
    turns: Option<Spanned<Vec<[f64; 7]>>>,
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
    texture: Option<Spanned<String>>,
    emission_texture: Option<Spanned<String>>,
    motion: Option<Spanned<RawMotion>>,
    pattern: Option<Vec<Spanned<RawPattern>>>,
    spin: Option<Spanned<RawSpin>>,
    rotation_keys: Option<Spanned<Vec<[f64; 5]>>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawMotion {
    kind: Spanned<String>,
    acceleration: Option<V3>,
    start_velocity: Option<V3>,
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
                    rules::at_most(x, 1e3, "colour.shift_compress"),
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
