//! The turning parts of an object's table: its clock hands (`[[object.pattern]]`) and its spin
//! (`spin = { axis, period, phase_deg }`), read with file locations like the rest of the scene.

use super::reader::{raw_emission, Ctx, RawEmission, F, V3};
use super::rules;
use super::schema::Spanned;
use super::*;
use glam::DVec3;
use schemars::JsonSchema;
use serde::Deserialize;

/// A clock hand: a bar on the surface turning about an axis through the object's origin in the
/// object's proper time, glowing as a blackbody.
#[derive(Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub(super) struct RawPattern {
    /// "hand" (the only kind).
    #[schemars(extend("default" = "hand", "enum" = ["hand"]))]
    kind: Option<Spanned<String>>,
    /// Length of the hand from the axis, scene lengths (rest frame).
    #[schemars(extend("exclusiveMinimum" = 0.0))]
    length: F,
    /// Width of the hand, scene lengths (rest frame).
    #[schemars(extend("exclusiveMinimum" = 0.0))]
    width: F,
    /// One turn in this much proper time (negative: the other way).
    period: F,
    /// Angle at proper time 0, degrees.
    #[schemars(extend("default" = 0.0))]
    phase_deg: Option<F>,
    /// The axis it turns about, rest frame.
    #[schemars(extend("default" = PatternSpec::DEFAULT_AXIS.to_array()))]
    axis: Option<V3>,
    /// How the hand glows (a blackbody).
    emission: Spanned<RawEmission>,
}

/// A rigid spin about an axis through the object's origin, in the object's proper time.
#[derive(Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub(super) struct RawSpin {
    /// The spin axis, world axes at world time 0.
    axis: V3,
    /// One turn in this much proper time (negative: the other way).
    period: F,
    /// Angle at proper time 0, degrees.
    #[schemars(extend("default" = 0.0))]
    phase_deg: Option<F>,
}

/// A turn's period, phase (degrees, default 0) and axis (default `axis`), checked, as
/// (period, phase in radians, unit axis); `what` is the table, "OWNER: pattern" or "OWNER: spin".
fn parse_turn(
    ctx: &Ctx<'_>,
    at: usize,
    (period, phase_deg, axis): (&F, Option<&F>, Option<&V3>),
    default_axis: DVec3,
    what: &str,
) -> Result<(f64, f64, DVec3), SceneError> {
    let period = ctx.at(
        period.span().start,
        rules::turn_period(*period.get_ref(), &format!("{what}.period")),
    )?;
    let phase_deg = phase_deg.map_or(0.0, |x| *x.get_ref());
    let phase_deg = ctx.at(
        at,
        rules::turn_phase(phase_deg, &format!("{what}.phase_deg")),
    )?;
    let axis = match axis {
        Some(v) => ctx.vec3(v, &format!("{what}.axis"))?,
        None => default_axis,
    };
    let axis = ctx.at(at, rules::turn_axis(axis, &format!("{what}.axis")))?;
    Ok((period, phase_deg.to_radians(), axis))
}

pub(super) fn parse_pattern(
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
    let size = |v: &F, what: String| {
        let x = ctx.positive(v, &what)?;
        ctx.at(v.span().start, rules::at_most(x, rules::MAX_LENGTH, &what))
    };
    let length = size(&p.length, format!("{owner}: pattern.length"))?;
    let width = size(&p.width, format!("{owner}: pattern.width"))?;
    let (period, phase, axis) = parse_turn(
        ctx,
        at,
        (&p.period, p.phase_deg.as_ref(), p.axis.as_ref()),
        PatternSpec::DEFAULT_AXIS,
        &format!("{owner}: pattern"),
    )?;
    let emission = ctx.at(
        p.emission.span().start,
        raw_emission(p.emission.get_ref(), &format!("{owner}: pattern.emission")),
    )?;
    Ok(PatternSpec {
        length,
        width,
        period,
        phase,
        axis,
        emission,
    })
}

/// `spin = { axis, period, phase_deg }`.
pub(super) fn parse_spin(
    ctx: &Ctx<'_>,
    s: &Spanned<RawSpin>,
    owner: &str,
) -> Result<SpinSpec, SceneError> {
    let raw = s.get_ref();
    let (period, phase, axis) = parse_turn(
        ctx,
        s.span().start,
        (&raw.period, raw.phase_deg.as_ref(), Some(&raw.axis)),
        DVec3::Y,
        &format!("{owner}: spin"),
    )?;
    Ok(SpinSpec {
        axis,
        period,
        phase,
    })
}
