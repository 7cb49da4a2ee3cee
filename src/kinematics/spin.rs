//! Spin: a body turning rigidly about an axis through its origin, in the origin's rest frame.
//!
//! In the rest frame S′ of an inertial origin (clocks synchronised there, the origin's proper
//! time τ = t′, reading 0 at world time 0), the point of the body at rest offset x₀ (after scale
//! and rotation) is at
//!
//! ```text
//! x′(t′) = R(â, ω t′ + φ) x₀,      ω = 2π / P,
//! ```
//!
//! R(â, θ) the right-handed rotation by θ about the unit axis â, P the period in the origin's
//! proper time (negative: the other way) and φ the phase. This is stationary rigid rotation — a
//! body that has always turned, not one spun up (spinning up a Born-rigid body is impossible,
//! Ehrenfest 1909) — and it is exact for any ω with every point slower than light:
//! |v′| = |ω| ρ < c, ρ the distance from the axis. Each point moves on a circle at constant speed,
//! so its own clock runs at 1/γ′ = √(1 − ω²ρ²) of the origin's: a point's proper time at S′ time
//! t′ is t′ √(1 − ω²ρ²) (every clock reading 0 at t′ = 0).
//!
//! In the world frame the point's world line is a helix (a cycloid-like curve for a rolling
//! wheel): the boost of (t′, x′(t′)) with the origin's velocity.
//!
//! Keyed orientations ([`RotationKeys`]: rotations R_k at origin proper times τ_k) are
//! interpolated by slerp, the shorter arc from each key to the next: between τ_k and τ_k+1 the
//! body turns about one fixed axis â_k at the constant rate ω_k = θ_k/(τ_k+1 − τ_k), θ_k the angle
//! of R_k+1 R_k⁻¹ (Shoemake, "Animating rotation with quaternion curves", SIGGRAPH 1985); before
//! the first key and after the last it holds still. So each point moves on arcs of circles at
//! constant speeds ω_k ρ_k, and its proper time is the sum of Δτ √(1 − ω_k²ρ_k²) over the
//! intervals it has passed ([`Turn::proper_time`]).
//!
//! # Carried frames
//!
//! A body accelerating Born-rigidly from rest with proper acceleration α along â (from world time
//! 0, [`super::Hyperbolic`]) turns in its comoving frames: the instantaneous rest frames of its
//! origin, which for rectilinear acceleration follow each other by boosts along â alone — a
//! Fermi–Walker transported frame, with no Thomas precession. In the Rindler chart of those
//! frames (Rindler, *Relativity: Special, General and Cosmological*, 2nd ed., §12.4) the point
//! at comoving position ξ at origin proper time τ ≥ 0 is the world event
//!
//! ```text
//! t = L sinh ατ,   x = X₀ + ξ⊥ + â (L cosh ατ − 1/α),   L = 1/α + â·ξ,
//! ```
//!
//! and before the start (τ < 0) at rest at X₀ + ξ. A turning point has ξ(τ) = R(τ) x₀; the
//! metric ds² = (1 + α â·ξ)² dτ² − |dξ|² gives its clock ∫ √((1 + α â·ξ)² − |ξ̇|²) dτ
//! ([`SpinningBody::clock`], by Gauss–Legendre quadrature: a closed form only when â·ξ is
//! constant, an axis along â) and its speed limit |ξ̇| < 1 + α â·ξ, the comoving light speed at
//! its height, which the scene checks at the lowest height the turn reaches. A body that starts
//! with a velocity is not carried (its points start accelerating together in the world frame,
//! not Born-rigidly), nor is a keyframed one (its frame would need the Thomas precession of a
//! curved path).

use super::morph::MorphWeights;
use super::worldline::GAUSS;
use super::{Beta, Boost, Event};
use glam::{DMat3, DQuat, DVec3};

/// Stationary rigid rotation about an axis through the body's origin (module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Spin {
    /// Unit axis, in the origin's rest-frame axes.
    pub axis: DVec3,
    /// Angular velocity ω = 2π/P, radians per unit of the origin's proper time (internal
    /// units); negative turns the other way.
    pub omega: f64,
    /// Angle at proper time 0, radians.
    pub phase: f64,
}

impl Spin {
    /// The turning angle at origin proper time `t` (internal units): ω t + φ.
    #[inline]
    pub fn angle(&self, t: f64) -> f64 {
        self.omega * t + self.phase
    }

    /// R(â, ω t + φ): the body's orientation at origin proper time `t`.
    #[inline]
    pub fn rotation(&self, t: f64) -> DMat3 {
        DMat3::from_axis_angle(self.axis, self.angle(t))
    }

    /// Where the point at rest offset `r` is at origin proper time `t`, in the origin's rest
    /// frame.
    #[inline]
    pub fn position(&self, r: DVec3, t: f64) -> DVec3 {
        self.rotation(t) * r
    }

    /// The velocity ω â × x of the body point at rest-frame position `x`.
    #[inline]
    pub fn velocity(&self, x: DVec3) -> DVec3 {
        (self.axis * self.omega).cross(x)
    }

    /// The speed |ω| ρ of the point at rest offset `r` (ρ its distance from the axis),
    /// a fraction of c.
    #[inline]
    pub fn speed(&self, r: DVec3) -> f64 {
        self.omega.abs() * (r - self.axis * r.dot(self.axis)).length()
    }

    /// The rest offset of the body point that is at rest-frame position `x` at origin proper
    /// time `t`: R(â, −(ω t + φ)) x.
    #[inline]
    pub fn body_offset(&self, x: DVec3, t: f64) -> DVec3 {
        DMat3::from_axis_angle(self.axis, -self.angle(t)) * x
    }
}

/// Orientations keyed in the origin's proper time, interpolated by slerp (module docs).
#[derive(Debug, Clone, PartialEq)]
pub struct RotationKeys {
    /// Key times (origin proper time, internal units), strictly increasing.
    times: Vec<f64>,
    /// The orientation at each key.
    orientations: Vec<DQuat>,
    /// Per interval: the unit axis, the rate ω (radians per unit time) and the angle θ.
    turns: Vec<(DVec3, f64)>,
}

/// Why [`RotationKeys::new`] refused its keys.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum RotationKeysError {
    /// No key.
    #[error("at least one key is needed")]
    Empty,
    /// Times not finite or not strictly increasing.
    #[error("key {0}: times must be finite and strictly increasing")]
    Times(usize),
    /// An axis that is zero or not finite, or an angle that is not finite.
    #[error("key {0}: the axis must be a finite non-zero vector and the angle finite")]
    Rotation(usize),
}

impl RotationKeys {
    /// Keys (origin proper time in internal units, unit-or-not axis, angle in radians).
    ///
    /// # Errors
    /// [`RotationKeysError`] for no key, times not strictly increasing, a zero axis.
    pub fn new(keys: &[(f64, DVec3, f64)]) -> Result<RotationKeys, RotationKeysError> {
        if keys.is_empty() {
            return Err(RotationKeysError::Empty);
        }
        let mut times = Vec::with_capacity(keys.len());
        let mut orientations = Vec::with_capacity(keys.len());
        for (i, &(t, axis, angle)) in keys.iter().enumerate() {
            if !t.is_finite() || times.last().is_some_and(|&prev| t <= prev) {
                return Err(RotationKeysError::Times(i));
            }
            let Some(axis) = axis.try_normalize().filter(|_| angle.is_finite()) else {
                return Err(RotationKeysError::Rotation(i));
            };
            times.push(t);
            orientations.push(DQuat::from_axis_angle(axis, angle));
        }
        let turns = orientations
            .windows(2)
            .zip(times.windows(2))
            .map(|(q, t)| {
                // The shorter arc: q and −q are the same orientation.
                let mut rel = q[1] * q[0].inverse();
                if rel.w < 0.0 {
                    rel = -rel;
                }
                let (axis, angle) = rel.to_axis_angle();
                (axis, angle / (t[1] - t[0]))
            })
            .collect();
        Ok(RotationKeys {
            times,
            orientations,
            turns,
        })
    }

    /// The key times (internal units).
    pub fn times(&self) -> &[f64] {
        &self.times
    }

    fn interval(&self, t: f64) -> Result<(usize, f64), usize> {
        key_interval(&self.times, t)
    }

    /// The orientation at time `t`.
    pub fn rotation(&self, t: f64) -> DMat3 {
        match self.interval(t) {
            Err(k) => DMat3::from_quat(self.orientations[k]),
            Ok((k, dt)) => {
                let (axis, rate) = self.turns[k];
                DMat3::from_axis_angle(axis, rate * dt) * DMat3::from_quat(self.orientations[k])
            }
        }
    }

    /// The angular velocity ω â at time `t` (zero outside the keys).
    pub fn angular_velocity(&self, t: f64) -> DVec3 {
        match self.interval(t) {
            Err(_) => DVec3::ZERO,
            Ok((k, _)) => self.turns[k].0 * self.turns[k].1,
        }
    }

    /// Per interval (from, to, the speed of the point at rest offset `r` then).
    pub fn speeds(&self, r: DVec3) -> impl Iterator<Item = (f64, f64, f64)> + '_ {
        (0..self.turns.len())
            .map(move |k| (self.times[k], self.times[k + 1], self.interval_speed(r, k)))
    }

    /// The speed of the point at rest offset `r` between key `k` and key `k + 1`.
    fn interval_speed(&self, r: DVec3, k: usize) -> f64 {
        let (axis, rate) = self.turns[k];
        let x = DMat3::from_quat(self.orientations[k]) * r;
        rate.abs() * (x - axis * x.dot(axis)).length()
    }

    /// The proper time of the point at rest offset `r` at origin time `t`, reading 0 at time 0
    /// like every clock of the body: ∫₀ᵗ √(1 − v²), a sum of Δτ √(1 − v_k²) over the intervals.
    pub fn proper_time(&self, r: DVec3, t: f64) -> f64 {
        piecewise_proper_time(&self.times, |k| self.interval_speed(r, k), t)
    }

    /// The origin time at which the point at rest offset `r` reads proper time `tau`
    /// (the inverse of [`RotationKeys::proper_time`]).
    pub fn rest_time(&self, r: DVec3, tau: f64) -> f64 {
        piecewise_rest_time(&self.times, |k| self.interval_speed(r, k), tau)
    }

    /// The largest turning rate |ω| of any interval.
    pub fn max_rate(&self) -> f64 {
        self.turns.iter().map(|t| t.1.abs()).fold(0.0, f64::max)
    }
}

/// The interval of the key `times` holding time `t`: its index and the time into it, or the key
/// it is held at before the first key (`Err(0)`) or after the last (`Err(last)`).
pub(super) fn key_interval(times: &[f64], t: f64) -> Result<(usize, f64), usize> {
    let n = times.len();
    if t <= times[0] {
        return Err(0);
    }
    if t >= times[n - 1] {
        return Err(n - 1);
    }
    let k = times.partition_point(|&x| x <= t) - 1;
    Ok((k, t - times[k]))
}

/// √(1 − v²) without cancellation near v = 1.
fn slow(v: f64) -> f64 {
    ((1.0 - v) * (1.0 + v)).sqrt()
}

/// F(t) of a point at rest outside the keys `times` and moving at `speed(k)` between key k and
/// k + 1: t up to the first key, then the first key's time plus the proper time since.
fn clock_from_first(times: &[f64], speed: impl Fn(usize) -> f64, t: f64) -> f64 {
    let first = times[0];
    if t <= first {
        return t;
    }
    let mut tau = first;
    for k in 0..times.len() - 1 {
        let v = speed(k);
        let (from, to) = (times[k], times[k + 1]);
        if t <= to {
            return tau + (t - from) * slow(v);
        }
        tau += (to - from) * slow(v);
    }
    tau + (t - times[times.len() - 1])
}

/// The proper time at origin time `t` of a point moving at `speed(k)` between key k and k + 1
/// of `times` and at rest outside them, its clock reading 0 at time 0: ∫₀ᵗ √(1 − v²).
pub(super) fn piecewise_proper_time(times: &[f64], speed: impl Fn(usize) -> f64, t: f64) -> f64 {
    clock_from_first(times, &speed, t) - clock_from_first(times, &speed, 0.0)
}

/// The origin time at which that point reads proper time `tau` (the inverse of
/// [`piecewise_proper_time`]).
pub(super) fn piecewise_rest_time(times: &[f64], speed: impl Fn(usize) -> f64, tau: f64) -> f64 {
    let target = tau + clock_from_first(times, &speed, 0.0);
    let first = times[0];
    if target <= first {
        return target;
    }
    let mut at = first;
    for k in 0..times.len() - 1 {
        let v = speed(k);
        let (from, to) = (times[k], times[k + 1]);
        let span = (to - from) * slow(v);
        if target <= at + span {
            return from + (target - at) / slow(v);
        }
        at += span;
    }
    times[times.len() - 1] + (target - at)
}

/// How a body turns about its origin in the origin's rest frame: steadily or by keys.
#[derive(Debug, Clone, PartialEq)]
pub enum Turn {
    /// No turn: the body keeps its orientation (a shape-animated body that does not turn).
    Still,
    /// Stationary rigid rotation.
    Steady(Spin),
    /// Keyed orientations, slerped.
    Keyed(RotationKeys),
}

impl Turn {
    /// The body's orientation at origin proper time `t`.
    #[inline]
    pub fn rotation(&self, t: f64) -> DMat3 {
        match self {
            Turn::Still => DMat3::IDENTITY,
            Turn::Steady(s) => s.rotation(t),
            Turn::Keyed(k) => k.rotation(t),
        }
    }

    /// Where the point at rest offset `r` is at origin proper time `t`.
    #[inline]
    pub fn position(&self, r: DVec3, t: f64) -> DVec3 {
        self.rotation(t) * r
    }

    /// The velocity of the body point at rest-frame position `x` at time `t`.
    #[inline]
    pub fn velocity(&self, x: DVec3, t: f64) -> DVec3 {
        match self {
            Turn::Still => DVec3::ZERO,
            Turn::Steady(s) => s.velocity(x),
            Turn::Keyed(k) => k.angular_velocity(t).cross(x),
        }
    }

    /// The rest offset of the body point at rest-frame position `x` at time `t`.
    #[inline]
    pub fn body_offset(&self, x: DVec3, t: f64) -> DVec3 {
        match self {
            Turn::Still => x,
            Turn::Steady(s) => s.body_offset(x, t),
            Turn::Keyed(k) => k.rotation(t).transpose() * x,
        }
    }

    /// The proper time of the point at rest offset `r` at origin time `t`.
    pub fn proper_time(&self, r: DVec3, t: f64) -> f64 {
        match self {
            Turn::Still => t,
            Turn::Steady(s) => {
                let v = s.speed(r);
                t * ((1.0 - v) * (1.0 + v)).sqrt()
            }
            Turn::Keyed(k) => k.proper_time(r, t),
        }
    }

    /// The origin time at which the point at rest offset `r` reads proper time `tau`.
    pub fn rest_time(&self, r: DVec3, tau: f64) -> f64 {
        match self {
            Turn::Still => tau,
            Turn::Steady(s) => {
                let v = s.speed(r);
                tau / ((1.0 - v) * (1.0 + v)).sqrt()
            }
            Turn::Keyed(k) => k.rest_time(r, tau),
        }
    }

    /// The largest turning rate |ω|.
    pub fn max_rate(&self) -> f64 {
        match self {
            Turn::Still => 0.0,
            Turn::Steady(s) => s.omega.abs(),
            Turn::Keyed(k) => k.max_rate(),
        }
    }

    /// The fastest the point at rest offset `r` ever moves, and when: (speed, from, to).
    pub fn fastest(&self, r: DVec3) -> (f64, f64, f64) {
        match self {
            Turn::Still => (0.0, f64::NEG_INFINITY, f64::INFINITY),
            Turn::Steady(s) => (s.speed(r), f64::NEG_INFINITY, f64::INFINITY),
            Turn::Keyed(k) => {
                k.speeds(r).fold(
                    (0.0, 0.0, 0.0),
                    |a, b| if b.2 > a.0 { (b.2, b.0, b.1) } else { a },
                )
            }
        }
    }
}

/// The world-frame state of one body point of a spinning body on an inertial origin.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpinState {
    /// The world event.
    pub event: Event,
    /// The point's world-frame velocity (β = v/c), composed from the origin's and the spin's
    /// by the boost (not added).
    pub velocity: DVec3,
    /// The point's own proper time there (internal units).
    pub clock: f64,
}

/// A spinning body: the origin at `origin` at world time 0 with velocity `beta`, turning with
/// `spin` in its rest frame — an inertial one, or, with `acceleration`, the comoving frames of a
/// body accelerating Born-rigidly from rest at world time 0 (module docs, "Carried frames").
#[derive(Debug, Clone, PartialEq)]
pub struct SpinningBody {
    /// Where the origin is at world time 0 (internal units).
    pub origin: DVec3,
    /// The origin's velocity (zero for an accelerated body: it starts from rest).
    pub beta: Beta,
    /// The rotation in the origin's rest frame.
    pub spin: Turn,
    /// Uniform proper acceleration of the origin from world time 0: (unit direction â, α).
    pub acceleration: Option<(DVec3, f64)>,
}

impl SpinningBody {
    /// The boost from the world frame into the origin's rest frame.
    pub fn boost(&self) -> Boost {
        Boost::new(self.beta)
    }

    /// A world event in the origin's rest frame (relative to the origin; time is the origin's
    /// proper time).
    pub fn to_rest(&self, e: Event) -> Event {
        self.boost().apply(Event::new(e.t, e.x - self.origin))
    }

    /// The world state of body point `point` at origin proper time `t_rest`.
    pub fn state_at_rest_time(&self, point: &BodyPoint<'_>, t_rest: f64) -> SpinState {
        let (x, v) = point.position_velocity(t_rest);
        let (e, u) = self.carried(t_rest, x, v);
        SpinState {
            event: e,
            velocity: u.x / u.t,
            clock: self.clock(point, t_rest),
        }
    }

    /// The world event of the comoving point at `x` at origin proper time `tau`, and the world
    /// line's tangent there for a point moving at `v` in the comoving frame (its time component
    /// the rate of world time per origin proper time).
    pub fn carried(&self, tau: f64, x: DVec3, v: DVec3) -> (Event, Event) {
        match self.acceleration {
            None => {
                let back = self.boost().inverse();
                let e = back.apply(Event::new(tau, x));
                // The 4-velocity γ′(1, v) boosted back: its direction is all that matters.
                let u = back.apply(Event::new(1.0, v));
                (Event::new(e.t, e.x + self.origin), u)
            }
            Some(_) if tau < 0.0 => (Event::new(tau, x + self.origin), Event::new(1.0, v)),
            Some((a, alpha)) => {
                let along = x.dot(a);
                let height = 1.0 / alpha + along;
                let rate = v.dot(a);
                let (sh, ch) = ((alpha * tau).sinh(), (alpha * tau).cosh());
                let e = Event::new(
                    height * sh,
                    self.origin + (x - a * along) + a * (height * ch - 1.0 / alpha),
                );
                let u = Event::new(
                    rate * sh + alpha * height * ch,
                    (v - a * rate) + a * (rate * ch + alpha * height * sh),
                );
                (e, u)
            }
        }
    }

    /// A world event in the comoving coordinates (origin proper time, position relative to the
    /// origin), or `None` outside the accelerated body's Rindler wedge.
    pub fn comoving(&self, e: Event) -> Option<Event> {
        let Some((a, alpha)) = self.acceleration else {
            return Some(self.to_rest(e));
        };
        let d = e.x - self.origin;
        if e.t < 0.0 {
            return Some(Event::new(e.t, d));
        }
        let along = d.dot(a);
        let u = along + 1.0 / alpha;
        if u <= e.t {
            return None;
        }
        let height = ((u - e.t) * (u + e.t)).sqrt();
        let tau = (e.t / u).atanh() / alpha;
        Some(Event::new(
            tau,
            (d - a * along) + a * (height - 1.0 / alpha),
        ))
    }

    /// The proper time of body point `point` at origin proper time `tau` (reading 0 at 0):
    /// ∫₀^τ √(h(τ′)² − |v(τ′)|²) dτ′, h = 1 + α â·x the comoving clock rate at the point's height
    /// (1 in an inertial frame and before an accelerated body starts).
    pub fn clock(&self, point: &BodyPoint<'_>, tau: f64) -> f64 {
        let Some((a, alpha)) = self.acceleration.filter(|_| tau > 0.0) else {
            return point.proper_time(tau);
        };
        let rate = |t: f64| {
            let (x, v) = point.position_velocity(t);
            let h = 1.0 + alpha * x.dot(a);
            ((h - v.length()) * (h + v.length())).max(0.0).sqrt()
        };
        // Panels of at most π/16 of turn, eight Gauss–Legendre nodes each (the integrand is
        // smooth between keys; a keyed turn's kinks fall on panel ends only approximately).
        let turn = self.spin.max_rate() * tau;
        let panels = ((turn / (std::f64::consts::PI / 16.0)).ceil() as usize).clamp(1, 65_536);
        let h = tau / panels as f64;
        (0..panels)
            .map(|k| {
                let mid = (k as f64 + 0.5) * h;
                GAUSS
                    .iter()
                    .map(|(x, w)| w * rate(mid + 0.5 * h * x))
                    .sum::<f64>()
                    * 0.5
                    * h
            })
            .sum()
    }

    /// The origin proper time at which body point `point` reads proper time `clock` (the
    /// inverse of [`SpinningBody::clock`]; Newton on the clock, whose slope is its rate).
    pub fn rest_time(&self, point: &BodyPoint<'_>, clock: f64) -> f64 {
        let Some((a, alpha)) = self.acceleration.filter(|_| clock > 0.0) else {
            return point.rest_time(clock);
        };
        let mut tau = clock;
        for _ in 0..50 {
            let (x, v) = point.position_velocity(tau);
            let h = 1.0 + alpha * x.dot(a);
            let slope = ((h - v.length()) * (h + v.length())).max(1e-300).sqrt();
            let next = (tau - (self.clock(point, tau) - clock) / slope).max(0.0);
            let done = (next - tau).abs() <= 1e-14 * tau.abs().max(1.0);
            tau = next;
            if done {
                break;
            }
        }
        tau
    }
}

/// One point of a body that turns or changes shape, in its origin's rest frame: the point at
/// rest offset `r`, displaced by its shape animation (if any, [`super::morph`]) and turned with
/// the body: x′(t′) = R(t′) (r + Σᵢ wᵢ(t′) δᵢ).
#[derive(Debug, Clone, Copy)]
pub struct BodyPoint<'a> {
    turn: &'a Turn,
    r: DVec3,
    morph: Option<(&'a MorphWeights, &'a [DVec3])>,
}

impl<'a> BodyPoint<'a> {
    /// The point at rest offset `r` of a rigid body turning with `turn`.
    pub fn rigid(turn: &'a Turn, r: DVec3) -> BodyPoint<'a> {
        BodyPoint {
            turn,
            r,
            morph: None,
        }
    }

    /// The point at rest offset `r` with target displacements `deltas` animated by `weights`.
    /// Its clock is exact for a body that does not turn ([`Turn::Still`]); the scene refuses
    /// a turn and a shape animation on one body.
    pub fn morphing(
        turn: &'a Turn,
        r: DVec3,
        weights: &'a MorphWeights,
        deltas: &'a [DVec3],
    ) -> BodyPoint<'a> {
        BodyPoint {
            turn,
            r,
            morph: Some((weights, deltas)),
        }
    }

    /// The point's rest offset before its shape animation.
    pub fn rest_offset(&self) -> DVec3 {
        self.r
    }

    /// The point before the turn: r + Σᵢ wᵢ(t) δᵢ.
    #[inline]
    pub fn unturned(&self, t: f64) -> DVec3 {
        match self.morph {
            None => self.r,
            Some((w, d)) => self.r + w.offset(d, t),
        }
    }

    /// Where the point is at origin proper time `t`, in the origin's rest frame.
    #[inline]
    pub fn position(&self, t: f64) -> DVec3 {
        self.turn.rotation(t) * self.unturned(t)
    }

    /// Its velocity there: ω × x + R u, u the shape animation's.
    #[inline]
    pub fn velocity(&self, t: f64) -> DVec3 {
        self.position_velocity(t).1
    }

    /// Where the point is at origin proper time `t` and its velocity there, the rotation
    /// evaluated once.
    #[inline]
    pub fn position_velocity(&self, t: f64) -> (DVec3, DVec3) {
        let rotation = self.turn.rotation(t);
        let x = rotation * self.unturned(t);
        let turning = self.turn.velocity(x, t);
        match self.morph {
            None => (x, turning),
            Some((w, d)) => (x, turning + rotation * w.velocity(d, t)),
        }
    }

    /// The point's own proper time at origin time `t` (reading 0 at time 0).
    pub fn proper_time(&self, t: f64) -> f64 {
        match self.morph {
            None => self.turn.proper_time(self.r, t),
            Some((w, d)) => {
                piecewise_proper_time(w.times(), |k| w.interval_velocity(d, k).length(), t)
            }
        }
    }

    /// The origin time at which the point reads proper time `tau`.
    pub fn rest_time(&self, tau: f64) -> f64 {
        match self.morph {
            None => self.turn.rest_time(self.r, tau),
            Some((w, d)) => {
                piecewise_rest_time(w.times(), |k| w.interval_velocity(d, k).length(), tau)
            }
        }
    }

    /// The radius of a sphere about the origin that the point never leaves.
    pub fn reach(&self) -> f64 {
        match self.morph {
            None => self.r.length(),
            Some((w, d)) => self.r.length() + w.reach(d),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_rolling_wheel_s_contact_point_is_at_rest_in_the_world() {
        // Hub at 0.8c along x, radius 1.5, turning clockwise about z at ω = −v/R: the bottom of
        // the rim moves at −v in the hub's frame, which composes with +v to 0.
        let (v, radius) = (0.8, 1.5);
        let body = SpinningBody {
            origin: DVec3::new(0.0, 0.0, -10.0),
            beta: Beta::new(DVec3::new(v, 0.0, 0.0)).unwrap(),
            spin: Turn::Steady(Spin {
                axis: DVec3::Z,
                omega: -v / radius,
                phase: 0.0,
            }),
            acceleration: None,
        };
        // Body point (R, 0, 0) is at the bottom (0, −R, 0) when ω t + φ = −π/2.
        let t = std::f64::consts::FRAC_PI_2 * radius / v;
        let rim = BodyPoint::rigid(&body.spin, DVec3::new(radius, 0.0, 0.0));
        let s = body.state_at_rest_time(&rim, t);
        assert!(s.velocity.length() < 1e-15, "{:?}", s.velocity);
        // The top moves at (v + v)/(1 + v²) (relativistic velocity addition), along x.
        let top = body.state_at_rest_time(&rim, -t);
        let expected = 2.0 * v / (1.0 + v * v);
        assert!((top.velocity - DVec3::new(expected, 0.0, 0.0)).length() < 1e-14);
        // Its clock runs at √(1 − v²) of the hub's.
        assert!((top.clock - (-t) * (1.0 - v * v).sqrt()).abs() < 1e-12);
    }

    #[test]
    fn body_offset_undoes_the_turn() {
        let spin = Spin {
            axis: DVec3::new(0.3, 1.0, -0.2).normalize(),
            omega: 0.7,
            phase: 0.4,
        };
        let r = DVec3::new(0.5, -1.2, 2.0);
        for t in [-3.0, 0.0, 1.7, 40.0] {
            let back = spin.body_offset(spin.position(r, t), t);
            assert!((back - r).length() < 1e-12, "{t}: {back:?}");
            // The velocity is perpendicular to the axis and to the offset from it.
            let x = spin.position(r, t);
            assert!(spin.velocity(x).dot(spin.axis).abs() < 1e-12);
            assert!((spin.velocity(x).length() - spin.speed(r)).abs() < 1e-12);
        }
    }

    #[test]
    fn keys_slerp_about_the_axis_that_takes_one_key_to_the_next() {
        // R0 = 90° about y, R1 = 60° about x after it (world axes): halfway, 30° about x after
        // R0; the clock of a point is ∫ √(1 − v²), integrated here numerically.
        let r0 = DQuat::from_rotation_y(std::f64::consts::FRAC_PI_2);
        let r1 = DQuat::from_rotation_x(std::f64::consts::FRAC_PI_3) * r0;
        let (a1, ang1) = r1.to_axis_angle();
        let keys = RotationKeys::new(&[
            (2.0, DVec3::Y, std::f64::consts::FRAC_PI_2),
            (6.0, a1, ang1),
        ])
        .unwrap();
        let p = DVec3::new(0.3, -0.8, 1.1);
        let mid = DMat3::from_rotation_x(std::f64::consts::FRAC_PI_6)
            * DMat3::from_rotation_y(std::f64::consts::FRAC_PI_2)
            * p;
        assert!((keys.rotation(4.0) * p - mid).length() < 1e-12);
        assert!((keys.rotation(0.0) * p - DMat3::from_quat(r0) * p).length() < 1e-12);
        assert!((keys.rotation(9.0) * p - DMat3::from_quat(r1) * p).length() < 1e-12);
        // The angular velocity is (π/3)/4 about x, inside the keys only.
        let w = keys.angular_velocity(3.0);
        assert!((w - DVec3::X * (std::f64::consts::FRAC_PI_3 / 4.0)).length() < 1e-12);
        assert_eq!(keys.angular_velocity(7.0), DVec3::ZERO);
        // Proper time against a midpoint-rule integral of √(1 − |ω × x(t)|²) from 0.
        let turn = Turn::Keyed(keys);
        let steps = 200_000;
        let t_end = 5.0;
        let h = t_end / f64::from(steps);
        let integral: f64 = (0..steps)
            .map(|i| {
                let t = (f64::from(i) + 0.5) * h;
                let v = turn.velocity(turn.position(p, t), t).length();
                (1.0 - v * v).sqrt() * h
            })
            .sum();
        assert!((turn.proper_time(p, t_end) - integral).abs() < 1e-6);
        assert!((turn.rest_time(p, turn.proper_time(p, t_end)) - t_end).abs() < 1e-12);
    }
}
