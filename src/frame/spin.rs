//! Bodies that turn or change shape: each vertex of a spinning body on its own world line — a
//! circle in the origin's rest frame, a helix in the world; for a shape-animated body, straight
//! segments between the animation's keys — found on the observer's past light cone by the helix
//! solve ([`crate::lightcone::helix_retarded_time`]), with D from the point's full velocity at
//! emission, its own proper time as its clock, and its shading with its normal as the body had
//! turned (and the animation had bent) it then.
//!
//! A shape-animated vertex's normal at time t is n + Σᵢ wᵢ(t) Δnᵢ, normalised, Δnᵢ the change of
//! the mesh's smooth normal from the base shape to target i at full weight (what glTF's NORMAL
//! targets store): exact at the keys of a single target at weight 0 or 1, an interpolation
//! between them.
//!
//! Lighting of a turning body is computed in the origin's rest frame (the lights aberrated and
//! shifted by the origin's velocity, [`crate::shading`]) with each point's turned normal; the
//! rim's own motion does not shift the light it reflects (exact for self-luminous bodies and as
//! the rim speed goes to 0; the tracer follows the same model). The emission a point sends is
//! shifted by its own D.

use super::colour::{lit_at, Seen};
use super::kernel::seen_doppler;
use super::lighting::{ShadowMask, Wanted};
use super::{ObjectPlan, Observation};
use crate::kinematics::{Beta, BodyPoint, Event, MorphWeights, SpinningBody};
use crate::lightcone::{carried_retarded_time, helix_retarded_time, SolveStatus};
use crate::shading::ColourPlan;
use glam::DVec3;
use std::sync::Arc;

/// What a spinning object needs per vertex per frame.
#[derive(Debug, Clone)]
pub(super) struct SpinPlan {
    /// The origin's world line and the rotation in its rest frame (internal units).
    pub(super) body: SpinningBody,
    /// The speed of light (scene length per scene time): clocks are stored in scene time.
    pub(super) c: f64,
    /// The rest view, whose clocks show the world time (and the body turns with it).
    pub(super) galilean: bool,
    /// Rest-frame unit normals of the vertices (before the spin turns them).
    pub(super) normals: Arc<Vec<DVec3>>,
    /// Per-vertex albedo where the mesh gives its colours, else one albedo for all.
    pub(super) albedo: Result<Arc<Vec<DVec3>>, DVec3>,
    /// The colour model at any surface point ([`ColourPlan::observed_at`]).
    pub(super) point: ColourPlan,
    /// The shape animation, if the body has one.
    pub(super) morph: Option<MorphPlan>,
}

/// A shape-animated body's targets in its rest frame.
#[derive(Debug, Clone)]
pub(super) struct MorphPlan {
    /// The weights keyed in the origin's proper time (internal units).
    pub(super) weights: MorphWeights,
    /// Rest-frame displacements, vertex-major: vertex v's are `[v * targets..(v + 1) * targets]`.
    pub(super) deltas: Arc<Vec<DVec3>>,
    /// The change of each vertex's rest-frame unit normal per target at full weight, laid out as
    /// `deltas`.
    pub(super) normal_deltas: Arc<Vec<DVec3>>,
}

impl MorphPlan {
    fn of<'a>(&self, all: &'a [DVec3], v: usize) -> &'a [DVec3] {
        let n = self.weights.targets();
        &all[v * n..(v + 1) * n]
    }
}

impl SpinPlan {
    /// Body point `v` (a vertex of the mesh) or, for points subdivision added (`None`; only on
    /// bodies without a shape animation), the point at rest offset `r`.
    pub(super) fn point(&self, v: Option<usize>, r: DVec3) -> BodyPoint<'_> {
        match (&self.morph, v) {
            (Some(m), Some(v)) => {
                BodyPoint::morphing(&self.body.spin, r, &m.weights, m.of(&m.deltas, v))
            }
            (Some(_), None) => unreachable!("no subdivision on a shape-animated body"),
            (None, _) => BodyPoint::rigid(&self.body.spin, r),
        }
    }

    /// The albedo of vertex `v`.
    pub(super) fn albedo(&self, v: usize) -> DVec3 {
        match &self.albedo {
            Ok(per_vertex) => per_vertex[v],
            Err(uniform) => *uniform,
        }
    }
}

/// The apparent data of body point `point` of a spinning object (internal units): (position in
/// the observer frame, D, the point's own clock at emission, light time), and whether the solve
/// converged. The rest view shows the body turned as at the world time of the observation.
pub(super) fn apparent_spinning(
    spin: &SpinPlan,
    observer: &Observation,
    point: &BodyPoint<'_>,
) -> ((DVec3, f64, f64, f64), bool) {
    let body = &spin.body;
    let e_o = observer.event;
    if observer.galilean {
        // The body where its origin is at world time t (on its hyperbola when accelerated),
        // turned as at t.
        let t = e_o.t;
        let path = match body.acceleration {
            Some((a, alpha)) if t > 0.0 => a * ((1.0 / alpha).hypot(t) - 1.0 / alpha),
            _ => body.beta.vector() * t,
        };
        let x = body.origin + path + point.position(t) - e_o.x;
        return ((x, 1.0, t, 0.0), true);
    }
    let solution = if body.acceleration.is_some() {
        carried_retarded_time(body, point, e_o)
    } else {
        helix_retarded_time(point, body.to_rest(e_o))
    };
    let s = body.state_at_rest_time(point, solution.t);
    let d = s.event.x - e_o.x;
    let seen = observer.boost.apply(Event::new(s.event.t - e_o.t, d)).x;
    let Ok(b) = Beta::new(s.velocity) else {
        return ((seen, 0.0, s.clock, seen.length()), false);
    };
    let doppler = seen_doppler(d, b, b.lorentz_factor(), observer);
    let ok = solution.status == SolveStatus::Converged;
    ((seen, doppler, s.clock, seen.length()), ok)
}

/// The colour of body point `v` (`None` for a point subdivision added) at rest offset `r` of a
/// spinning object, with rest-frame unit normal `normal` and `albedo`, whose own clock read
/// `clock` (scene time) at emission, seen with Doppler factor `d`: the colour model with the
/// normal turned as the body was at emission, and its clock patterns; and its shadow mask.
pub(super) fn spin_colour(
    obj: &ObjectPlan,
    spin: &SpinPlan,
    (normal, albedo): (DVec3, DVec3),
    (v, r): (Option<usize>, DVec3),
    (clock, d): (f64, f64),
    (at, wanted): (Option<Seen<'_>>, Wanted),
) -> (DVec3, ShadowMask) {
    let (turned, turn) = emission_normal(spin, v, r, normal, clock);
    let (mut seen, mask) = match (&obj.lit, lit_at(&at)) {
        (Some(lit), Some((field, e))) => lit.colour(
            obj,
            field,
            (r, turned, albedo),
            (e, turn, r, None),
            (d, wanted),
        ),
        _ => (spin.point.observed_at(turned, albedo, d), 0),
    };
    if obj.has_patterns() && wanted == Wanted::Colour {
        seen += obj.pattern_colour(r, clock, d);
    }
    (seen, mask)
}

/// The normal `normal` of body point `v` at rest offset `r` when it emitted, from its own clock
/// reading `clock` (scene time) then ([`BodyPoint::rest_time`]; in the rest view every clock
/// shows the world time): bent by the shape animation, turned with the body; and that turn.
fn emission_normal(
    spin: &SpinPlan,
    v: Option<usize>,
    r: DVec3,
    normal: DVec3,
    clock: f64,
) -> (DVec3, glam::DMat3) {
    let point = spin.point(v, r);
    let t_rest = if spin.galilean {
        clock * spin.c
    } else {
        spin.body.rest_time(&point, clock * spin.c)
    };
    let bent = match (&spin.morph, v) {
        (Some(m), Some(v)) => (normal + m.weights.offset(m.of(&m.normal_deltas, v), t_rest))
            .try_normalize()
            .unwrap_or(normal),
        _ => normal,
    };
    let turn = spin.body.spin.rotation(t_rest);
    (turn * bent, turn)
}

/// The rest-frame unit `normals` of the vertices at rest offsets `rest`, turned and bent as the
/// body was when each emitted (their clocks `clock`, scene time).
pub(super) fn turned_normals(
    spin: &SpinPlan,
    rest: &[DVec3],
    normals: &[DVec3],
    clock: &[f64],
) -> Vec<DVec3> {
    rest.iter()
        .zip(normals)
        .zip(clock)
        .enumerate()
        .map(|(v, ((r, n), c))| emission_normal(spin, Some(v), *r, *n, *c).0)
        .collect()
}
