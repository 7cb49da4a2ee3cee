//! Every range rule of a scene, each once, with the message a user sees when it is broken.
//!
//! The TOML reader ([`super::parse`]) applies them value by value and attaches the value's file
//! location; the programmatic constructors ([`super::SceneDescription::checked`] and the
//! `checked` methods of the specs) apply the same functions to values built in code. A rule
//! returns the accepted value (normalised where the scene stores it normalised) or a [`Rule`]
//! without a location.

use super::{EmissionSpec, SceneErrorKind};
use crate::kinematics::{Beta, BetaError};
use crate::mesh::Builtin;
use glam::DVec3;

/// A broken rule: what kind, and the message naming the key, object and value at fault.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Rule {
    pub kind: SceneErrorKind,
    pub message: String,
}

pub(crate) type Checked<T> = Result<T, Rule>;

fn broken<T>(kind: SceneErrorKind, message: String) -> Checked<T> {
    Err(Rule { kind, message })
}

fn out_of_range<T>(message: String) -> Checked<T> {
    broken(SceneErrorKind::OutOfRange, message)
}

/// Largest magnitude of a length (a position, a keyframe, a mesh's extent after scale) or of a
/// time converted to length (c·t), scene units: far below where a square or a boost in f64 could
/// overflow, and well inside f32 (what the frames store).
pub const MAX_LENGTH: f64 = 1e12;
/// Range of |scale| per axis.
pub const SCALE: std::ops::RangeInclusive<f64> = 1e-9..=1e9;
/// Range of the speed of light c, scene length per scene time.
pub const SPEED_OF_LIGHT: std::ops::RangeInclusive<f64> = 1e-9..=1e9;
/// Largest exposure, light intensity, ambient intensity and emitted radiance.
pub const MAX_INTENSITY: f64 = 1e9;
/// Largest albedo or band reflectance.
pub const MAX_ALBEDO: f64 = 1e3;
/// Smallest tolerances: below them the f32 positions of the output carry no more precision.
pub const MIN_TOLERANCE_PX: f64 = 1e-3;
/// Smallest angular tolerance, arc minutes.
pub const MIN_TOLERANCE_ARCMIN: f64 = 1e-3;
/// Smallest vertical field of view, degrees.
pub const MIN_FOV_DEG: f64 = 1e-2;
/// Longest name shown in a message, characters.
const SHOWN_NAME: usize = 60;

/// A name or other user text as messages show it: in quotes, control characters escaped, cut
/// to 60 characters.
pub fn quoted(text: &str) -> String {
    let mut out = String::from("\"");
    let mut chars = text.chars();
    for c in chars.by_ref().take(SHOWN_NAME) {
        out.extend(c.escape_debug());
    }
    if chars.next().is_some() {
        out.push('…');
    }
    out.push('"');
    out
}

/// A length at most [`MAX_LENGTH`] in magnitude (each component).
pub(crate) fn length(v: DVec3, what: &str) -> Checked<DVec3> {
    let v = vec3(v, what)?;
    if v.abs().max_element() > MAX_LENGTH {
        return out_of_range(format!(
            "{what} {:?} is beyond the largest length relexport computes with ({MAX_LENGTH:e} \
             scene units)",
            v.to_array()
        ));
    }
    Ok(v)
}

/// A number of magnitude at most `max`.
pub(crate) fn at_most(x: f64, max: f64, what: &str) -> Checked<f64> {
    let x = finite(x, what)?;
    if x.abs() > max {
        return out_of_range(format!("{what} must be at most {max:e}, got {x:e}"));
    }
    Ok(x)
}

/// A time whose length c·t stays within [`MAX_LENGTH`].
pub(crate) fn time(t: f64, c: f64, what: &str) -> Checked<f64> {
    let t = finite(t, what)?;
    if (t * c).abs() > MAX_LENGTH {
        return out_of_range(format!(
            "{what} = {t:e} is beyond the longest time relexport computes with (c·t up to \
             {MAX_LENGTH:e} scene units)"
        ));
    }
    Ok(t)
}

/// Largest number of frames of a scene.
pub(crate) const MAX_FRAMES: i64 = 10_000_000;
/// Largest image side, pixels.
pub(crate) const MAX_RESOLUTION: i64 = 65_536;
/// Blackbody temperatures a scene may give, kelvin.
pub(crate) const TEMPERATURE_K: std::ops::RangeInclusive<f64> = 1.0..=1e6;

pub(crate) fn finite(x: f64, what: &str) -> Checked<f64> {
    if x.is_finite() {
        Ok(x)
    } else {
        broken(
            SceneErrorKind::NonFinite,
            format!("{what} must be a finite number, got {x}"),
        )
    }
}

pub(crate) fn vec3(v: DVec3, what: &str) -> Checked<DVec3> {
    if v.is_finite() {
        Ok(v)
    } else {
        broken(
            SceneErrorKind::NonFinite,
            format!("{what} must be finite, got {:?}", v.to_array()),
        )
    }
}

pub(crate) fn positive(x: f64, what: &str) -> Checked<f64> {
    let x = finite(x, what)?;
    if x > 0.0 {
        Ok(x)
    } else {
        out_of_range(format!("{what} must be positive, got {x}"))
    }
}

pub(crate) fn non_negative(x: f64, what: &str) -> Checked<f64> {
    let x = finite(x, what)?;
    if x < 0.0 {
        return out_of_range(format!("{what} must not be negative, got {x}"));
    }
    Ok(x)
}

pub(crate) fn temperature(t: f64, what: &str) -> Checked<f64> {
    if t.is_finite() && TEMPERATURE_K.contains(&t) {
        Ok(t)
    } else {
        out_of_range(format!(
            "{what} must be a temperature between 1 and 1e6 K, got {t}"
        ))
    }
}

/// A velocity of `owner` ("observer", "object \"a\"", …), as a fraction of c.
pub(crate) fn beta(v: DVec3, owner: &str) -> Checked<Beta> {
    let b = vec3(v, &format!("{owner}: velocity"))?;
    Beta::new(b).or_else(|e| match e {
        BetaError::NotSubluminal { speed } => broken(
            SceneErrorKind::NotSubluminal,
            format!(
                "{owner}: velocity {:?} has speed |β| = {speed}, which is not below the speed \
                 of light (velocities are fractions of c and need |β| < 1)",
                b.to_array()
            ),
        ),
        BetaError::NotFinite(a) => broken(
            SceneErrorKind::NonFinite,
            format!("{owner}: velocity must be finite, got {a:?}"),
        ),
    })
}

pub(crate) fn speed_of_light(c: f64) -> Checked<f64> {
    let c = positive(c, "c (the speed of light)")?;
    if !SPEED_OF_LIGHT.contains(&c) {
        return out_of_range(format!(
            "c (the speed of light) must be between {:e} and {:e} scene lengths per scene time, \
             got {c:e}",
            SPEED_OF_LIGHT.start(),
            SPEED_OF_LIGHT.end()
        ));
    }
    Ok(c)
}

pub(crate) fn time_order(start: f64, end: f64) -> Checked<()> {
    if end < start {
        return out_of_range(format!("time.end = {end} is before time.start = {start}"));
    }
    Ok(())
}

pub(crate) fn frames(n: i64) -> Checked<u32> {
    if !(1..=MAX_FRAMES).contains(&n) {
        return out_of_range(format!(
            "time.frames must be between 1 and {MAX_FRAMES}, got {n}"
        ));
    }
    Ok(n as u32)
}

/// The viewing direction, normalised.
pub(crate) fn look(look: DVec3) -> Checked<DVec3> {
    if look.length() == 0.0 {
        return out_of_range("observer.look must be a non-zero vector".to_string());
    }
    Ok(look.normalize())
}

/// The up direction made orthogonal to the (unit) viewing direction, normalised.
pub(crate) fn up(up: DVec3, look: DVec3) -> Checked<DVec3> {
    let up_ortho = up - look * up.dot(look);
    if up.length() == 0.0 || up_ortho.length() <= 1e-9 * up.length() {
        return out_of_range(format!(
            "observer.up {:?} must be non-zero and not parallel to observer.look {:?}",
            up.to_array(),
            look.to_array()
        ));
    }
    Ok(up_ortho.normalize())
}

pub(crate) fn fov_deg(v: f64) -> Checked<f64> {
    let v = finite(v, "observer.fov_deg")?;
    if !(v > 0.0 && v < 180.0) {
        return out_of_range(format!(
            "observer.fov_deg must be in (0, 180) degrees, got {v}"
        ));
    }
    if v < MIN_FOV_DEG {
        return out_of_range(format!(
            "observer.fov_deg must be at least {MIN_FOV_DEG} degrees, got {v:e}"
        ));
    }
    Ok(v)
}

pub(crate) fn tolerance_px(v: f64) -> Checked<f64> {
    let v = positive(v, "accuracy.tolerance_px")?;
    if v < MIN_TOLERANCE_PX {
        return out_of_range(format!(
            "accuracy.tolerance_px must be at least {MIN_TOLERANCE_PX} (the frames store f32 \
             positions, which hold no finer detail), got {v:e}"
        ));
    }
    Ok(v)
}

pub(crate) fn tolerance_arcmin(v: f64) -> Checked<f64> {
    let v = positive(v, "accuracy.tolerance_arcmin")?;
    if v < MIN_TOLERANCE_ARCMIN {
        return out_of_range(format!(
            "accuracy.tolerance_arcmin must be at least {MIN_TOLERANCE_ARCMIN} (the frames store \
             f32 positions, which hold no finer detail), got {v:e}"
        ));
    }
    Ok(v)
}

pub(crate) fn resolution([w, h]: [i64; 2]) -> Checked<[u32; 2]> {
    if !(1..=MAX_RESOLUTION).contains(&w) || !(1..=MAX_RESOLUTION).contains(&h) {
        return out_of_range(format!(
            "observer.resolution must be two sizes in 1..={MAX_RESOLUTION} pixels, got [{w}, {h}]"
        ));
    }
    Ok([w as u32, h as u32])
}

/// An object's name, trimmed.
pub(crate) fn object_name(name: &str) -> Checked<String> {
    let name = name.trim();
    if name.is_empty() {
        return out_of_range("object name must not be empty".to_string());
    }
    Ok(name.to_string())
}

pub(crate) fn unique_name<'a>(
    mut earlier: impl Iterator<Item = &'a str>,
    name: &str,
) -> Checked<()> {
    if earlier.any(|p| p == name) {
        return broken(
            SceneErrorKind::DuplicateName,
            format!(
                "duplicate object name {} (object names must be unique: they become glTF node \
                 names)",
                quoted(name)
            ),
        );
    }
    Ok(())
}

/// A positive intensity-like value (exposure, light or ambient intensity) up to
/// [`MAX_INTENSITY`].
pub(crate) fn intensity(x: f64, what: &str, zero_allowed: bool) -> Checked<f64> {
    let x = if zero_allowed {
        non_negative(x, what)?
    } else {
        positive(x, what)?
    };
    at_most(x, MAX_INTENSITY, what)
}

pub(crate) fn segments(shape: Builtin, n: i64, owner: &str) -> Checked<u32> {
    let n = u32::try_from(n).unwrap_or(0);
    if let Err(e) = shape.mesh_check(n) {
        return out_of_range(format!("{owner}: {e}"));
    }
    Ok(n)
}

pub(crate) fn mesh_file(path: &str, owner: &str) -> Checked<()> {
    let lower = path.to_ascii_lowercase();
    if !(lower.ends_with(".obj") || lower.ends_with(".gltf") || lower.ends_with(".glb")) {
        return broken(
            SceneErrorKind::BadMesh,
            format!(
                "{owner}: mesh {} is neither builtin:<shape> nor an .obj, .gltf or .glb file",
                quoted(path)
            ),
        );
    }
    Ok(())
}

/// An object's `texture`: a .png or .jpg file, on a mesh that can carry texture coordinates,
/// without Betts' bands (a band reflectance has no RGB texel to uplift) and without clock
/// patterns (the bake does not draw them).
pub(crate) fn texture(
    path: &str,
    mesh: &crate::scene::MeshSource,
    with_bands: bool,
    with_patterns: bool,
    owner: &str,
) -> Checked<()> {
    let lower = path.to_ascii_lowercase();
    if !(lower.ends_with(".png") || lower.ends_with(".jpg") || lower.ends_with(".jpeg")) {
        return broken(
            SceneErrorKind::BadMesh,
            format!(
                "{owner}: texture {} is not a .png or .jpg file",
                quoted(path)
            ),
        );
    }
    if let crate::scene::MeshSource::Builtin { shape, .. } = mesh {
        if !shape.has_uvs() {
            return broken(
                SceneErrorKind::BadMesh,
                format!(
                    "{owner}: builtin:{} has no texture coordinates (sphere, cube and plane do)",
                    shape.name()
                ),
            );
        }
    }
    if with_bands {
        return out_of_range(format!("{owner}: give either a texture or bands, not both"));
    }
    if with_patterns {
        return out_of_range(format!(
            "{owner}: a textured object cannot carry clock patterns (the baked texture does not draw them)"
        ));
    }
    Ok(())
}

pub(crate) fn scale(v: DVec3, owner: &str) -> Checked<DVec3> {
    if !v.is_finite() || v.x == 0.0 || v.y == 0.0 || v.z == 0.0 {
        return out_of_range(format!(
            "{owner}: scale must be finite and non-zero, got {:?}",
            v.to_array()
        ));
    }
    if !v.to_array().iter().all(|x| SCALE.contains(&x.abs())) {
        return out_of_range(format!(
            "{owner}: scale must be between {:e} and {:e} in magnitude on every axis, got {:?}",
            SCALE.start(),
            SCALE.end(),
            v.to_array()
        ));
    }
    Ok(v)
}

pub(crate) fn albedo(v: DVec3, owner: &str) -> Checked<DVec3> {
    let v = vec3(v, &format!("{owner}: albedo"))?;
    if v.max_element() > MAX_ALBEDO {
        return out_of_range(format!(
            "{owner}: albedo must be at most {MAX_ALBEDO:e}, got {:?}",
            v.to_array()
        ));
    }
    if v.min_element() < 0.0 {
        return out_of_range(format!(
            "{owner}: albedo must not be negative, got {:?}",
            v.to_array()
        ));
    }
    Ok(v)
}

pub(crate) fn bands(v: [f64; 5], owner: &str, with_albedo: bool) -> Checked<[f64; 5]> {
    if v.iter()
        .any(|x| !x.is_finite() || *x < 0.0 || *x > MAX_ALBEDO)
    {
        return out_of_range(format!(
            "{owner}: bands must be five finite, non-negative values up to {MAX_ALBEDO:e}, got {v:?}"
        ));
    }
    if with_albedo {
        return out_of_range(format!("{owner}: give either albedo or bands, not both"));
    }
    Ok(v)
}

/// A blackbody emission; `what` names it ("object \"a\": emission").
pub(crate) fn emission(temperature_k: f64, radiance: f64, what: &str) -> Checked<EmissionSpec> {
    let temperature_k = temperature(temperature_k, &format!("{what}.blackbody_k"))?;
    if !(radiance.is_finite() && radiance >= 0.0) {
        return out_of_range(format!(
            "{what}.radiance must be finite and non-negative, got {radiance}"
        ));
    }
    at_most(radiance, MAX_INTENSITY, &format!("{what}.radiance"))?;
    Ok(EmissionSpec {
        temperature_k,
        radiance,
    })
}

/// The period of a turn (a clock hand's or a spinning body's); `what` names the field.
pub(crate) fn turn_period(period: f64, what: &str) -> Checked<f64> {
    if !(period.is_finite() && period.abs() >= 1e-12 && period.abs() <= MAX_LENGTH) {
        return out_of_range(format!(
            "{what} must be finite and non-zero, between 1e-12 and 1e12 in magnitude, got {period}"
        ));
    }
    Ok(period)
}

/// The phase of a turn, degrees; `what` names the field.
pub(crate) fn turn_phase(phase_deg: f64, what: &str) -> Checked<f64> {
    if !phase_deg.is_finite() {
        return broken(SceneErrorKind::NonFinite, format!("{what} must be finite"));
    }
    Ok(phase_deg)
}

/// The axis of a turn, normalised; `what` names the field.
pub(crate) fn turn_axis(axis: DVec3, what: &str) -> Checked<DVec3> {
    let axis = vec3(axis, what)?;
    match axis.try_normalize() {
        Some(a) => Ok(a),
        None => out_of_range(format!("{what} must not be zero")),
    }
}

/// What a spinning body cannot be combined with yet: a keyframed motion (its frame would have to
/// be carried along a curved path), or an accelerated one that does not start from rest (its
/// points start accelerating together in the world frame, not Born-rigidly).
pub(crate) fn spin_fits(motion: &crate::kinematics::Motion, owner: &str) -> Checked<()> {
    use crate::kinematics::Motion;
    match motion {
        Motion::Inertial(_) => Ok(()),
        Motion::Accelerated(h) if h.start_offset() == 0.0 => Ok(()),
        Motion::Accelerated(_) => out_of_range(format!(
            "{owner}: spin on an accelerated body needs it to start from rest (no \
             start_velocity): relexport carries a turning body's frame from rest only"
        )),
        Motion::Keyframes(_) => out_of_range(format!(
            "{owner}: spin needs an inertial or an accelerated motion (a spinning keyframed body \
             is not supported)"
        )),
    }
}

/// The object a lamp rides (`attached_to`): it must exist and must not turn (a lamp on a
/// turning body would turn with it, which relexport does not follow yet).
pub(crate) fn lamp_carrier(object: Option<&super::ObjectSpec>, what: &str) -> Checked<()> {
    let Some(o) = object else {
        return out_of_range(format!("{what}: attached_to names no object of the scene"));
    };
    if o.spin.is_some() || !o.rotation_keys.is_empty() {
        return out_of_range(format!(
            "{what}: a lamp attached to a turning body ({}) is not supported",
            quoted(&o.name)
        ));
    }
    Ok(())
}

/// Orientation keys: finite, strictly increasing times within the time limits, non-zero axes,
/// finite angles; not together with `spin`.
pub(crate) fn rotation_keys(
    keys: &[super::RotationKeySpec],
    spin: bool,
    owner: &str,
) -> Checked<()> {
    if spin {
        return out_of_range(format!("{owner}: give spin or rotation_keys, not both"));
    }
    for (i, k) in keys.iter().enumerate() {
        let what = format!("{owner}: rotation_keys[{i}]");
        if !(k.time.is_finite() && k.time.abs() <= MAX_LENGTH) {
            return out_of_range(format!("{what}: the time must be finite, got {}", k.time));
        }
        if i > 0 && k.time <= keys[i - 1].time {
            return out_of_range(format!(
                "{what}: times must increase strictly ({} after {})",
                k.time,
                keys[i - 1].time
            ));
        }
        vec3(k.axis, &format!("{what}: axis"))?;
        if k.axis.length() == 0.0 {
            return out_of_range(format!("{what}: the axis must not be zero"));
        }
        if !k.angle.is_finite() {
            return broken(
                SceneErrorKind::NonFinite,
                format!("{what}: the angle must be finite"),
            );
        }
    }
    Ok(())
}

/// The direction towards a light, normalised; `what` is "light N".
pub(crate) fn light_direction(d: DVec3, what: &str) -> Checked<DVec3> {
    let d = vec3(d, &format!("{what}: direction"))?;
    if d.length() == 0.0 {
        return out_of_range(format!(
            "{what}: direction must be a non-zero vector (towards the light)"
        ));
    }
    Ok(d.normalize())
}

/// Range of `accuracy.doppler_tolerance` (0: off).
pub(crate) const DOPPLER_TOLERANCE: std::ops::RangeInclusive<f64> = 0.0..=10.0;
/// Range of `accuracy.max_depth`.
pub(crate) const MAX_DEPTH: std::ops::RangeInclusive<i64> = 0..=24;
/// Range of `accuracy.max_triangles`.
pub(crate) const MAX_TRIANGLES: std::ops::RangeInclusive<i64> = 1..=1_000_000_000;
/// Largest `colour.shift_compress`.
pub(crate) const MAX_SHIFT_COMPRESS: f64 = 1e3;

pub(crate) fn doppler_tolerance(v: f64) -> Checked<f64> {
    if !(v.is_finite() && DOPPLER_TOLERANCE.contains(&v)) {
        return out_of_range(format!(
            "accuracy.doppler_tolerance must be in 0..=10 (0: off), got {v}"
        ));
    }
    Ok(v)
}

pub(crate) fn max_depth(v: i64) -> Checked<u32> {
    if !MAX_DEPTH.contains(&v) {
        return out_of_range(format!(
            "accuracy.max_depth must be in {}..={}, got {v}",
            MAX_DEPTH.start(),
            MAX_DEPTH.end()
        ));
    }
    Ok(v as u32)
}

pub(crate) fn max_triangles(v: i64) -> Checked<usize> {
    if !MAX_TRIANGLES.contains(&v) {
        return out_of_range(format!(
            "accuracy.max_triangles must be in {}..={}, got {v}",
            MAX_TRIANGLES.start(),
            MAX_TRIANGLES.end()
        ));
    }
    Ok(v as usize)
}
