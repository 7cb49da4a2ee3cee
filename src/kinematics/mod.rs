//! Special-relativistic kinematics: validated velocities, Lorentz boosts, inertial world lines.
//!
//! Units have c = 1. An event is `(t, x)`; a boost into the frame moving with velocity β is the
//! standard pure Lorentz transformation (e.g. Jackson, *Classical Electrodynamics*, 3rd ed.,
//! eq. 11.19):
//!
//! ```text
//! t' = γ (t − β·x)
//! x' = x + [ γ²/(γ+1) (β·x) − γ t ] β          γ = 1/√((1−|β|)(1+|β|))
//! ```
//!
//! The factor γ²/(γ+1) equals (γ−1)/β² without its 0/0 at β = 0, and 1 − β² is formed as
//! (1 − |β|)(1 + |β|) so that γ stays accurate for |β| = 1 − 10⁻¹².
//!
//! Boosts are never composed by adding velocities or multiplying contractions: composition is done
//! on 4×4 matrices ([`LorentzMatrix`]), which carries the Thomas–Wigner rotation of two
//! non-collinear boosts.

use glam::{DMat3, DMat4, DVec3, DVec4};
use std::fmt;

/// Why a velocity was rejected by [`Beta::new`].
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum BetaError {
    /// A component is NaN or infinite.
    #[error("velocity has a non-finite component ({0:?})")]
    NotFinite([f64; 3]),
    /// |β| ≥ 1: the speed of light or faster.
    #[error("speed |β| = {speed} is not below the speed of light (|β| must be < 1)")]
    NotSubluminal {
        /// The offending speed |β|.
        speed: f64,
    },
}

/// A velocity as a fraction of the speed of light, guaranteed finite with |β| < 1.
#[derive(Clone, Copy, PartialEq)]
pub struct Beta {
    vector: DVec3,
    speed: f64,
    /// 1 − |β|, kept separately because it carries the precision near c.
    one_minus_speed: f64,
}

impl fmt::Debug for Beta {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "Beta({:?}, |β| = {})",
            self.vector.to_array(),
            self.speed
        )
    }
}

impl Default for Beta {
    /// At rest.
    fn default() -> Beta {
        Beta::ZERO
    }
}

impl Beta {
    /// At rest.
    pub const ZERO: Beta = Beta {
        vector: DVec3::ZERO,
        speed: 0.0,
        one_minus_speed: 1.0,
    };

    /// Validates a velocity given in units of c.
    ///
    /// # Errors
    /// [`BetaError::NotFinite`] for NaN or infinite components, [`BetaError::NotSubluminal`]
    /// for |β| ≥ 1.
    pub fn new(vector: DVec3) -> Result<Beta, BetaError> {
        if !vector.is_finite() {
            return Err(BetaError::NotFinite(vector.to_array()));
        }
        let speed = vector.length();
        if speed >= 1.0 {
            return Err(BetaError::NotSubluminal { speed });
        }
        Ok(Beta {
            vector,
            speed,
            one_minus_speed: 1.0 - speed,
        })
    }

    /// A velocity whose 1 − |β| is known more precisely than `1 − |vector|` can be formed (near c,
    /// where |β| rounds to within a few ulps of 1): `one_minus_speed` is kept as given and is
    /// what [`Beta::lorentz_factor`] and [`Beta::one_plus_dot_unit`] use.
    ///
    /// # Errors
    /// As [`Beta::new`], and [`BetaError::NotSubluminal`] when `one_minus_speed` is not in
    /// (0, 1].
    pub fn with_one_minus_speed(vector: DVec3, one_minus_speed: f64) -> Result<Beta, BetaError> {
        if !vector.is_finite() {
            return Err(BetaError::NotFinite(vector.to_array()));
        }
        if !(one_minus_speed > 0.0 && one_minus_speed <= 1.0) {
            return Err(BetaError::NotSubluminal {
                speed: 1.0 - one_minus_speed,
            });
        }
        let b = match Beta::new(vector) {
            Ok(b) => b,
            // |vector| rounded up to 1 although the speed is below it: keep the direction.
            Err(_) => {
                let speed = 1.0 - one_minus_speed;
                Beta {
                    vector: vector.normalize_or_zero() * speed,
                    speed,
                    one_minus_speed,
                }
            }
        };
        Ok(Beta {
            one_minus_speed,
            ..b
        })
    }

    /// The β vector.
    pub fn vector(&self) -> DVec3 {
        self.vector
    }

    /// |β|.
    pub fn speed(&self) -> f64 {
        self.speed
    }

    /// 1 − |β|, exact to the rounding of |β|.
    pub fn one_minus_speed(&self) -> f64 {
        self.one_minus_speed
    }

    /// 1 − β², formed as (1 − |β|)(1 + |β|) to avoid cancellation near c.
    pub fn one_minus_speed_squared(&self) -> f64 {
        self.one_minus_speed * (1.0 + self.speed)
    }

    /// The Lorentz factor γ = 1/√(1 − β²).
    pub fn lorentz_factor(&self) -> f64 {
        1.0 / self.one_minus_speed_squared().sqrt()
    }

    /// Unit vector along β, or zero at rest.
    pub fn direction(&self) -> DVec3 {
        if self.speed > 0.0 {
            self.vector / self.speed
        } else {
            DVec3::ZERO
        }
    }

    /// True when exactly at rest.
    pub fn is_zero(&self) -> bool {
        self.speed == 0.0
    }

    /// The opposite velocity −β.
    pub fn reversed(&self) -> Beta {
        Beta {
            vector: -self.vector,
            ..*self
        }
    }

    /// 1 + β·n̂ for a unit vector n̂, in the cancellation-free form
    /// (1 − |β|) + |β|·|β̂ + n̂|²/2, accurate when n̂ ≈ −β̂ and |β| → 1.
    ///
    /// This is the denominator of the Doppler factor for a source moving with β seen in
    /// direction n̂ (see DESIGN §2); it stays accurate down to ≈ (1 − |β|), i.e. up to D ≈ 2γ.
    pub fn one_plus_dot_unit(&self, unit: DVec3) -> f64 {
        if self.speed == 0.0 {
            return 1.0;
        }
        let s = self.direction() + unit;
        self.one_minus_speed + 0.5 * self.speed * s.length_squared()
    }
}

pub mod morph;
pub mod spin;
pub mod worldline;
pub use morph::MorphWeights;
pub use spin::{BodyPoint, RotationKeys, RotationKeysError, Spin, SpinState, SpinningBody, Turn};
pub use worldline::{Hyperbolic, Keyframed, Motion, MotionError, PointState, PARALLEL_TOLERANCE};

/// A light ray traced backwards, seen from another frame: a photon that arrives travelling along
/// −n̂ with energy 1 in frame F (so the backward ray leaves along n̂) has, in the frame F′ moving
/// with β relative to F, the energy γ(1 + β·n̂) and arrives along −û with
///
/// û = (n̂⊥/γ + β̂ (β̂·n̂ + |β|)) / (1 + β·n̂)
///
/// (the aberration of light, e.g. Rindler, *Relativity: Special, General and Cosmological*,
/// 2nd ed., §4.3). Returns (û, γ(1 + β·n̂)). Both brackets are computed without cancellation,
/// 1 + β·n̂ by [`Beta::one_plus_dot_unit`] and β̂·n̂ + |β| as |β̂ + n̂|²/2 − (1 − |β|), so the
/// result stays accurate for n̂ ≈ −β̂ and |β| → 1.
pub fn aberrate_backward(n: DVec3, beta: Beta) -> (DVec3, f64) {
    if beta.is_zero() {
        return (n, 1.0);
    }
    let b = beta.direction();
    let one_plus = beta.one_plus_dot_unit(n);
    let parallel = 0.5 * (b + n).length_squared() - beta.one_minus_speed();
    let perpendicular = n - b * b.dot(n);
    let u = (perpendicular / beta.lorentz_factor() + b * parallel) / one_plus;
    (u.normalize(), beta.lorentz_factor() * one_plus)
}

/// A spacetime event `(t, x)` in units with c = 1.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Event {
    /// Time coordinate (length units, c = 1).
    pub t: f64,
    /// Spatial position.
    pub x: DVec3,
}

impl Event {
    /// The event at time `t` and position `x`.
    pub const fn new(t: f64, x: DVec3) -> Event {
        Event { t, x }
    }

    /// As a 4-vector `(t, x, y, z)`.
    pub fn to_vec4(self) -> DVec4 {
        DVec4::new(self.t, self.x.x, self.x.y, self.x.z)
    }

    /// From a 4-vector `(t, x, y, z)`.
    pub fn from_vec4(v: DVec4) -> Event {
        Event::new(v.x, DVec3::new(v.y, v.z, v.w))
    }

    /// Component-wise difference `self − other` (a displacement 4-vector).
    pub fn minus(self, other: Event) -> Event {
        Event::new(self.t - other.t, self.x - other.x)
    }

    /// Minkowski interval t² − |x|² of this event taken as a displacement (signature + − − −).
    pub fn interval(self) -> f64 {
        self.t * self.t - self.x.length_squared()
    }
}

/// A pure Lorentz boost into the frame that moves with velocity β (axes kept parallel).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Boost {
    beta: Beta,
    gamma: f64,
    /// γ²/(γ+1) = (γ−1)/β², the coefficient of the longitudinal term.
    longitudinal: f64,
}

impl Boost {
    /// The identity boost.
    pub const IDENTITY: Boost = Boost {
        beta: Beta::ZERO,
        gamma: 1.0,
        longitudinal: 0.5,
    };

    /// The boost into the rest frame of something moving with `beta`.
    pub fn new(beta: Beta) -> Boost {
        let gamma = beta.lorentz_factor();
        Boost {
            beta,
            gamma,
            longitudinal: gamma * gamma / (gamma + 1.0),
        }
    }

    /// The velocity this boost goes to.
    pub fn beta(&self) -> Beta {
        self.beta
    }

    /// γ of the boost.
    pub fn lorentz_factor(&self) -> f64 {
        self.gamma
    }

    /// γ²/(γ+1) = (γ−1)/β², the coefficient of the longitudinal term in [`Boost::apply`].
    pub fn longitudinal(&self) -> f64 {
        self.longitudinal
    }

    /// The inverse boost (velocity −β).
    pub fn inverse(&self) -> Boost {
        Boost {
            beta: self.beta.reversed(),
            ..*self
        }
    }

    /// Transforms an event (or displacement 4-vector) into the boosted frame.
    pub fn apply(&self, e: Event) -> Event {
        if self.beta.is_zero() {
            return e;
        }
        let b = self.beta.vector();
        let bx = b.dot(e.x);
        Event::new(
            self.gamma * (e.t - bx),
            e.x + (self.longitudinal * bx - self.gamma * e.t) * b,
        )
    }

    /// The 4×4 matrix Λ with rows/columns ordered (t, x, y, z): Λ⁰₀ = γ, Λ⁰ᵢ = −γβᵢ,
    /// Λⁱⱼ = δᵢⱼ + (γ−1)βᵢβⱼ/β².
    pub fn matrix(&self) -> LorentzMatrix {
        let b = self.beta.vector().to_array();
        let g = self.gamma;
        let mut m = [[0.0f64; 4]; 4];
        m[0][0] = g;
        for i in 0..3 {
            m[0][i + 1] = -g * b[i];
            m[i + 1][0] = -g * b[i];
            for j in 0..3 {
                m[i + 1][j + 1] = if i == j { 1.0 } else { 0.0 } + self.longitudinal * b[i] * b[j];
            }
        }
        LorentzMatrix::from_rows(m)
    }
}

/// A general (homogeneous) Lorentz transformation as a 4×4 matrix acting on `(t, x, y, z)`.
///
/// Products of boosts are Lorentz matrices but in general not pure boosts; [`Self::decompose`]
/// splits one into a boost followed by a spatial rotation (the Wigner rotation).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LorentzMatrix(pub DMat4);

impl LorentzMatrix {
    /// From rows `m[row][column]`.
    pub fn from_rows(m: [[f64; 4]; 4]) -> LorentzMatrix {
        // glam matrices are column-major.
        LorentzMatrix(DMat4::from_cols_array_2d(&m).transpose())
    }

    /// Entry at `(row, column)`.
    pub fn entry(&self, row: usize, column: usize) -> f64 {
        self.0.col(column)[row]
    }

    /// `self · other`: apply `other` first, then `self`.
    pub fn then_after(&self, other: &LorentzMatrix) -> LorentzMatrix {
        LorentzMatrix(self.0 * other.0)
    }

    /// Applies the matrix to an event.
    pub fn apply(&self, e: Event) -> Event {
        Event::from_vec4(self.0 * e.to_vec4())
    }

    /// Splits Λ = R · B(β): first the pure boost to velocity β (the velocity of the new frame's
    /// origin measured in the old frame), then the spatial rotation R. Returns (β, R).
    pub fn decompose(&self) -> Result<(Beta, DMat3), BetaError> {
        // The new frame's time axis, expressed in the old frame, is the first column of Λ⁻¹; for
        // a Lorentz matrix Λ⁻¹ = ηΛᵀη, whose first column is (Λ⁰₀, −Λ⁰ᵢ).
        let g = self.entry(0, 0);
        let beta = Beta::new(DVec3::new(
            -self.entry(0, 1) / g,
            -self.entry(0, 2) / g,
            -self.entry(0, 3) / g,
        ))?;
        let rest = self.then_after(&Boost::new(beta).inverse().matrix());
        let r = DMat3::from_cols(
            DVec3::new(rest.entry(1, 1), rest.entry(2, 1), rest.entry(3, 1)),
            DVec3::new(rest.entry(1, 2), rest.entry(2, 2), rest.entry(3, 2)),
            DVec3::new(rest.entry(1, 3), rest.entry(2, 3), rest.entry(3, 3)),
        );
        Ok((beta, r))
    }
}

/// An inertial world line: position `origin + β t` (c = 1), the object's clock reading 0 at its
/// origin at world time 0.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Inertial {
    /// Position at world time 0.
    pub origin: DVec3,
    /// Velocity.
    pub beta: Beta,
}

impl Inertial {
    /// Position at world time `t`.
    pub fn position(&self, t: f64) -> DVec3 {
        self.origin + self.beta.vector() * t
    }

    /// The event on the world line at world time `t`.
    pub fn event(&self, t: f64) -> Event {
        Event::new(t, self.position(t))
    }

    /// World time at which the clock travelling on this world line reads `tau` (t = γτ).
    pub fn world_time_at_proper_time(&self, tau: f64) -> f64 {
        self.beta.lorentz_factor() * tau
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rejects_light_speed_and_nan() {
        assert!(matches!(
            Beta::new(DVec3::new(1.0, 0.0, 0.0)),
            Err(BetaError::NotSubluminal { .. })
        ));
        assert!(matches!(
            Beta::new(DVec3::new(0.6, 0.8, 0.0)),
            Err(BetaError::NotSubluminal { .. })
        ));
        assert!(matches!(
            Beta::new(DVec3::new(f64::NAN, 0.0, 0.0)),
            Err(BetaError::NotFinite(_))
        ));
    }

    #[test]
    fn aberration_agrees_with_boosting_the_photon() {
        // The photon arriving along −n with energy 1 is the 4-vector (1, −n); boost it.
        for (b, n) in [
            (DVec3::new(0.6, 0.0, 0.0), DVec3::new(0.0, 0.0, -1.0)),
            (DVec3::new(0.3, -0.5, 0.7), DVec3::new(0.48, 0.6, 0.64)),
            (DVec3::new(-0.9, 0.1, 0.0), DVec3::new(-1.0, 0.0, 0.0)),
        ] {
            let beta = Beta::new(b).unwrap();
            let p = Boost::new(beta).apply(Event::new(1.0, -n));
            let (u, energy) = aberrate_backward(n, beta);
            assert!((energy - p.t).abs() < 1e-12, "{energy} vs {}", p.t);
            assert!((u + p.x / p.t).length() < 1e-12);
        }
        // Head-on at |β| = 1 − 1e-12: energy γ(1 − |β|) = √((1 − |β|)/(1 + |β|)) to full precision
        // (1 − |β| of the f64 speed, which is exact by Sterbenz' lemma).
        let speed = 1.0 - 1e-12;
        let e = 1.0 - speed;
        let beta = Beta::new(DVec3::new(speed, 0.0, 0.0)).unwrap();
        let (u, energy) = aberrate_backward(DVec3::new(-1.0, 0.0, 0.0), beta);
        let expected = (e / (2.0 - e)).sqrt();
        assert!(
            (energy / expected - 1.0).abs() < 1e-9,
            "{energy} vs {expected}"
        );
        assert!((u - DVec3::new(-1.0, 0.0, 0.0)).length() < 1e-12);
    }

    #[test]
    fn boost_preserves_interval() {
        let b = Boost::new(Beta::new(DVec3::new(0.3, -0.5, 0.7)).unwrap());
        let e = Event::new(1.7, DVec3::new(-2.0, 0.4, 3.0));
        let e2 = b.apply(e);
        assert!((e.interval() - e2.interval()).abs() < 1e-12);
        let back = b.inverse().apply(e2);
        assert!((back.t - e.t).abs() < 1e-12 && (back.x - e.x).length() < 1e-12);
        let m = b.matrix().apply(e);
        assert!((m.t - e2.t).abs() < 1e-12 && (m.x - e2.x).length() < 1e-12);
    }
}
