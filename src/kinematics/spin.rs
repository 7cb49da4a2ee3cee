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

use super::{Beta, Boost, Event};
use glam::{DMat3, DVec3};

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

/// A spinning body on an inertial world line: the origin at `origin` at world time 0 with
/// velocity `beta`, turning with `spin` in its rest frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpinningBody {
    /// Where the origin is at world time 0 (internal units).
    pub origin: DVec3,
    /// The origin's velocity.
    pub beta: Beta,
    /// The rotation in the origin's rest frame.
    pub spin: Spin,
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

    /// The world state of the point at rest offset `r` at origin proper time `t_rest`.
    pub fn state_at_rest_time(&self, r: DVec3, t_rest: f64) -> SpinState {
        let x = self.spin.position(r, t_rest);
        let v = self.spin.velocity(x);
        let back = self.boost().inverse();
        let e = back.apply(Event::new(t_rest, x));
        // The 4-velocity γ′(1, v) boosted back: the direction of (1, v) is all that matters.
        let u = back.apply(Event::new(1.0, v));
        let speed2 = v.length_squared();
        SpinState {
            event: Event::new(e.t, e.x + self.origin),
            velocity: u.x / u.t,
            clock: t_rest * ((1.0 - speed2.sqrt()) * (1.0 + speed2.sqrt())).sqrt(),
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
            spin: Spin {
                axis: DVec3::Z,
                omega: -v / radius,
                phase: 0.0,
            },
        };
        // Body point (R, 0, 0) is at the bottom (0, −R, 0) when ω t + φ = −π/2.
        let t = -std::f64::consts::FRAC_PI_2 / body.spin.omega;
        let s = body.state_at_rest_time(DVec3::new(radius, 0.0, 0.0), t);
        assert!(s.velocity.length() < 1e-15, "{:?}", s.velocity);
        // The top moves at (v + v)/(1 + v²) (relativistic velocity addition), along x.
        let top = body.state_at_rest_time(DVec3::new(radius, 0.0, 0.0), -t);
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
}
