//! The observer on its world line: where and when each frame is seen from, and the boost into
//! the observer's instantaneous rest frame.

use crate::kinematics::{Beta, Boost, Event, Motion};
use glam::DVec3;

/// The observer's world line.
#[derive(Debug, Clone)]
pub struct ObserverPlan {
    /// World line of the observer's camera (its clock reads 0 at world time 0).
    pub world_line: Motion,
    /// The non-relativistic rest view ([`Plan::rest_view`](super::Plan::rest_view)): world positions at the world time of
    /// the observation, no boost, no light delay, D = 1.
    pub galilean: bool,
}

impl ObserverPlan {
    /// The observer when its clock reads `tau` (internal units): the event on its world line,
    /// its velocity there and the boost into its instantaneous rest frame (identity in the rest
    /// view).
    pub fn at(&self, tau: f64) -> Observation {
        let t = self.world_line.world_time_at_proper_time(tau);
        let p = self.world_line.point(DVec3::ZERO, t, true);
        let beta = if self.galilean {
            Beta::ZERO
        } else {
            p.beta().expect("the observer's world line stays below c")
        };
        Observation {
            event: Event::new(t, p.position),
            beta,
            boost: Boost::new(beta),
            galilean: self.galilean,
        }
    }
}

/// The observer at one observation: where and when it looks, how fast it moves there, and the
/// boost into its instantaneous rest frame, in which the frame is seen.
#[derive(Debug, Clone, Copy)]
pub struct Observation {
    /// The observation event, world frame (internal units).
    pub event: Event,
    /// The observer's velocity there.
    pub beta: Beta,
    /// Boost from the world frame into the observer's instantaneous rest frame.
    pub boost: Boost,
    /// The rest view ([`ObserverPlan::galilean`]).
    pub galilean: bool,
}
