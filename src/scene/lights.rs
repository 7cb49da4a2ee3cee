//! Lights: distant lights and point lamps on world lines (the model, its defaults and rules for
//! scenes built in code), and how the TOML reader reads `[[light]]` and `[ambient]`.

use super::reader::{parse_motion, Ctx, Given, RawMotion, F, V3};
use super::rules;
use super::schema::Spanned;
use super::{ObjectSpec, SceneError, SceneErrorKind};
use crate::kinematics::Motion;
use glam::DVec3;
use schemars::JsonSchema;
use serde::Deserialize;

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

/// Where a light is.
#[derive(Debug, Clone, PartialEq)]
pub enum LightKind {
    /// Infinitely distant (`kind = "distant"`, the default).
    Distant {
        /// Unit vector towards the light, world frame.
        direction: DVec3,
    },
    /// A point lamp on a world line (`kind = "point"`), isotropic in its own rest frame.
    Point(Lamp),
}

/// The world line of a point lamp.
#[derive(Debug, Clone, PartialEq)]
pub enum Lamp {
    /// Its own world line (internal units, as an object's): `position` and `velocity`, or
    /// `motion`.
    Moving(Motion),
    /// Riding an object (`attached_to`) at a rest offset (`offset`, the object's rest frame,
    /// after its scale and rotation are applied to its mesh, scene lengths): the world line of
    /// that material point of the body.
    Attached {
        /// Index of the object in the scene's objects.
        object: usize,
        /// Rest-frame offset from the object's origin.
        offset: DVec3,
    },
}

/// A light: distant or a point lamp.
#[derive(Debug, Clone, PartialEq)]
pub struct LightSpec {
    /// Where it is.
    pub kind: LightKind,
    /// Spectrum in the light's rest frame (the world frame for a distant light).
    pub spectrum: LightSpectrum,
    /// Distant light: a white Lambertian surface at rest facing it has luminance Y = intensity.
    /// Point lamp: a white Lambertian surface at rest facing the lamp at rest at distance 1 (scene
    /// length) has Y = intensity (inverse square law). Default value: 1.
    pub intensity: f64,
}

/// The scene's lights and ambient term.
#[derive(Debug, Clone, PartialEq)]
pub struct Lighting {
    /// Distant lights and point lamps.
    pub lights: Vec<LightSpec>,
    /// Ambient (D65 daylight, isotropic in each object's rest frame) intensity. Default value: 1
    /// when the scene has no `[[light]]` and no `[ambient]`, so that objects show their albedo;
    /// otherwise 0 unless `[ambient] intensity` says.
    pub ambient: f64,
}

impl LightSpec {
    /// A Rayleigh–Jeans light of intensity 1 straight above (+Y).
    pub const DEFAULT: LightSpec = LightSpec {
        kind: LightKind::Distant {
            direction: DVec3::Y,
        },
        spectrum: LightSpectrum::RayleighJeans,
        intensity: 1.0,
    };

    /// The direction towards a distant light, `None` for a point lamp.
    pub fn direction(&self) -> Option<DVec3> {
        match self.kind {
            LightKind::Distant { direction } => Some(direction),
            LightKind::Point(_) => None,
        }
    }

    /// True for a point lamp.
    pub fn is_point(&self) -> bool {
        matches!(self.kind, LightKind::Point(_))
    }

    /// How messages name light `i` (0-based).
    pub(crate) fn label(i: usize) -> String {
        format!("light {}", i + 1)
    }
}

impl Lighting {
    /// No lights, ambient 1: every object shows its albedo.
    pub const DEFAULT: Lighting = Lighting {
        lights: Vec::new(),
        ambient: 1.0,
    };

    /// The ambient intensity of a scene that gives none: 1 without lights, 0 with.
    pub fn default_ambient(lights: &[LightSpec]) -> f64 {
        if lights.is_empty() {
            1.0
        } else {
            0.0
        }
    }

    /// Lights with the default ambient term for them ([`Lighting::default_ambient`]).
    pub fn new(lights: Vec<LightSpec>) -> Lighting {
        let ambient = Lighting::default_ambient(&lights);
        Lighting { lights, ambient }
    }

    /// Applies the rules (non-zero light directions, temperatures in 1..=1e6 K, intensities and
    /// ambient not negative) and normalises the directions.
    ///
    /// # Errors
    /// The first rule broken.
    pub fn checked(self) -> Result<Lighting, SceneError> {
        let mut lights = Vec::with_capacity(self.lights.len());
        for (i, l) in self.lights.into_iter().enumerate() {
            let what = LightSpec::label(i);
            let kind = match l.kind {
                LightKind::Distant { direction } => LightKind::Distant {
                    direction: rules::light_direction(direction, &what)?,
                },
                LightKind::Point(Lamp::Attached { object, offset }) => {
                    rules::length(offset, &format!("{what}: offset"))?;
                    LightKind::Point(Lamp::Attached { object, offset })
                }
                point => point,
            };
            if let LightSpectrum::Blackbody { temperature_k } = l.spectrum {
                rules::temperature(temperature_k, &format!("{what}: blackbody_k"))?;
            }
            rules::intensity(l.intensity, &format!("{what}: intensity"), true)?;
            lights.push(LightSpec { kind, ..l });
        }
        let ambient = rules::intensity(self.ambient, "ambient.intensity", true)?;
        Ok(Lighting { lights, ambient })
    }
}

impl Default for Lighting {
    fn default() -> Self {
        Lighting::DEFAULT
    }
}

// The TOML reader's part.

/// A blackbody spectrum.
#[derive(Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub(super) struct RawBlackbody {
    /// Temperature in the light's rest frame, kelvin.
    #[schemars(extend("minimum" = *rules::TEMPERATURE_K.start(),
        "maximum" = *rules::TEMPERATURE_K.end()))]
    pub(super) blackbody_k: f64,
}

/// A light's spectrum: "rayleigh-jeans" (power ∝ λ⁻⁴, its colour survives every shift),
/// "flat" (equal power per wavelength) or a blackbody.
#[derive(Deserialize, JsonSchema)]
#[serde(untagged)]
pub(super) enum RawSpectrum {
    /// "rayleigh-jeans" or "flat".
    Named(#[schemars(extend("enum" = ["rayleigh-jeans", "flat"]))] String),
    /// `{ blackbody_k = T }`.
    Blackbody(RawBlackbody),
}

/// A light: distant (a direction) or a point lamp on a world line of its own or riding an
/// object.
#[derive(Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub(super) struct RawLight {
    /// "distant" or "point".
    #[schemars(extend("default" = "distant", "enum" = ["distant", "point"]))]
    pub(super) kind: Option<Spanned<String>>,
    /// Towards the light, world frame (a distant light; required there).
    pub(super) direction: Option<V3>,
    /// Point lamp: world position at world time 0.
    #[schemars(extend("default" = [0.0, 0.0, 0.0]))]
    pub(super) position: Option<V3>,
    /// Point lamp: velocity, world frame, fraction of c.
    #[schemars(extend("default" = [0.0, 0.0, 0.0]))]
    pub(super) velocity: Option<V3>,
    /// Point lamp: a world line other than constant velocity.
    pub(super) motion: Option<Spanned<RawMotion>>,
    /// Point lamp: the name of the object it rides (a material point of that body).
    pub(super) attached_to: Option<Spanned<String>>,
    /// Point lamp riding an object: its offset from the object's origin, the object's rest
    /// frame.
    #[schemars(extend("default" = [0.0, 0.0, 0.0]))]
    pub(super) offset: Option<V3>,
    /// Spectrum in the light's rest frame.
    #[schemars(extend("default" = "rayleigh-jeans"))]
    pub(super) spectrum: Option<Spanned<RawSpectrum>>,
    /// Distant: a white surface at rest facing it has luminance Y = intensity; point: the same
    /// at distance 1 from the lamp at rest (inverse square law).
    #[schemars(extend("default" = LightSpec::DEFAULT.intensity, "minimum" = 0.0,
        "maximum" = rules::MAX_INTENSITY))]
    pub(super) intensity: Option<F>,
}

/// Ambient light: D65 daylight, isotropic in each object's rest frame.
#[derive(Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub(super) struct RawAmbient {
    /// Its intensity (without this table: 1 in a scene without lights, else 0).
    #[schemars(extend("minimum" = 0.0, "maximum" = rules::MAX_INTENSITY))]
    pub(super) intensity: F,
}

pub(super) fn parse_lighting(
    ctx: &Ctx<'_>,
    raw: &[Spanned<RawLight>],
    ambient: Option<&RawAmbient>,
    objects: &[ObjectSpec],
    c: f64,
) -> Result<Lighting, SceneError> {
    let mut lights = Vec::with_capacity(raw.len());
    for (i, spanned) in raw.iter().enumerate() {
        let l = spanned.get_ref();
        let what = LightSpec::label(i);
        let kind = parse_light_kind(ctx, spanned, &what, objects, c)?;
        let spectrum = match &l.spectrum {
            None => LightSpec::DEFAULT.spectrum,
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
                    temperature_k: ctx.at(
                        sp.span().start,
                        rules::temperature(b.blackbody_k, &format!("{what}: blackbody_k")),
                    )?,
                },
            },
        };
        let intensity = match &l.intensity {
            Some(v) => ctx.at(
                v.span().start,
                rules::intensity(*v.get_ref(), &format!("{what}: intensity"), true),
            )?,
            None => LightSpec::DEFAULT.intensity,
        };
        lights.push(LightSpec {
            kind,
            spectrum,
            intensity,
        });
    }
    let ambient = match ambient {
        Some(a) => ctx.at(
            a.intensity.span().start,
            rules::intensity(*a.intensity.get_ref(), "ambient.intensity", true),
        )?,
        None => Lighting::default_ambient(&lights),
    };
    Ok(Lighting { lights, ambient })
}

/// Where light `what` is: `kind = "distant"` (the default) with `direction`, or `kind = "point"`
/// with `position` and `velocity`, `motion`, or `attached_to` and `offset`.
fn parse_light_kind(
    ctx: &Ctx<'_>,
    spanned: &Spanned<RawLight>,
    what: &str,
    objects: &[ObjectSpec],
    c: f64,
) -> Result<LightKind, SceneError> {
    let l = spanned.get_ref();
    let at = spanned.span().start;
    let kind = l.kind.as_ref().map_or("distant", |k| k.get_ref().trim());
    let refuse = |offset: usize, message: String| {
        ctx.err::<LightKind>(SceneErrorKind::OutOfRange, offset, message)
    };
    match kind {
        "distant" => {
            let point_keys = [
                (l.position.is_some(), "position"),
                (l.velocity.is_some(), "velocity"),
                (l.motion.is_some(), "motion"),
                (l.attached_to.is_some(), "attached_to"),
                (l.offset.is_some(), "offset"),
            ];
            if let Some((_, key)) = point_keys.iter().find(|(given, _)| *given) {
                return refuse(
                    at,
                    format!("{what}: {key} is for point lamps (kind = \"point\"); a distant light takes direction"),
                );
            }
            let Some(d) = &l.direction else {
                return refuse(
                    at,
                    format!(
                        "{what}: a distant light needs direction = [x, y, z] (towards the light)"
                    ),
                );
            };
            let direction = ctx.at(
                d.span().start,
                rules::light_direction(DVec3::from_array(*d.get_ref()), what),
            )?;
            Ok(LightKind::Distant { direction })
        }
        "point" => {
            if let Some(d) = &l.direction {
                return refuse(
                    d.span().start,
                    format!("{what}: a point lamp takes position (or motion, or attached_to), not direction"),
                );
            }
            if let Some(name) = &l.attached_to {
                if l.position.is_some() || l.velocity.is_some() || l.motion.is_some() {
                    return refuse(
                        name.span().start,
                        format!("{what}: a lamp attached to an object takes offset, not position, velocity or motion"),
                    );
                }
                let Some(object) = objects.iter().position(|o| &o.name == name.get_ref()) else {
                    return refuse(
                        name.span().start,
                        format!(
                            "{what}: attached_to = {} names no object of the scene",
                            rules::quoted(name.get_ref())
                        ),
                    );
                };
                ctx.at(
                    name.span().start,
                    rules::lamp_carrier(objects.get(object), what),
                )?;
                let offset = ctx.length(&l.offset, &format!("{what}: offset"), DVec3::ZERO)?;
                return Ok(LightKind::Point(Lamp::Attached { object, offset }));
            }
            if let Some(o) = &l.offset {
                return refuse(
                    o.span().start,
                    format!("{what}: offset applies to a lamp attached to an object (attached_to)"),
                );
            }
            let position = ctx.length(&l.position, &format!("{what}: position"), DVec3::ZERO)?;
            let beta = ctx.beta(&l.velocity, &format!("{what}: velocity"))?;
            let given = Given {
                motion: l.motion.as_ref(),
                position: l.position.is_some(),
                velocity: l.velocity.is_some(),
            };
            let (motion, _, _) = parse_motion(ctx, given, what, position, beta, c)?;
            Ok(LightKind::Point(Lamp::Moving(motion)))
        }
        other => refuse(
            l.kind.as_ref().map_or(at, |k| k.span().start),
            format!("{what}: kind \"{other}\" is not one of distant, point"),
        ),
    }
}
