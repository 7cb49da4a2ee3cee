//! The past-light-cone solve: which event on a world line does the observer see?
//!
//! A vertex seen at the observation event E_o = (t_o, x_o) was emitted at the event on its world
//! line x(t) that lies on E_o's past light cone, c(t_o − t_e) = |x_o − x(t_e)|, t_e ≤ t_o.
//!
//! For an inertial vertex x(t) = x(t_o) + β(t − t_o), with P = x(t_o) − x_o and Δt = t_e − t_o
//! this is Betts' quadratic (Betts 1998, eq. 6, whose printed discriminant has a typo):
//!
//! ```text
//! (1 − β²) Δt² − 2 (P·β) Δt − P² = 0,     Δt ≤ 0.
//! ```
//!
//! With b = P·β and s = √(b² + (1 − β²)P²) its non-positive root is evaluated without
//! cancellation as
//!
//! ```text
//! Δt = −P² / (b + s)           when b ≥ 0,
//! Δt = (b − s) / (1 − β²)      when b < 0,     1 − β² formed as (1 − |β|)(1 + |β|).
//! ```
//!
//! [`retarded_offset_rest_frame`] solves the same problem by the exact alternative route —
//! boost E_o into the vertex's rest frame, where the vertex is static and t_e' = t_o' − |r − x_o'|,
//! then boost back — and serves as an independent check.
//!
//! ## Any world line
//!
//! For a general world line ([`retarded_time`]) the residual f(t) = (t_o − t) − |x_o − x(t)| is
//! strictly decreasing while the speed stays below c (f′ = −1 + û·v ≤ −(1 − |v|) < 0), so the root
//! is unique. It is bracketed by stepping back from t_o with doubling steps (f(t_o) ≤ 0), started
//! at the closed-form answer for the tangent world line, and polished by Newton's method
//! safeguarded by bisection (a Newton step that leaves the bracket is replaced by the midpoint),
//! as in Press et al., *Numerical Recipes*, 3rd ed., §9.4 (`rtsafe`). Iterations are bounded and
//! the result carries a [`SolveStatus`]; [`simultaneous_time`] does the same for the measured
//! picture's residual (t − t_o) − β_o·(x(t) − x_o), strictly increasing.
//!
//! Accuracy: the residual is a difference of two terms of size |t_o − t|, so it is known to
//! ≈ ε|t_o − t|, and the root to ≈ ε|t_o − t| / |f′| with |f′| ≥ 1 − |v|: a source coming
//! straight at the observer near c (|f′| ≈ 1/(2γ²)) is found to a relative ≈ 2γ²ε only — the
//! closed form stays exact there, which is why inertial objects keep it. Elsewhere the two agree
//! to ≈ 10⁻¹⁴.
//!
//! ## The hyperbola in null coordinates
//!
//! A point of a Born-rigid body under proper acceleration α moves on x(s) = axis + d̂ R(s),
//! R = √(l² + s²) (s the world time since it was at rest, l = 1/α + ξ its distance from the
//! Rindler horizon). In the null coordinates u = R − s, w = R + s of its hyperbola, uw = l².
//! With the observer at axial coordinate a and distance ρ from the axis at time T (same
//! origins), the light cone (T − s)² = (a − R)² + ρ² becomes linear in u and w,
//! u(a + T) + w(a − T) = K, K = (a − T)(a + T) + ρ² + l², hence
//!
//! ```text
//! (a + T) u² − K u + l² (a − T) = 0,    Δ = K² − 4 l² (a − T)(a + T) = (P − l² + ρ²)² + (2ρl)²,
//! ```
//!
//! P = (a − T)(a + T), solved with the cancellation-free pair of roots q/(a + T), l²(a − T)/q,
//! q = (K + √Δ)/2 ([`hyperbolic_retarded_time`]). The small quantities that decide D near c —
//! a − T for a source coming head-on, u itself — are never formed as differences of large ones,
//! so the emission event, and with it γ and D, stay exact to rounding at every γ where the
//! general solve loses 2γ²ε.

use crate::kinematics::{Beta, BodyPoint, Boost, Event, Hyperbolic, SpinningBody};
use glam::DVec3;

/// Δt = t_e − t_o ≤ 0 for an inertial vertex with velocity `beta` that is at offset `p` from
/// the observation point at the observation time (both in the same frame, c = 1).
///
/// Closed form, exact up to rounding: no iteration, no failure mode. `p = 0` gives 0.
pub fn retarded_offset(p: DVec3, beta: Beta) -> f64 {
    retarded_offset_of(p.to_array(), beta.vector(), beta.one_minus_speed_squared())
}

/// [`retarded_offset`] on any [`Real`] values: one point (`f64`), or one point per lane
/// ([`Lanes`]), each lane getting exactly (bit for bit) what the scalar form gives it. The one
/// definition of the algebra; `one_minus_b2` is 1 − β² formed as (1 − |β|)(1 + |β|)
/// ([`Beta::one_minus_speed_squared`]).
#[inline(always)]
pub fn retarded_offset_of<R: Real>(p: [R; 3], beta: DVec3, one_minus_b2: f64) -> R {
    let p2 = p[0] * p[0] + p[1] * p[1] + p[2] * p[2];
    let b = p[0] * R::splat(beta.x) + p[1] * R::splat(beta.y) + p[2] * R::splat(beta.z);
    let one_minus_b2 = R::splat(one_minus_b2);
    let s = (b * b + one_minus_b2 * p2).sqrt();
    let dt = R::by_sign(b, || -p2 / (b + s), || (b - s) / one_minus_b2);
    dt.zero_where_zero(p2)
}

/// Δt for the measured (simultaneous) picture instead of the seen one: the event on the vertex's
/// world line that is simultaneous with the observation event in the frame of an observer moving
/// with `observer_beta`: (Δt − β_o·(P + βΔt)) = 0, so Δt = β_o·P / (1 − β_o·β).
pub fn simultaneous_offset(p: DVec3, beta: Beta, observer_beta: Beta) -> f64 {
    let bo = observer_beta.vector();
    simultaneous_offset_of(p.to_array(), bo, 1.0 - bo.dot(beta.vector()))
}

/// [`simultaneous_offset`] on any [`Real`] values, with its denominator 1 − β_o·β given.
#[inline(always)]
pub fn simultaneous_offset_of<R: Real>(p: [R; 3], observer_beta: DVec3, denominator: f64) -> R {
    let o = observer_beta;
    (R::splat(o.x) * p[0] + R::splat(o.y) * p[1] + R::splat(o.z) * p[2]) / R::splat(denominator)
}

/// The arithmetic the closed-form light-cone algebra runs on: `f64` for one point, [`Lanes`] for
/// several at once (structure of arrays, which the compiler keeps in vector registers). Every
/// operation acts lane by lane exactly as on `f64`.
pub trait Real:
    Copy
    + std::ops::Add<Output = Self>
    + std::ops::Sub<Output = Self>
    + std::ops::Mul<Output = Self>
    + std::ops::Div<Output = Self>
    + std::ops::Neg<Output = Self>
{
    /// Every lane `x`.
    fn splat(x: f64) -> Self;
    /// Square root, lane by lane.
    fn sqrt(self) -> Self;
    /// Per lane: `ahead()` where `key ≥ 0`, else `behind()` — each computed only if some lane
    /// takes it.
    fn by_sign(key: Self, ahead: impl FnOnce() -> Self, behind: impl FnOnce() -> Self) -> Self;
    /// Per lane: 0 where `z` is 0, else `self`.
    fn zero_where_zero(self, z: Self) -> Self;
}

impl Real for f64 {
    #[inline(always)]
    fn splat(x: f64) -> f64 {
        x
    }
    #[inline(always)]
    fn sqrt(self) -> f64 {
        f64::sqrt(self)
    }
    #[inline(always)]
    fn by_sign(key: f64, ahead: impl FnOnce() -> f64, behind: impl FnOnce() -> f64) -> f64 {
        if key >= 0.0 {
            ahead()
        } else {
            behind()
        }
    }
    #[inline(always)]
    fn zero_where_zero(self, z: f64) -> f64 {
        if z == 0.0 {
            0.0
        } else {
            self
        }
    }
}

/// `N` values processed together, lane by lane ([`Real`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Lanes<const N: usize>(pub [f64; N]);

macro_rules! lane_op {
    ($trait:ident, $method:ident, $op:tt) => {
        impl<const N: usize> std::ops::$trait for Lanes<N> {
            type Output = Lanes<N>;
            #[inline(always)]
            fn $method(self, o: Lanes<N>) -> Lanes<N> {
                Lanes(std::array::from_fn(|l| self.0[l] $op o.0[l]))
            }
        }
    };
}
lane_op!(Add, add, +);
lane_op!(Sub, sub, -);
lane_op!(Mul, mul, *);
lane_op!(Div, div, /);

impl<const N: usize> std::ops::Neg for Lanes<N> {
    type Output = Lanes<N>;
    #[inline(always)]
    fn neg(self) -> Lanes<N> {
        Lanes(self.0.map(|x| -x))
    }
}

impl<const N: usize> Real for Lanes<N> {
    #[inline(always)]
    fn splat(x: f64) -> Lanes<N> {
        Lanes([x; N])
    }
    #[inline(always)]
    fn sqrt(self) -> Lanes<N> {
        Lanes(self.0.map(f64::sqrt))
    }
    #[inline(always)]
    fn by_sign(
        key: Lanes<N>,
        ahead: impl FnOnce() -> Lanes<N>,
        behind: impl FnOnce() -> Lanes<N>,
    ) -> Lanes<N> {
        // A block of nearby vertices usually takes one branch: compute only what is taken.
        let ahead_lanes = key.0.iter().filter(|k| **k >= 0.0).count();
        let a = if ahead_lanes > 0 {
            ahead()
        } else {
            Lanes([0.0; N])
        };
        let b = if ahead_lanes < N {
            behind()
        } else {
            Lanes([0.0; N])
        };
        Lanes(std::array::from_fn(|l| {
            if key.0[l] >= 0.0 {
                a.0[l]
            } else {
                b.0[l]
            }
        }))
    }
    #[inline(always)]
    fn zero_where_zero(self, z: Lanes<N>) -> Lanes<N> {
        Lanes(std::array::from_fn(|l| {
            if z.0[l] == 0.0 {
                0.0
            } else {
                self.0[l]
            }
        }))
    }
}

/// The emission event seen at `observation` from a point static at `rest_position` in the
/// frame reached from the world frame by `rest_frame` (a boost to the vertex's velocity) after
/// subtracting `rest_origin` (the world event that is the rest frame's origin).
///
/// Returns the emission event in world coordinates. This is the exact "rest-frame route", used to
/// cross-check [`retarded_offset`].
pub fn retarded_offset_rest_frame(
    observation: Event,
    rest_origin: Event,
    rest_frame: Boost,
    rest_position: DVec3,
) -> Event {
    let o = rest_frame.apply(observation.minus(rest_origin));
    let te = o.t - (rest_position - o.x).length();
    let e = rest_frame.inverse().apply(Event::new(te, rest_position));
    Event::new(e.t + rest_origin.t, e.x + rest_origin.x)
}

/// The emission time of a point of a body that turns (steadily, or keyed: the residual's slope
/// then jumps at the keys, which the safeguarded solve does not mind) or changes shape about its
/// static origin ([`BodyPoint`]), seen at `observation` — an event in the origin's rest frame,
/// relative to the origin, time the origin's proper time: the root of
///
/// ```text
/// f(t) = (t_o − t) − |x_o − x(t)|,    x(t) = R(t) (r + Σᵢ wᵢ(t) δᵢ),
/// ```
///
/// strictly decreasing while the point is slower than light (f′ = −1 + û·v ≤ −(1 − |v|), û the
/// unit vector from the point to x_o, v = ẋ its velocity), so the root is unique. The
/// point stays within the sphere of radius ρ = [`BodyPoint::reach`] about the origin (|r| for a
/// rigid body), so the root lies within t_o − |x_o| ∓ ρ; the safeguarded Newton solve starts
/// from the emission time of the point held where it is at t_o − |x_o| (a spinning point's helix
/// in the world frame needs no search of the world line: one boost in, a few Newton steps on a
/// circle). Returns the root in the origin's proper time, with status.
pub fn helix_retarded_time(point: &BodyPoint<'_>, observation: Event) -> Solution {
    let o = observation;
    let h = |t: f64| {
        let (x, v) = point.position_velocity(t);
        let d = o.x - x;
        let dist = d.length();
        let along = if dist > 0.0 { d.dot(v) / dist } else { 0.0 };
        ((o.t - t) - dist, -1.0 + along, (o.t - t).abs().max(dist))
    };
    let start = o.t - (o.x - point.position(o.t - o.x.length())).length();
    solve_monotone(h, start, o.x.length() + point.reach(), true)
}

/// The emission time (origin proper time) of body point `point` of a turning body carried by
/// `body`'s frames (an accelerated body's comoving frames, [`SpinningBody::carried`]), seen at
/// world event `observation`: the root of f(τ) = (t_o − t(τ)) − |x_o − x(τ)| along the point's
/// world line, strictly decreasing while the point is slower than the local light speed
/// (f′ = −ṫ + û·ẋ < 0 for a timelike tangent), by the same safeguarded Newton–bisection solve,
/// from the origin's emission time held at its start.
pub fn carried_retarded_time(
    body: &SpinningBody,
    point: &BodyPoint<'_>,
    observation: Event,
) -> Solution {
    let o = observation;
    let h = |tau: f64| {
        let (x, v) = point.position_velocity(tau);
        let (e, u) = body.carried(tau, x, v);
        let d = o.x - e.x;
        let dist = d.length();
        let along = if dist > 0.0 { d.dot(u.x) / dist } else { 0.0 };
        (
            (o.t - e.t) - dist,
            -u.t + along,
            (o.t - e.t).abs().max(dist),
        )
    };
    let reach = (o.x - body.origin).length();
    let start = body
        .comoving(Event::new(o.t - reach, body.origin))
        .map_or(o.t - reach, |e| e.t);
    solve_monotone(h, start, reach + point.reach(), true)
}

/// How a bracketed solve ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SolveStatus {
    /// The residual is zero to rounding, or the bracket is a few ulps wide.
    Converged,
    /// No sign change within [`MAX_DOUBLINGS`] doublings of the search step.
    NoBracket,
    /// [`MAX_ITERATIONS`] Newton–bisection steps were not enough.
    OutOfIterations,
}

/// A solve's answer and how it ended.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Solution {
    /// World time of the event (the best estimate when not converged).
    pub t: f64,
    /// How the solve ended.
    pub status: SolveStatus,
    /// Newton–bisection steps taken.
    pub iterations: u32,
}

/// Most Newton–bisection steps per solve.
pub const MAX_ITERATIONS: u32 = 100;
/// Most doublings of the bracketing step (2⁸⁰ times the first step).
pub const MAX_DOUBLINGS: u32 = 80;

/// Root of a strictly monotone `h` near `start`. `h(t)` returns (value, derivative, the size of
/// the terms whose difference is the value): a residual within 8 ulps of that size is zero to
/// rounding, and the solve stops there rather than chase rounding noise through a small
/// derivative.
fn solve_monotone(
    h: impl Fn(f64) -> (f64, f64, f64),
    start: f64,
    scale: f64,
    decreasing: bool,
) -> Solution {
    let noise = |size: f64| 8.0 * f64::EPSILON * size.max(scale * 1e-3);
    let (h0, dh0, size0) = h(start);
    let tol = noise(size0);
    if h0.abs() <= tol {
        return Solution {
            t: start,
            status: SolveStatus::Converged,
            iterations: 0,
        };
    }
    // Which way the root lies, and a bracket by doubling steps, the first twice the Newton step.
    let up = (h0 < 0.0) != decreasing;
    let dir = if up { 1.0 } else { -1.0 };
    let newton_step = (h0 / dh0).abs();
    let mut step = if newton_step.is_finite() {
        (2.0 * newton_step).max(tol)
    } else {
        h0.abs().max(tol)
    };
    let mut far = start + dir * step;
    let mut found = false;
    for _ in 0..MAX_DOUBLINGS {
        let (hf, _, sf) = h(far);
        if (hf >= 0.0) != (h0 >= 0.0) || hf.abs() <= noise(sf) {
            found = true;
            break;
        }
        step *= 2.0;
        far = start + dir * step;
    }
    if !found {
        return Solution {
            t: far,
            status: SolveStatus::NoBracket,
            iterations: 0,
        };
    }
    let (mut lo, mut hi) = if up { (start, far) } else { (far, start) };
    // lo has the sign of h0's opposite side for increasing h: keep "h(lo) < 0 < h(hi)" for
    // increasing and "h(lo) > 0 > h(hi)" for decreasing.
    // Newton from the start point, inside the bracket from now on.
    let mut t = start - h0 / dh0;
    if !(t > lo && t < hi) {
        t = 0.5 * (lo + hi);
    }
    for i in 1..=MAX_ITERATIONS {
        let (v, dv, size) = h(t);
        if v.abs() <= noise(size) || hi - lo <= 4.0 * f64::EPSILON * t.abs().max(scale) {
            return Solution {
                t,
                status: SolveStatus::Converged,
                iterations: i,
            };
        }
        let below = (v < 0.0) != decreasing; // the root is above t
        if below {
            lo = t;
        } else {
            hi = t;
        }
        let newton = t - v / dv;
        t = if newton > lo && newton < hi && newton.is_finite() {
            newton
        } else {
            0.5 * (lo + hi)
        };
    }
    Solution {
        t,
        status: SolveStatus::OutOfIterations,
        iterations: MAX_ITERATIONS,
    }
}

/// The emission time of the point at rest offset `r` of a body in hyperbolic motion, seen at
/// `observation`, in closed form (module docs, "The hyperbola in null coordinates"); `None`
/// when the emission falls before the acceleration starts (world time < 0, where the body moves
/// along its tangent line) or the point lies behind the Rindler horizon.
pub fn hyperbolic_retarded_time(h: &Hyperbolic, r: DVec3, observation: Event) -> Option<f64> {
    let inv_a = 1.0 / h.acceleration;
    let s0 = h.start_offset();
    let base = inv_a.hypot(s0);
    let xi = r.dot(h.direction);
    let l = inv_a + xi;
    if l.is_nan() || l <= 0.0 {
        return None;
    }
    let q = observation.x - h.origin - (r - h.direction * xi);
    let along = q.dot(h.direction);
    let rho = (q - h.direction * along).length();
    // a = along + base, T = t_o + s₀; a − T without cancellation of base − s₀.
    let base_minus_s0 = if s0 > 0.0 {
        inv_a * inv_a / (base + s0)
    } else {
        base - s0
    };
    let a_minus_t = (along - observation.t) + base_minus_s0;
    let a_plus_t = (along + base) + (observation.t + s0);
    let p = a_minus_t * a_plus_t;
    let k = p + rho * rho + l * l;
    let root = (p - l * l + rho * rho).hypot(2.0 * rho * l);
    let big = 0.5 * (k + k.signum() * root);
    let candidates = [big / a_plus_t, l * l * a_minus_t / big];
    let t_obs = observation.t + s0;
    let s = candidates
        .into_iter()
        .filter(|u| u.is_finite() && *u > 0.0)
        .map(|u| 0.5 * (l * l / u - u))
        .find(|&s| s <= t_obs)?;
    let t = s - s0;
    (t >= 0.0 && t.is_finite()).then_some(t)
}

/// The emission time on the world line `x(t)` (position, velocity; speed < 1) seen at
/// `observation`: the root of c(t_o − t) = |x_o − x(t)|, t ≤ t_o. See the module docs.
pub fn retarded_time(observation: Event, world_line: impl Fn(f64) -> (DVec3, DVec3)) -> Solution {
    let (t_o, x_o) = (observation.t, observation.x);
    let (x_now, v_now) = world_line(t_o);
    let scale = t_o.abs() + x_o.length() + x_now.length() + (x_now - x_o).length();
    let h = |t: f64| {
        let (x, v) = world_line(t);
        let d = x_o - x;
        let len = d.length();
        let slope = if len > 0.0 { d.dot(v) / len } else { 0.0 };
        (
            t_o - t - len,
            -1.0 + slope,
            t_o.abs() + t.abs() + x_o.length() + x.length(),
        )
    };
    // Start from the tangent world line's closed-form answer.
    let guess = Beta::new(v_now)
        .map(|b| t_o + retarded_offset(x_now - x_o, b))
        .unwrap_or(t_o);
    let s = solve_monotone(h, guess, scale.max(1e-300), true);
    if s.t > t_o {
        return Solution { t: t_o, ..s };
    }
    s
}

/// The event on the world line `x(t)` simultaneous with `observation` in the frame of an
/// observer moving with `observer_beta`: the root of (t − t_o) − β_o·(x(t) − x_o).
pub fn simultaneous_time(
    observation: Event,
    observer_beta: Beta,
    world_line: impl Fn(f64) -> (DVec3, DVec3),
) -> Solution {
    let (t_o, x_o) = (observation.t, observation.x);
    let bo = observer_beta.vector();
    let (x_now, _) = world_line(t_o);
    let scale = t_o.abs() + x_o.length() + x_now.length();
    let h = |t: f64| {
        let (x, v) = world_line(t);
        (
            (t - t_o) - bo.dot(x - x_o),
            1.0 - bo.dot(v),
            t.abs() + t_o.abs() + bo.length() * (x.length() + x_o.length()),
        )
    };
    solve_monotone(h, t_o, scale.max(1e-300), false)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn on_the_past_light_cone() {
        let beta = Beta::new(DVec3::new(0.3, 0.9, -0.2)).unwrap();
        for p in [
            DVec3::new(1.0, 2.0, 3.0),
            DVec3::new(-5.0, 0.1, 0.0),
            DVec3::new(0.0, -1e6, 2.0),
        ] {
            let dt = retarded_offset(p, beta);
            assert!(dt <= 0.0);
            let d = p + beta.vector() * dt;
            assert!((d.length() + dt).abs() <= 1e-12 * d.length().max(1.0));
        }
    }

    #[test]
    fn general_solve_agrees_with_the_closed_form_on_inertial_paths() {
        for (v, p) in [
            (DVec3::new(0.3, 0.9, -0.2), DVec3::new(1.0, 2.0, 3.0)),
            (DVec3::new(-0.99, 0.0, 0.0), DVec3::new(5.0, 0.0, -1.0)),
            (DVec3::new(0.999_999, 0.0, 0.0), DVec3::new(-30.0, 1.0, 0.0)),
            (DVec3::new(0.0, 0.0, 0.5), DVec3::new(0.0, 0.0, 100.0)),
        ] {
            let beta = Beta::new(v).unwrap();
            let t_o = 2.0;
            let x0 = p - v * t_o; // at t_o the vertex is at p from the observer at the origin
            let closed = retarded_offset(p, beta);
            let s = retarded_time(Event::new(t_o, DVec3::ZERO), |t| (x0 + v * t, v));
            assert_eq!(s.status, SolveStatus::Converged, "{v} {p}");
            assert!(
                ((s.t - t_o) / closed - 1.0).abs() < 1e-12,
                "{} vs {closed}",
                s.t - t_o
            );
            let o = Beta::new(DVec3::new(0.0, 0.4, 0.3)).unwrap();
            let m = simultaneous_time(Event::new(t_o, DVec3::ZERO), o, |t| (x0 + v * t, v));
            let closed = simultaneous_offset(p, beta, o);
            assert_eq!(m.status, SolveStatus::Converged);
            assert!((m.t - t_o - closed).abs() < 1e-12 * closed.abs().max(1.0));
        }
    }

    #[test]
    fn a_solve_that_cannot_bracket_says_so() {
        // A "world line" moving away faster than light never meets the past light cone.
        let s = retarded_time(Event::new(0.0, DVec3::ZERO), |t| {
            (
                DVec3::new(1.0 - 2.0 * t, 0.0, 0.0),
                DVec3::new(-2.0, 0.0, 0.0),
            )
        });
        assert_eq!(s.status, SolveStatus::NoBracket);
    }
}
