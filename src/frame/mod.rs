//! Per-object planning and per-frame apparent geometry.
//!
//! [`Plan::try_new`] validates the meshes against the scene and does the once-per-object work: rest-frame offsets r (scale, then XYZ-Euler
//! rotation), the Lorentz-contracted world-frame offsets r⊥ + r∥/γ, the clock offsets −β·r, and
//! the decision of which stages run. [`Plan::frame`] then produces, for frame k observed at
//! observer proper time τ_k, every vertex's apparent position in the observer frame together
//! with
//!
//! * the Doppler factor D = ν_obs/ν_emit = (k·U_obs)/(k·U_emit)
//!   = γ_o (1 + β_o·n̂) / (γ (1 + β·n̂)), n̂ the world-frame unit vector from the observer
//!   towards the *emission* position, both brackets in the cancellation-free form of
//!   [`Beta::one_plus_dot_unit`](crate::kinematics::Beta::one_plus_dot_unit);
//! * the object's clock reading at emission, the rest-frame time of the emission event,
//!   t_e/γ − β·r (clocks synchronised in the rest frame, reading 0 at the origin at world time 0);
//! * the light travel time from emission to observation in the observer frame, |x'|/c.
//!
//! The observation event E_o is where the observer's clock reads τ_k on its world line
//! ([`ObserverPlan::at`]): E_o = (γ_o c τ_k, x_o(γ_o c τ_k)) for an inertial observer; on an
//! accelerated or keyframed world line ([`crate::kinematics::Motion`]) the event where its proper
//! time is τ_k, with β_o its velocity there. The emission event is found in the world frame
//! ([`crate::lightcone`]); the displacement from E_o to it is boosted into the observer's
//! instantaneous rest frame with the full Lorentz boost of β_o, which puts the observer at the
//! origin with axes parallel to the world axes (the momentarily comoving frame of an accelerated
//! observer: Misner, Thorne & Wheeler, *Gravitation*, ch. 6). An object whose velocity equals an
//! inertial observer's is static in the observer frame: its geometry and D are computed once and
//! only its clock advances per frame.
//!
//! D is computed whenever geometry is (it is data attached to every vertex); the `doppler` and
//! `searchlight` effects govern only what it does to colour ([`crate::shading`]).
//!
//! After the original vertices, moving objects are refined ([`crate::subdivision`]) with the
//! apparent mapping of this frame; added vertices carry interpolated rest-frame data and go
//! through the same light-cone solve, and their colour is the interpolation of the corners'
//! colours seen with the new vertex's own D (colour is linear in the rest-frame data at fixed D).
//! Frames reuse their buffers ([`Plan::frame_into`]); what cannot change between frames is
//! shared, not copied.

mod colour;
mod general;
mod kernel;
mod lighting;
mod object;
mod observer;
mod output;
mod plan;
mod refine;
mod solve;
mod spin;
#[cfg(test)]
mod tests;

pub use lighting::{emission_event, LightField, Own, ShadowMask, SHADOW_OFFSET};
pub use object::{ObjectPlan, ObjectStages};
pub use observer::{Observation, ObserverPlan};
pub use output::{
    F32Vertices, Frame, FrameOutputs, ObjectFrame, PositionBounds, StageTimes, SubdivisionReport,
};
pub use plan::{Plan, PlanError, PlanOptions};

use glam::DVec3;
use std::sync::Arc;

/// Meshes larger than this are processed in parallel chunks of this many vertices.
pub(crate) const PARALLEL_CHUNK: usize = 4096;

/// Per-vertex colours shared between frames.
pub(crate) type SharedColors = Arc<Vec<DVec3>>;

/// A buffer of `n` values to overwrite: the shared one if nothing else holds it, else a new one.
pub(crate) fn reuse<T: Clone + Default>(buffer: &mut Arc<Vec<T>>, n: usize) -> &mut Vec<T> {
    if Arc::get_mut(buffer).is_none() {
        *buffer = Arc::new(Vec::new());
    }
    let v = Arc::get_mut(buffer).expect("unique after replacement");
    v.resize(n, T::default());
    v
}
