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

use crate::kinematics::{Beta, Boost, Event};
use glam::DVec3;

/// Δt = t_e − t_o ≤ 0 for an inertial vertex with velocity `beta` that is at offset `p` from
/// the observation point at the observation time (both in the same frame, c = 1).
///
/// Closed form, exact up to rounding: no iteration, no failure mode. `p = 0` gives 0.
pub fn retarded_offset(p: DVec3, beta: Beta) -> f64 {
    let p2 = p.length_squared();
    if p2 == 0.0 {
        return 0.0;
    }
    let b = p.dot(beta.vector());
    let one_minus_b2 = beta.one_minus_speed_squared();
    let s = (b * b + one_minus_b2 * p2).sqrt();
    if b >= 0.0 {
        -p2 / (b + s)
    } else {
        (b - s) / one_minus_b2
    }
}

/// Δt for the measured (simultaneous) picture instead of the seen one: the event on the vertex's
/// world line that is simultaneous with the observation event in the frame of an observer moving
/// with `observer_beta`: (Δt − β_o·(P + βΔt)) = 0, so Δt = β_o·P / (1 − β_o·β).
pub fn simultaneous_offset(p: DVec3, beta: Beta, observer_beta: Beta) -> f64 {
    let bo = observer_beta.vector();
    bo.dot(p) / (1.0 - bo.dot(beta.vector()))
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
}
