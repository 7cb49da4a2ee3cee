//! World lines beyond constant velocity: uniform proper acceleration and keyframed paths.
//!
//! A [`Motion`] says where every material point of an object is at world time t (c = 1), how
//! fast it moves there and what its clock reads — [`Motion::point`] of a point at rest-frame
//! offset r from the object's reference point.
//!
//! * **Inertial**: x(t) = X₀ + βt + r⊥ + r∥/γ, clock t/γ − β·r (as [`crate::frame`] has it).
//! * **Uniform proper acceleration α along â** (hyperbolic motion, e.g. Rindler, *Relativity:
//!   Special, General and Cosmological*, 2nd ed., §3.8 and §12.4): the body is *Born-rigid* —
//!   its proper shape never changes — so a point at offset ξ = r·â ahead of the reference point
//!   has its own hyperbola with the same centre, proper acceleration 1/L with L = 1/α + ξ:
//!   x(t) = X₀ + r⊥ + â (√(L² + s²) − √(α⁻² + s₀²)), s = t + s₀, velocity s/√(L² + s²),
//!   proper time L (asinh(s/L) − asinh(αs₀)) — its clock, synchronised with the reference
//!   clock on the comoving instant of world time 0 and running at the rate its height sets.
//!   A start velocity β₀ (parallel to â) sets s₀ = γ₀β₀/α. The acceleration starts at world
//!   time 0; before it every point moves on the tangent of its hyperbola there (a rocket that
//!   starts from rest waits on its pad). Points with L ≤ 0 would lie beyond the Rindler
//!   horizon: such a body cannot be Born-rigid and is refused at load.
//! * **Keyframed**: the reference point follows a C¹ cubic Hermite path through (tᵢ, Xᵢ), the
//!   tangents three-point finite differences (exact for straight lines at constant speed, so a
//!   key set on an inertial path reproduces it), straight beyond the ends; every point of the
//!   body follows it displaced by its offset contracted along the instantaneous velocity, and
//!   shares its velocity and proper time τ(t) = ∫ √(1 − v²) dt (Gauss–Legendre per segment) —
//!   a model for bodies small compared with the path's curvature radius c²/a.
//!   Near c the speed itself carries no precision in f64 (|v| = 1 − 5·10⁻¹³ at γ = 10⁶ leaves
//!   1 − |v| with three significant digits), so 1 − |v| is evaluated from the key values in
//!   double-double arithmetic (Dekker's TwoSum and an FMA TwoProduct, ≈ 106 bits;
//!   [`Keyframed::one_minus_speed`]): the path's own 1 − |v|, exact to f64 rounding, from which
//!   γ and D follow.

use super::{Beta, Inertial};
use glam::DVec3;

/// A double-double number hi + lo (|lo| ≤ ulp(hi)/2): T. J. Dekker, "A floating-point technique
/// for extending the available precision", Numer. Math. 18 (1971); products via FMA.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Dd {
    hi: f64,
    lo: f64,
}

impl Dd {
    const ZERO: Dd = Dd { hi: 0.0, lo: 0.0 };

    fn from(x: f64) -> Dd {
        Dd { hi: x, lo: 0.0 }
    }

    /// a + b exactly, as a double-double (Knuth's TwoSum).
    fn two_sum(a: f64, b: f64) -> Dd {
        let s = a + b;
        let bb = s - a;
        Dd {
            hi: s,
            lo: (a - (s - bb)) + (b - bb),
        }
    }

    fn renormalize(hi: f64, lo: f64) -> Dd {
        let s = hi + lo;
        Dd {
            hi: s,
            lo: lo - (s - hi),
        }
    }

    fn add(self, o: Dd) -> Dd {
        let s = Dd::two_sum(self.hi, o.hi);
        Dd::renormalize(s.hi, s.lo + self.lo + o.lo)
    }

    fn sub(self, o: Dd) -> Dd {
        self.add(Dd {
            hi: -o.hi,
            lo: -o.lo,
        })
    }

    fn mul(self, o: Dd) -> Dd {
        let p = self.hi * o.hi;
        let e = self.hi.mul_add(o.hi, -p);
        Dd::renormalize(p, e + self.hi * o.lo + self.lo * o.hi)
    }

    fn div(self, o: Dd) -> Dd {
        let q = self.hi / o.hi;
        let r = self.sub(o.mul(Dd::from(q)));
        let q2 = r.hi / o.hi;
        Dd::renormalize(q, q2)
    }

    fn scale(self, k: f64) -> Dd {
        self.mul(Dd::from(k))
    }

    fn value(self) -> f64 {
        self.hi + self.lo
    }
}

/// A vector of double-doubles.
type Dd3 = [Dd; 3];

fn dd3_diff(a: DVec3, b: DVec3) -> Dd3 {
    [
        Dd::two_sum(a.x, -b.x),
        Dd::two_sum(a.y, -b.y),
        Dd::two_sum(a.z, -b.z),
    ]
}

fn dd3_lin(terms: &[(Dd3, Dd)]) -> Dd3 {
    let mut out = [Dd::ZERO; 3];
    for (v, k) in terms {
        for (o, c) in out.iter_mut().zip(v) {
            *o = o.add(c.mul(*k));
        }
    }
    out
}

/// How an object moves.
#[derive(Debug, Clone, PartialEq)]
pub enum Motion {
    /// Constant velocity (the closed-form light-cone solve applies).
    Inertial(Inertial),
    /// Uniform proper acceleration, Born-rigid.
    Accelerated(Hyperbolic),
    /// A keyframed path.
    Keyframes(Keyframed),
}

impl Motion {
    /// The uniform proper acceleration (unit direction, α) that carries a turning body's rest
    /// frame, for accelerated motion ([`crate::kinematics::SpinningBody::acceleration`]).
    pub fn carrier(&self) -> Option<(DVec3, f64)> {
        match self {
            Motion::Accelerated(h) => Some((h.direction, h.acceleration)),
            _ => None,
        }
    }

    /// True for constant velocity.
    pub fn is_inertial(&self) -> bool {
        matches!(self, Motion::Inertial(_))
    }

    /// The world time at which the reference point's clock ([`PointState::clock`] at r = 0)
    /// reads `tau`: t = γτ inertial; on the hyperbola s = L sinh(τ/L + asinh(αs₀)), t = s − s₀
    /// (L = 1/α; before world time 0, the tangent line's t = γ₀τ); keyframed, the root of the
    /// strictly increasing τ(t) by bisection on a bracket grown from [0, τ] (|t| ≥ |τ| since
    /// dτ/dt ≤ 1), to a few ulps.
    pub fn world_time_at_proper_time(&self, tau: f64) -> f64 {
        match self {
            Motion::Inertial(w) => w.world_time_at_proper_time(tau),
            Motion::Accelerated(h) => h.world_time_at_proper_time(tau),
            Motion::Keyframes(k) => {
                let clock = |t: f64| k.point(DVec3::ZERO, t, true).clock;
                let (mut lo, mut hi) = if tau >= 0.0 { (0.0, tau) } else { (tau, 0.0) };
                // Grow the bracket away from 0 until it holds the root.
                for _ in 0..2100 {
                    if tau >= 0.0 && clock(hi) < tau {
                        (lo, hi) = (hi, 2.0 * hi.max(f64::MIN_POSITIVE));
                    } else if tau < 0.0 && clock(lo) > tau {
                        (lo, hi) = (2.0 * lo.min(-f64::MIN_POSITIVE), lo);
                    } else {
                        break;
                    }
                }
                for _ in 0..200 {
                    let mid = 0.5 * (lo + hi);
                    if mid <= lo || mid >= hi {
                        break;
                    }
                    if clock(mid) < tau {
                        lo = mid;
                    } else {
                        hi = mid;
                    }
                }
                0.5 * (lo + hi)
            }
        }
    }

    /// The material point at rest offset `r` from the reference point, at world time `t`;
    /// `contraction = false` keeps the rest shape in the world frame (the teaching switch).
    pub fn point(&self, r: DVec3, t: f64, contraction: bool) -> PointState {
        match self {
            Motion::Inertial(w) => {
                let b = w.beta;
                let offset = if contraction && !b.is_zero() {
                    let dir = b.direction();
                    r - dir * (r.dot(dir) * (1.0 - 1.0 / b.lorentz_factor()))
                } else {
                    r
                };
                PointState {
                    position: w.position(t) + offset,
                    velocity: b.vector(),
                    one_minus_speed: b.one_minus_speed(),
                    clock: t / b.lorentz_factor() - b.vector().dot(r),
                }
            }
            Motion::Accelerated(h) => {
                if contraction {
                    h.point(r, t)
                } else {
                    let p = h.point(DVec3::ZERO, t);
                    PointState {
                        position: p.position + r,
                        ..p
                    }
                }
            }
            Motion::Keyframes(k) => k.point(r, t, contraction),
        }
    }

    /// Where the motion is that of a rigid body at constant velocity before some world time t₀:
    /// (t₀, the reference point's world line then), every point of the body then moving with
    /// it (contracted along it, with the contraction effect). Accelerated from rest: at rest
    /// before world time 0; keyframed: before the first key, on its first tangent; `None` for
    /// inertial motion and for acceleration from a start velocity (before world time 0 each
    /// point then moves on its own tangent).
    pub fn inertial_before(&self) -> Option<(f64, Inertial)> {
        match self {
            Motion::Inertial(_) => None,
            Motion::Accelerated(h) => (h.s0 == 0.0).then_some((
                0.0,
                Inertial {
                    origin: h.origin,
                    beta: Beta::ZERO,
                },
            )),
            Motion::Keyframes(k) => {
                let (t0, v) = (k.times[0], k.tangents[0]);
                let beta = Beta::new(v).ok()?;
                Some((
                    t0,
                    Inertial {
                        origin: k.points[0] - v * t0,
                        beta,
                    },
                ))
            }
        }
    }

    /// The inverse of [`Motion::point`]: the rest offset of the material point that is at world
    /// position `x` at world time `t`, or `None` where no point of a Born-rigid body can be
    /// (behind its Rindler horizon).
    pub fn rest_offset(&self, x: DVec3, t: f64, contraction: bool) -> Option<DVec3> {
        let decontract = |d: DVec3, v: DVec3| {
            let speed2 = v.length_squared();
            if contraction && speed2 > 0.0 {
                let dir = v / speed2.sqrt();
                let gamma = 1.0 / (1.0 - speed2).sqrt();
                d + dir * (d.dot(dir) * (gamma - 1.0))
            } else {
                d
            }
        };
        match self {
            Motion::Inertial(w) => Some(decontract(x - w.position(t), w.beta.vector())),
            Motion::Accelerated(h) => {
                if contraction {
                    h.rest_offset(x, t)
                } else {
                    Some(x - h.point(DVec3::ZERO, t).position)
                }
            }
            Motion::Keyframes(k) => Some(decontract(x - k.position(t), k.velocity(t))),
        }
    }
}

/// Where a material point is and what it shows, at one world time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PointState {
    /// Position (world frame).
    pub position: DVec3,
    /// Velocity (fraction of c).
    pub velocity: DVec3,
    /// 1 − |velocity|, carried analytically where the motion allows (the hyperbola), so that γ
    /// and D stay exact to rounding near c.
    pub one_minus_speed: f64,
    /// The point's clock reading (internal time units).
    pub clock: f64,
}

/// How far from parallel a start velocity may be to its acceleration and still be taken as
/// parallel, relative to its length: eight units in the last place of single precision
/// (8 × 2⁻²³ ≈ 9.5 × 10⁻⁷). Vectors typed or stored in single precision (a Blender property
/// holds f32) are parallel only to a few such units; within this tolerance the start velocity's
/// component across the acceleration is dropped ([`Hyperbolic::new`], the one place it is made
/// exact), beyond it the motion is refused as not Born-rigid.
pub const PARALLEL_TOLERANCE: f64 = 8.0 * f32::EPSILON as f64;

/// Hyperbolic motion of a Born-rigid body.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Hyperbolic {
    /// Reference point position at world time 0.
    pub origin: DVec3,
    /// Unit direction of the acceleration.
    pub direction: DVec3,
    /// Proper acceleration of the reference point, α (per internal time unit).
    pub acceleration: f64,
    /// s₀ = γ₀β₀/α: world time since the reference point was at rest on its hyperbola.
    s0: f64,
}

/// Why a motion cannot be built.
#[derive(Debug, Clone, PartialEq)]
pub enum MotionError {
    /// Zero or non-finite acceleration.
    BadAcceleration,
    /// The start velocity has a component across the acceleration.
    NotParallel,
    /// Keys: fewer than two, or times not strictly increasing (the offending time).
    BadKeys(f64),
    /// A keyframed path reaches the speed of light: the world time and the speed there.
    Superluminal {
        /// World time (internal units).
        time: f64,
        /// Speed (fraction of c).
        speed: f64,
    },
}

impl std::error::Error for MotionError {}

impl std::fmt::Display for MotionError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            MotionError::BadAcceleration => write!(f, "the acceleration must be finite and non-zero"),
            MotionError::NotParallel => write!(
                f,
                "start_velocity must be parallel to the acceleration (or zero) for a Born-rigid body"
            ),
            MotionError::BadKeys(t) => write!(
                f,
                "keys need at least two entries with strictly increasing times (at t = {t})"
            ),
            MotionError::Superluminal { time, speed } => write!(
                f,
                "the keyframed path reaches speed {speed:.6} c ≥ c at t = {time:.6}"
            ),
        }
    }
}

impl PointState {
    /// The velocity as a [`Beta`] with the carried 1 − |β|, or `None` at or above c.
    pub fn beta(&self) -> Option<Beta> {
        Beta::with_one_minus_speed(self.velocity, self.one_minus_speed).ok()
    }
}

impl Hyperbolic {
    /// Motion with proper acceleration `acceleration` (vector, per internal time unit) and
    /// velocity `start` at world time 0 at `origin`.
    ///
    /// # Errors
    /// [`MotionError::BadAcceleration`], [`MotionError::NotParallel`].
    pub fn new(origin: DVec3, acceleration: DVec3, start: Beta) -> Result<Hyperbolic, MotionError> {
        let a = acceleration.length();
        if !(a.is_finite() && a > 0.0) {
            return Err(MotionError::BadAcceleration);
        }
        let direction = acceleration / a;
        let v = start.vector();
        let along = v.dot(direction);
        let across = (v - direction * along).length();
        if across > PARALLEL_TOLERANCE * v.length() && v.length() > 0.0 {
            return Err(MotionError::NotParallel);
        }
        // Parallel to rounding: the start velocity as given. Parallel to single precision only:
        // its component across the acceleration dropped, γ that of what is left.
        let gamma = if across <= 1e-12 * v.length() {
            start.lorentz_factor()
        } else {
            1.0 / ((1.0 - along.abs()) * (1.0 + along.abs())).sqrt()
        };
        Ok(Hyperbolic {
            origin,
            direction,
            acceleration: a,
            s0: gamma * along / a,
        })
    }

    /// s₀ = γ₀β₀/α: the world time since the reference point was at rest on its hyperbola, at
    /// world time 0.
    pub fn start_offset(&self) -> f64 {
        self.s0
    }

    /// The smallest offset ahead (negative: behind) of the reference point a point of the body
    /// may have: −1/α, the Rindler horizon.
    pub fn horizon_offset(&self) -> f64 {
        -1.0 / self.acceleration
    }

    /// The rest offset of the point at world position `x` at world time `t` (the inverse of
    /// [`Hyperbolic::point`]), or `None` behind the Rindler horizon.
    pub fn rest_offset(&self, x: DVec3, t: f64) -> Option<DVec3> {
        let d = x - self.origin;
        let along = d.dot(self.direction);
        let perpendicular = d - self.direction * along;
        let inv_a = 1.0 / self.acceleration;
        let base = inv_a.hypot(self.s0);
        let l = if t >= 0.0 {
            // √(L² + s²) = along + base.
            let s = t + self.s0;
            let r = along + base;
            let l2 = r * r - s * s;
            if !(r > 0.0 && l2 > 0.0) {
                return None;
            }
            l2.sqrt()
        } else {
            // Before the start: along = √(L² + s₀²) − base + s₀ t / √(L² + s₀²), increasing in
            // L for t < 0; Newton from the start-at-rest answer.
            let f = |l: f64| {
                let q = l.hypot(self.s0);
                (
                    q - base + self.s0 * t / q - along,
                    l / q * (1.0 - self.s0 * t / (q * q)),
                )
            };
            let mut l = (along + inv_a).max(1e-12 * inv_a);
            for _ in 0..60 {
                let (v, dv) = f(l);
                let next = l - v / dv;
                if !(next.is_finite()) {
                    return None;
                }
                let done = (next - l).abs() <= 1e-15 * l.abs().max(inv_a);
                l = next.max(1e-300);
                if done {
                    break;
                }
            }
            l
        };
        Some(perpendicular + self.direction * (l - inv_a))
    }

    /// The world time at which the reference point's clock reads `tau`
    /// ([`Motion::world_time_at_proper_time`]).
    pub fn world_time_at_proper_time(&self, tau: f64) -> f64 {
        if tau < 0.0 {
            let om = self.point(DVec3::ZERO, 0.0).one_minus_speed;
            return tau / (om * (2.0 - om)).sqrt();
        }
        let l = 1.0 / self.acceleration;
        l * (tau / l + (self.acceleration * self.s0).asinh()).sinh() - self.s0
    }

    /// The point at rest offset `r`, at world time `t`.
    pub fn point(&self, r: DVec3, t: f64) -> PointState {
        if t < 0.0 {
            // Before the acceleration starts: the tangent world line at t = 0.
            let p = self.point(r, 0.0);
            let om = p.one_minus_speed;
            let gamma = 1.0 / (om * (2.0 - om)).sqrt();
            return PointState {
                position: p.position + p.velocity * t,
                clock: p.clock + t / gamma,
                ..p
            };
        }
        let xi = r.dot(self.direction);
        let perpendicular = r - self.direction * xi;
        let l = 1.0 / self.acceleration + xi;
        let s = t + self.s0;
        let root = l.hypot(s);
        let base = (1.0 / self.acceleration).hypot(self.s0);
        PointState {
            position: self.origin + perpendicular + self.direction * (root - base),
            velocity: self.direction * (s / root),
            // 1 − |s|/√(L² + s²) = L²/(√(L² + s²)(√(L² + s²) + |s|)): no cancellation near c.
            one_minus_speed: l * l / (root * (root + s.abs())),
            clock: l * ((s / l).asinh() - (self.acceleration * self.s0).asinh()),
        }
    }
}

/// A keyframed path of the reference point.
#[derive(Debug, Clone, PartialEq)]
pub struct Keyframed {
    times: Vec<f64>,
    points: Vec<DVec3>,
    tangents: Vec<DVec3>,
    /// The tangents in double-double, for 1 − |v| near c.
    tangents_dd: Vec<Dd3>,
    /// Proper time at each key, τ(0) = 0.
    tau: Vec<f64>,
}

/// Speed samples per segment when checking that a path stays below c.
pub const SPEED_SAMPLES: usize = 256;

/// Gauss–Legendre nodes and weights on [−1, 1], 8 points.
pub(super) const GAUSS: [(f64, f64); 8] = [
    (-0.960_289_856_497_536_2, 0.101_228_536_290_376_26),
    (-0.796_666_477_413_626_7, 0.222_381_034_453_374_47),
    (-0.525_532_409_916_329, 0.313_706_645_877_887_3),
    (-0.183_434_642_495_649_8, 0.362_683_783_378_362),
    (0.183_434_642_495_649_8, 0.362_683_783_378_362),
    (0.525_532_409_916_329, 0.313_706_645_877_887_3),
    (0.796_666_477_413_626_7, 0.222_381_034_453_374_47),
    (0.960_289_856_497_536_2, 0.101_228_536_290_376_26),
];

impl Keyframed {
    /// The path through `keys` (world time, position), internal units.
    ///
    /// # Errors
    /// [`MotionError::BadKeys`]; [`MotionError::Superluminal`] when the speed reaches c anywhere
    /// (checked at [`SPEED_SAMPLES`] points per segment and on the straight continuations).
    pub fn new(keys: &[(f64, DVec3)]) -> Result<Keyframed, MotionError> {
        if keys.len() < 2 {
            return Err(MotionError::BadKeys(keys.first().map_or(0.0, |k| k.0)));
        }
        for w in keys.windows(2) {
            if !w[1].0.is_finite() || !w[0].0.is_finite() || w[1].0 <= w[0].0 {
                return Err(MotionError::BadKeys(w[1].0));
            }
        }
        let times: Vec<f64> = keys.iter().map(|k| k.0).collect();
        let points: Vec<DVec3> = keys.iter().map(|k| k.1).collect();
        let n = keys.len();
        let secant = |i: usize| (points[i + 1] - points[i]) / (times[i + 1] - times[i]);
        let tangents: Vec<DVec3> = (0..n)
            .map(|i| {
                if i == 0 {
                    secant(0)
                } else if i == n - 1 {
                    secant(n - 2)
                } else {
                    let (h0, h1) = (times[i] - times[i - 1], times[i + 1] - times[i]);
                    (secant(i - 1) * h1 + secant(i) * h0) / (h0 + h1)
                }
            })
            .collect();
        // The same tangents in double-double.
        let secant_dd = |i: usize| {
            let h = Dd::two_sum(times[i + 1], -times[i]);
            dd3_diff(points[i + 1], points[i]).map(|c| c.div(h))
        };
        let tangents_dd: Vec<Dd3> = (0..n)
            .map(|i| {
                if i == 0 {
                    secant_dd(0)
                } else if i == n - 1 {
                    secant_dd(n - 2)
                } else {
                    let h0 = Dd::two_sum(times[i], -times[i - 1]);
                    let h1 = Dd::two_sum(times[i + 1], -times[i]);
                    let sum = dd3_lin(&[(secant_dd(i - 1), h1), (secant_dd(i), h0)]);
                    let h = h0.add(h1);
                    sum.map(|c| c.div(h))
                }
            })
            .collect();
        let mut path = Keyframed {
            times,
            points,
            tangents,
            tangents_dd,
            tau: vec![0.0; n],
        };
        for i in 0..n - 1 {
            let (t0, t1) = (path.times[i], path.times[i + 1]);
            for j in 0..=SPEED_SAMPLES {
                let t = t0 + (t1 - t0) * j as f64 / SPEED_SAMPLES as f64;
                let speed = path.velocity(t).length();
                if speed.is_nan() || speed >= 1.0 {
                    return Err(MotionError::Superluminal { time: t, speed });
                }
            }
        }
        // Proper time at the keys, then shifted so that τ(0) = 0.
        for i in 1..n {
            path.tau[i] =
                path.tau[i - 1] + path.proper_time_between(path.times[i - 1], path.times[i]);
        }
        let zero = path.proper_time_raw(0.0);
        path.tau.iter_mut().for_each(|x| *x -= zero);
        Ok(path)
    }

    /// Segment index for time t (clamped to the key range).
    fn segment(&self, t: f64) -> usize {
        let n = self.times.len();
        match self.times.partition_point(|&k| k <= t) {
            0 => 0,
            k if k >= n => n - 2,
            k => k - 1,
        }
    }

    /// Position of the reference point at world time t.
    pub fn position(&self, t: f64) -> DVec3 {
        let n = self.times.len();
        if t <= self.times[0] {
            return self.points[0] + self.tangents[0] * (t - self.times[0]);
        }
        if t >= self.times[n - 1] {
            return self.points[n - 1] + self.tangents[n - 1] * (t - self.times[n - 1]);
        }
        let i = self.segment(t);
        let h = self.times[i + 1] - self.times[i];
        let u = (t - self.times[i]) / h;
        let (u2, u3) = (u * u, u * u * u);
        self.points[i] * (2.0 * u3 - 3.0 * u2 + 1.0)
            + self.tangents[i] * (h * (u3 - 2.0 * u2 + u))
            + self.points[i + 1] * (-2.0 * u3 + 3.0 * u2)
            + self.tangents[i + 1] * (h * (u3 - u2))
    }

    /// Velocity of the reference point at world time t.
    pub fn velocity(&self, t: f64) -> DVec3 {
        let n = self.times.len();
        if t <= self.times[0] {
            return self.tangents[0];
        }
        if t >= self.times[n - 1] {
            return self.tangents[n - 1];
        }
        let i = self.segment(t);
        let h = self.times[i + 1] - self.times[i];
        let u = (t - self.times[i]) / h;
        let u2 = u * u;
        (self.points[i] * (6.0 * u2 - 6.0 * u) + self.points[i + 1] * (6.0 * u - 6.0 * u2)) / h
            + self.tangents[i] * (3.0 * u2 - 4.0 * u + 1.0)
            + self.tangents[i + 1] * (3.0 * u2 - 2.0 * u)
    }

    /// 1 − |v| at world time t, from the velocity evaluated in double-double:
    /// (1 − v²)/(1 + |v|) with 1 − v² free of cancellation.
    pub fn one_minus_speed(&self, t: f64) -> f64 {
        let n = self.times.len();
        let v: Dd3 = if t <= self.times[0] {
            self.tangents_dd[0]
        } else if t >= self.times[n - 1] {
            self.tangents_dd[n - 1]
        } else {
            let i = self.segment(t);
            let h = Dd::two_sum(self.times[i + 1], -self.times[i]);
            let u = Dd::two_sum(t, -self.times[i]).div(h);
            let one = Dd::from(1.0);
            let chord = dd3_diff(self.points[i + 1], self.points[i]).map(|c| c.div(h));
            // d/dt of the Hermite form: chord·6u(1 − u) + m₀(3u − 1)(u − 1) + m₁u(3u − 2).
            let a = u.mul(one.sub(u)).scale(6.0);
            let b = u.scale(3.0).sub(one).mul(u.sub(one));
            let c = u.mul(u.scale(3.0).sub(Dd::from(2.0)));
            dd3_lin(&[
                (chord, a),
                (self.tangents_dd[i], b),
                (self.tangents_dd[i + 1], c),
            ])
        };
        let v2 = v.iter().fold(Dd::ZERO, |acc, c| acc.add(c.mul(*c)));
        let deficit = Dd::from(1.0).sub(v2).value();
        deficit / (1.0 + v2.value().max(0.0).sqrt())
    }

    /// ∫ √(1 − v²) dt from `a` to `b` within one segment (8-point Gauss–Legendre).
    fn proper_time_between(&self, a: f64, b: f64) -> f64 {
        let (m, h) = (0.5 * (a + b), 0.5 * (b - a));
        GAUSS
            .iter()
            .map(|(x, w)| {
                let v2 = self.velocity(m + h * x).length_squared().min(1.0);
                w * (1.0 - v2).sqrt()
            })
            .sum::<f64>()
            * h
    }

    /// τ(t) with τ at the first key 0 (before the shift to τ(0) = 0).
    fn proper_time_raw(&self, t: f64) -> f64 {
        let n = self.times.len();
        let tau0 = self.tau[0];
        if t <= self.times[0] {
            let v2 = self.tangents[0].length_squared();
            return tau0 + (t - self.times[0]) * (1.0 - v2).sqrt();
        }
        if t >= self.times[n - 1] {
            let v2 = self.tangents[n - 1].length_squared();
            return self.tau[n - 1] + (t - self.times[n - 1]) * (1.0 - v2).sqrt();
        }
        let i = self.segment(t);
        self.tau[i] + self.proper_time_between(self.times[i], t)
    }

    /// Proper time of the reference point at world time t, 0 at t = 0.
    pub fn proper_time(&self, t: f64) -> f64 {
        self.proper_time_raw(t)
    }

    /// The point at rest offset `r` at world time `t` (contracted along the instantaneous
    /// velocity when `contraction`).
    pub fn point(&self, r: DVec3, t: f64, contraction: bool) -> PointState {
        let v = self.velocity(t);
        let speed2 = v.length_squared();
        let offset = if contraction && speed2 > 0.0 {
            let dir = v / speed2.sqrt();
            let k = 1.0 - (1.0 - speed2).sqrt();
            r - dir * (r.dot(dir) * k)
        } else {
            r
        };
        PointState {
            position: self.position(t) + offset,
            velocity: v,
            one_minus_speed: self.one_minus_speed(t),
            clock: self.proper_time(t) - v.dot(r),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hyperbolic_motion_matches_its_closed_form() {
        // From rest, α = 0.5 along x: x = (√(1 + α²t²) − 1)/α, β = αt/√(1 + α²t²),
        // τ = asinh(αt)/α.
        let h = Hyperbolic::new(
            DVec3::ZERO,
            DVec3::new(0.5, 0.0, 0.0),
            Beta::new(DVec3::ZERO).unwrap(),
        )
        .unwrap();
        for t in [0.0, 0.3, 2.0, 40.0] {
            let p = h.point(DVec3::ZERO, t);
            let a: f64 = 0.5;
            let at = a * t;
            assert!((p.position.x - ((1.0 + at * at).sqrt() - 1.0) / a).abs() < 1e-12 * (1.0 + t));
            assert!((p.velocity.x - at / (1.0 + at * at).sqrt()).abs() < 1e-14);
            assert!((p.clock - at.asinh() / a).abs() < 1e-12 * (1.0 + t));
        }
        // A point 1 ahead has proper acceleration 1/(2 + 1) = 1/3 and keeps its proper distance.
        let p = h.point(DVec3::new(1.0, 0.0, 0.0), 0.0);
        assert!((p.position.x - 1.0).abs() < 1e-14);
    }

    #[test]
    fn world_time_at_proper_time_inverts_the_reference_clock() {
        // From rest at α = 0.5: t = sinh(ατ)/α (the closed form), and every kind's clock read at
        // the world time found is τ again.
        let from_rest =
            Hyperbolic::new(DVec3::ZERO, DVec3::new(0.5, 0.0, 0.0), Beta::ZERO).unwrap();
        for tau in [0.0, 0.3, 2.0, 9.0] {
            let t = from_rest.world_time_at_proper_time(tau);
            let exact = (0.5 * tau).sinh() / 0.5;
            assert!(
                (t - exact).abs() <= 1e-12 * (1.0 + exact),
                "τ = {tau}: {t} vs {exact}"
            );
        }
        let start = Beta::new(DVec3::new(0.0, -0.6, 0.0)).unwrap();
        let keys: Vec<(f64, DVec3)> = (0..9)
            .map(|i| {
                let t = f64::from(i) - 3.0;
                (t, DVec3::new(0.4 * t + 0.02 * t * t, 0.1 * t, 0.0))
            })
            .collect();
        let motions = [
            Motion::Inertial(Inertial {
                origin: DVec3::ONE,
                beta: Beta::new(DVec3::new(0.0, 0.8, 0.0)).unwrap(),
            }),
            Motion::Accelerated(
                Hyperbolic::new(DVec3::ZERO, DVec3::new(0.0, 2.0, 0.0), start).unwrap(),
            ),
            Motion::Keyframes(Keyframed::new(&keys).unwrap()),
        ];
        for m in &motions {
            for tau in [-2.5, -0.1, 0.0, 0.7, 3.0, 40.0] {
                let t = m.world_time_at_proper_time(tau);
                let clock = m.point(DVec3::ZERO, t, true).clock;
                assert!(
                    (clock - tau).abs() <= 1e-12 * (1.0 + tau.abs()),
                    "{m:?} τ = {tau}: clock {clock} at t = {t}"
                );
            }
        }
    }

    #[test]
    fn rest_offset_inverts_point() {
        let r = DVec3::new(0.3, -0.7, 1.9);
        let motions = [
            Motion::Accelerated(
                Hyperbolic::new(
                    DVec3::new(1.0, 2.0, 3.0),
                    DVec3::new(0.0, 0.0, -0.2),
                    Beta::ZERO,
                )
                .unwrap(),
            ),
            Motion::Accelerated(
                Hyperbolic::new(
                    DVec3::ZERO,
                    DVec3::new(0.1, 0.0, 0.0),
                    Beta::new(DVec3::new(0.6, 0.0, 0.0)).unwrap(),
                )
                .unwrap(),
            ),
            Motion::Keyframes(
                Keyframed::new(&[
                    (-5.0, DVec3::ZERO),
                    (0.0, DVec3::new(2.0, 0.5, 0.0)),
                    (4.0, DVec3::new(4.0, 3.0, -1.0)),
                ])
                .unwrap(),
            ),
        ];
        for m in &motions {
            for t in [-3.0, 0.0, 0.5, 7.0] {
                for contraction in [true, false] {
                    let x = m.point(r, t, contraction).position;
                    let back = m.rest_offset(x, t, contraction).unwrap();
                    assert!((back - r).length() < 1e-9, "{m:?} t = {t}: {back} vs {r}");
                }
            }
        }
    }

    #[test]
    fn start_velocity_shifts_along_the_hyperbola() {
        let beta = Beta::new(DVec3::new(0.6, 0.0, 0.0)).unwrap();
        let h =
            Hyperbolic::new(DVec3::new(1.0, 2.0, 3.0), DVec3::new(0.2, 0.0, 0.0), beta).unwrap();
        let p = h.point(DVec3::ZERO, 0.0);
        assert!((p.position - DVec3::new(1.0, 2.0, 3.0)).length() < 1e-14);
        assert!((p.velocity.x - 0.6).abs() < 1e-14);
        assert!(p.clock.abs() < 1e-14);
        assert_eq!(
            Hyperbolic::new(DVec3::ZERO, DVec3::X, Beta::new(DVec3::Y * 0.5).unwrap()),
            Err(MotionError::NotParallel)
        );
    }

    #[test]
    fn keys_on_an_inertial_path_reproduce_it() {
        let v = DVec3::new(0.5, -0.3, 0.2);
        let keys: Vec<(f64, DVec3)> = [-3.0, -1.0, 0.5, 2.0, 7.0]
            .iter()
            .map(|&t| (t, DVec3::new(1.0, 2.0, 3.0) + v * t))
            .collect();
        let k = Keyframed::new(&keys).unwrap();
        let gamma = 1.0 / (1.0 - v.length_squared()).sqrt();
        for t in [-5.0, -2.0, 0.0, 1.3, 6.9, 9.0] {
            assert!((k.position(t) - (DVec3::new(1.0, 2.0, 3.0) + v * t)).length() < 1e-12);
            assert!((k.velocity(t) - v).length() < 1e-12);
            assert!((k.proper_time(t) - t / gamma).abs() < 1e-12);
        }
    }

    #[test]
    fn superluminal_keys_are_refused_with_their_time() {
        let keys = [
            (0.0, DVec3::ZERO),
            (1.0, DVec3::new(0.5, 0.0, 0.0)),
            (2.0, DVec3::new(2.0, 0.0, 0.0)),
        ];
        match Keyframed::new(&keys) {
            Err(MotionError::Superluminal { time, speed }) => {
                assert!(
                    speed >= 1.0 && (1.0..=2.0).contains(&time),
                    "{time} {speed}"
                );
            }
            other => panic!("{other:?}"),
        }
        assert!(matches!(
            Keyframed::new(&[(1.0, DVec3::ZERO), (1.0, DVec3::X)]),
            Err(MotionError::BadKeys(_))
        ));
    }
}
