//! The apparent data of a point on a general world line (accelerated, keyframed): the bracketed
//! light-cone solve, or the closed form on the hyperbola.

use super::{ObjectPlan, Observation};
use crate::kinematics::Event;
use glam::DVec3;

/// The apparent data of rest point `r` of an object on a general world line
/// ([`crate::kinematics::Motion`]) seen at world event `e_o`, by the bracketed light-cone solve
/// ([`crate::lightcone::retarded_time`]); and whether the solve converged.
pub(super) fn apparent_general(
    obj: &ObjectPlan,
    observer: &Observation,
    r: DVec3,
    light_delay: bool,
) -> ((DVec3, f64, f64, f64), bool) {
    let e_o = observer.event;
    use crate::lightcone::{retarded_time, simultaneous_time, SolveStatus};
    let contraction = obj.contracted;
    if observer.galilean {
        let p = obj.motion.point(r, e_o.t, false);
        return ((p.position - e_o.x, 1.0, e_o.t, 0.0), true);
    }
    let world_line = |t: f64| {
        let p = obj.motion.point(r, t, contraction);
        (p.position, p.velocity)
    };
    let closed_form = match &obj.motion {
        crate::kinematics::Motion::Accelerated(h) if light_delay && contraction => {
            crate::lightcone::hyperbolic_retarded_time(h, r, e_o)
        }
        _ => None,
    };
    let solution = if let Some(t) = closed_form {
        crate::lightcone::Solution {
            t,
            status: SolveStatus::Converged,
            iterations: 0,
        }
    } else if light_delay {
        retarded_time(e_o, world_line)
    } else {
        simultaneous_time(e_o, observer.beta, world_line)
    };
    let p = obj.motion.point(r, solution.t, contraction);
    let d = p.position - e_o.x;
    let rel = observer.boost.apply(Event::new(solution.t - e_o.t, d));
    let beta_o = observer.beta;
    let (doppler, ok) = match p.beta() {
        Some(b) => {
            let dist = d.length();
            let d_factor = if dist > 0.0 {
                let n = d / dist;
                observer.boost.lorentz_factor() * beta_o.one_plus_dot_unit(n)
                    / (b.lorentz_factor() * b.one_plus_dot_unit(n))
            } else {
                observer.boost.lorentz_factor() / b.lorentz_factor()
            };
            (d_factor, solution.status == SolveStatus::Converged)
        }
        None => (0.0, false),
    };
    let light = if light_delay { rel.x.length() } else { 0.0 };
    ((rel.x, doppler, p.clock, light), ok)
}
