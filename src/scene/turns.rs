//! The turning parts of an object's table: its clock hands (`[[object.pattern]]`) and its spin
//! (`spin = { axis, period, phase_deg }`), read with file locations like the rest of the scene.

use super::reader::{raw_emission, Ctx, RawEmission, F, V3};
use super::rules;
use super::*;
use glam::DVec3;
use serde::Deserialize;
use toml::Spanned;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawPattern {
    kind: Option<Spanned<String>>,
    length: F,
    width: F,
    period: F,
    phase_deg: Option<F>,
    axis: Option<V3>,
    emission: Spanned<RawEmission>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawSpin {
    axis: V3,
    period: F,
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
