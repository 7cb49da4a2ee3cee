//! The light-cone kernels of inertial objects: one vertex ([`apparent_vertex`]) and the same
//! algebra over lanes of vertices ([`InertialKernel`]), bit for bit.

use super::{F32Vertices, ObjectPlan, Observation, PositionBounds, PARALLEL_CHUNK};
use crate::kinematics::{Beta, Event};
use crate::lightcone::{
    retarded_offset, retarded_offset_of, simultaneous_offset, simultaneous_offset_of, Lanes,
};
use glam::DVec3;
use rayon::prelude::*;

/// One vertex's apparent data, internal units: (position in observer frame, D, clock, light time).
/// Inlined into the vertex loops, where what depends only on the object and the observation
/// (β̂, γ, the observer's boost) is computed once, not per vertex.
#[inline(always)]
pub(super) fn apparent_vertex(
    p: DVec3,
    clock_offset: f64,
    t_o: f64,
    beta: Beta,
    gamma: f64,
    observer: &Observation,
    light_delay: bool,
) -> (DVec3, f64, f64, f64) {
    if observer.galilean {
        // The rest view has no relativity: every clock shows the world time.
        return (p, 1.0, t_o, 0.0);
    }
    let (dt, d) = emission(p, beta, observer, light_delay);
    let x = seen_position(observer, dt, d);
    let doppler = seen_doppler(d, beta, gamma, observer);
    let light = if light_delay { x.length() } else { 0.0 };
    (x, doppler, (t_o + dt) / gamma + clock_offset, light)
}

/// The emission event of a point at contracted offset `p` from the observer (not the rest
/// view): Δt from the observation and the world-frame displacement d = p + βΔt.
#[inline(always)]
pub(super) fn emission(
    p: DVec3,
    beta: Beta,
    observer: &Observation,
    light_delay: bool,
) -> (f64, DVec3) {
    let dt = if light_delay {
        retarded_offset(p, beta)
    } else {
        simultaneous_offset(p, beta, observer.beta)
    };
    (dt, p + beta.vector() * dt)
}

/// Where the emission event (Δt, d) lies in the observer frame.
#[inline(always)]
pub(super) fn seen_position(observer: &Observation, dt: f64, d: DVec3) -> DVec3 {
    observer.boost.apply(Event::new(dt, d)).x
}

/// D of light emitted at world displacement `d` from the observation by a point moving with β.
#[inline(always)]
pub(super) fn seen_doppler(d: DVec3, beta: Beta, gamma: f64, observer: &Observation) -> f64 {
    let dist = d.length();
    if dist > 0.0 {
        let n = d / dist;
        observer.boost.lorentz_factor() * observer.beta.one_plus_dot_unit(n)
            / (gamma * beta.one_plus_dot_unit(n))
    } else {
        observer.boost.lorentz_factor() / gamma
    }
}

/// Vertices per block of [`InertialKernel`].
pub(super) const LANES: usize = 8;

/// [`apparent_vertex`] for the original vertices of an inertial object, taken [`LANES`] at a
/// time as structure-of-arrays blocks so that the compiler keeps a block in vector registers
/// (the divisions and square roots of several vertices in one instruction). Every operation is
/// the scalar one, in the same order, so every result is the same bit for bit (tested against
/// [`apparent_vertex`]).
pub(super) struct InertialKernel {
    /// Offset of the object origin from the observer at the observation time.
    pub(super) base: DVec3,
    /// Contraction axis β̂ and its coefficient 1 − 1/γ (0 without contraction).
    pub(super) axis: DVec3,
    pub(super) axis_k: f64,
    /// The object's β, |β|/2, 1 − |β|, 1 − β², γ.
    pub(super) beta: DVec3,
    pub(super) beta_dir: DVec3,
    pub(super) beta_half_speed: f64,
    pub(super) beta_one_minus_speed: f64,
    pub(super) beta_moving: bool,
    pub(super) one_minus_b2: f64,
    pub(super) gamma: f64,
    /// The observer's β (for D) and the boost into its frame (for positions).
    pub(super) observer_beta: DVec3,
    pub(super) observer_dir: DVec3,
    pub(super) observer_half_speed: f64,
    pub(super) observer_one_minus_speed: f64,
    pub(super) observer_moving: bool,
    pub(super) boosted: bool,
    pub(super) boost_beta: DVec3,
    pub(super) boost_gamma: f64,
    pub(super) boost_longitudinal: f64,
    /// 1 − β_o·β, the denominator of [`simultaneous_offset`].
    pub(super) simultaneous_denominator: f64,
    pub(super) t_o: f64,
    pub(super) c: f64,
}

impl InertialKernel {
    pub(super) fn new(obj: &ObjectPlan, observer: &Observation, c: f64) -> InertialKernel {
        let (axis, axis_k) = obj.contraction_axis;
        let (beta, beta_o) = (obj.beta, observer.beta);
        InertialKernel {
            base: obj.origin + beta.vector() * observer.event.t - observer.event.x,
            axis,
            axis_k,
            beta: beta.vector(),
            beta_dir: beta.direction(),
            beta_half_speed: 0.5 * beta.speed(),
            beta_one_minus_speed: beta.one_minus_speed(),
            beta_moving: !beta.is_zero(),
            one_minus_b2: beta.one_minus_speed_squared(),
            gamma: obj.gamma,
            observer_beta: beta_o.vector(),
            observer_dir: beta_o.direction(),
            observer_half_speed: 0.5 * beta_o.speed(),
            observer_one_minus_speed: beta_o.one_minus_speed(),
            observer_moving: !beta_o.is_zero(),
            boosted: !observer.boost.beta().is_zero(),
            boost_beta: observer.boost.beta().vector(),
            boost_gamma: observer.boost.lorentz_factor(),
            boost_longitudinal: observer.boost.longitudinal(),
            simultaneous_denominator: 1.0 - beta_o.vector().dot(beta.vector()),
            t_o: observer.event.t,
            c,
        }
    }

    /// Fills `pos`, `dop`, `clk` and `lt` for the vertices `rest` (all of equal length): what
    /// [`compute_object`] stores, the clock and light time divided by c. Returns their bounds.
    ///
    /// With `f32_out`, also its f32 copies (every value `x as f32`), and the first vertex (index
    /// into `rest`) whose (D, clock, light time) is not finite in f32, with that value; without
    /// `rel`, only the copies of those.
    pub(super) fn fill(
        &self,
        light_delay: bool,
        rest: &[DVec3],
        pos: &mut [DVec3],
        rel: Option<Relativity<'_>>,
        f32_out: Option<F32Out<'_>>,
    ) -> (PositionBounds, Option<(usize, f64)>) {
        match (light_delay, self.boosted) {
            (true, true) => self.fill_as::<true, true>(rest, pos, rel, f32_out),
            (true, false) => self.fill_as::<true, false>(rest, pos, rel, f32_out),
            (false, true) => self.fill_as::<false, true>(rest, pos, rel, f32_out),
            (false, false) => self.fill_as::<false, false>(rest, pos, rel, f32_out),
        }
    }

    pub(super) fn fill_as<const DELAY: bool, const BOOSTED: bool>(
        &self,
        rest: &[DVec3],
        pos: &mut [DVec3],
        mut rel: Option<Relativity<'_>>,
        mut f32_out: Option<F32Out<'_>>,
    ) -> (PositionBounds, Option<(usize, f64)>) {
        let mut problem = None;
        let mut bounds = PositionBounds::default();
        let mut start = 0;
        while start < rest.len() {
            let m = LANES.min(rest.len() - start);
            let mut block = [DVec3::ZERO; LANES];
            if m == LANES {
                block.copy_from_slice(&rest[start..start + LANES]);
            } else {
                block[..m].copy_from_slice(&rest[start..start + m]);
            }
            let mut v = self.block::<DELAY, BOOSTED>(&block);
            if self.c != 1.0 {
                // Divided only where it is not by one (exactly the same then).
                for l in 0..m {
                    (v.clock[l], v.light[l]) = (v.clock[l] / self.c, v.light[l] / self.c);
                }
            }
            for l in 0..m {
                let x = DVec3::new(v.x[l], v.y[l], v.z[l]);
                pos[start + l] = x;
                bounds = bounds.with(x);
            }
            if let Some(Relativity { dop, clk, lt }) = rel.as_mut() {
                for l in 0..m {
                    (dop[start + l], clk[start + l], lt[start + l]) =
                        (v.doppler[l], v.clock[l], v.light[l]);
                }
            }
            if let Some(out) = f32_out.as_mut() {
                for l in 0..m {
                    let i = start + l;
                    out.position[i] = [v.x[l], v.y[l], v.z[l]].map(|x| x as f32);
                    let r64 = [v.doppler[l], v.clock[l], v.light[l]];
                    let r = r64.map(|x| x as f32);
                    if problem.is_none() {
                        problem = (0..3).find(|&c| !r[c].is_finite()).map(|c| (i, r64[c]));
                    }
                    out.relativity[i] = r;
                }
            }
            start += m;
        }
        (bounds, problem)
    }

    /// One block: [`apparent_vertex`] written stage by stage over the lanes (short loops
    /// over arrays, which the compiler turns into vector instructions).
    #[inline(always)]
    pub(super) fn block<const DELAY: bool, const BOOSTED: bool>(
        &self,
        rest: &[DVec3; LANES],
    ) -> Block {
        use std::array::from_fn;
        type L = [f64; LANES];
        let (a, b) = (self.axis, self.beta);
        let rx: L = from_fn(|l| rest[l].x);
        let ry: L = from_fn(|l| rest[l].y);
        let rz: L = from_fn(|l| rest[l].z);
        // p = base + (r − β̂ (r·β̂) k): the contracted offset from the observer.
        let s: L = from_fn(|l| (rx[l] * a.x + ry[l] * a.y + rz[l] * a.z) * self.axis_k);
        let px: L = from_fn(|l| self.base.x + (rx[l] - a.x * s[l]));
        let py: L = from_fn(|l| self.base.y + (ry[l] - a.y * s[l]));
        let pz: L = from_fn(|l| self.base.z + (rz[l] - a.z * s[l]));
        let p = [Lanes(px), Lanes(py), Lanes(pz)];
        let dt: L = if DELAY {
            retarded_offset_of(p, b, self.one_minus_b2).0
        } else {
            simultaneous_offset_of(p, self.observer_beta, self.simultaneous_denominator).0
        };
        let dx: L = from_fn(|l| px[l] + b.x * dt[l]);
        let dy: L = from_fn(|l| py[l] + b.y * dt[l]);
        let dz: L = from_fn(|l| pz[l] + b.z * dt[l]);
        let dist: L = from_fn(|l| (dx[l] * dx[l] + dy[l] * dy[l] + dz[l] * dz[l]).sqrt());
        let nx: L = from_fn(|l| dx[l] / dist[l]);
        let ny: L = from_fn(|l| dy[l] / dist[l]);
        let nz: L = from_fn(|l| dz[l] / dist[l]);
        // 1 + β·n̂ in the cancellation-free form of Beta::one_plus_dot_unit.
        let observer_term = one_plus_dot_lanes(
            self.observer_moving,
            self.observer_dir,
            self.observer_one_minus_speed,
            self.observer_half_speed,
            [&nx, &ny, &nz],
        );
        let object_term = one_plus_dot_lanes(
            self.beta_moving,
            self.beta_dir,
            self.beta_one_minus_speed,
            self.beta_half_speed,
            [&nx, &ny, &nz],
        );
        let seen: L =
            from_fn(|l| self.boost_gamma * observer_term[l] / (self.gamma * object_term[l]));
        let at_observer = self.boost_gamma / self.gamma;
        let (x, y, z) = if BOOSTED {
            let o = self.boost_beta;
            let f: L = from_fn(|l| {
                self.boost_longitudinal * (o.x * dx[l] + o.y * dy[l] + o.z * dz[l])
                    - self.boost_gamma * dt[l]
            });
            (
                from_fn(|l| dx[l] + f[l] * o.x),
                from_fn(|l| dy[l] + f[l] * o.y),
                from_fn(|l| dz[l] + f[l] * o.z),
            )
        } else {
            (dx, dy, dz)
        };
        let light: L = if !DELAY {
            [0.0; LANES]
        } else if BOOSTED {
            from_fn(|l| (x[l] * x[l] + y[l] * y[l] + z[l] * z[l]).sqrt())
        } else {
            dist
        };
        let clock_offset: L = from_fn(|l| -(b.x * rx[l] + b.y * ry[l] + b.z * rz[l]));
        Block {
            x,
            y,
            z,
            doppler: from_fn(|l| if dist[l] > 0.0 { seen[l] } else { at_observer }),
            clock: from_fn(|l| (self.t_o + dt[l]) / self.gamma + clock_offset[l]),
            light,
        }
    }
}

/// 1 + β·n̂ over the lanes of unit vectors `n`, in the cancellation-free form of
/// [`Beta::one_plus_dot_unit`] (1 when β = 0).
#[inline(always)]
pub(super) fn one_plus_dot_lanes(
    moving: bool,
    dir: DVec3,
    one_minus_speed: f64,
    half_speed: f64,
    [nx, ny, nz]: [&[f64; LANES]; 3],
) -> [f64; LANES] {
    use std::array::from_fn;
    if !moving {
        return [1.0; LANES];
    }
    let sx: [f64; LANES] = from_fn(|l| dir.x + nx[l]);
    let sy: [f64; LANES] = from_fn(|l| dir.y + ny[l]);
    let sz: [f64; LANES] = from_fn(|l| dir.z + nz[l]);
    from_fn(|l| one_minus_speed + half_speed * (sx[l] * sx[l] + sy[l] * sy[l] + sz[l] * sz[l]))
}

/// The f32 copies in chunks of [`PARALLEL_CHUNK`] vertices.
pub(super) fn f32_chunks(w: &mut F32Vertices) -> Vec<F32Out<'_>> {
    w.position
        .par_chunks_mut(PARALLEL_CHUNK)
        .zip(w.relativity.par_chunks_mut(PARALLEL_CHUNK))
        .map(|(position, relativity)| F32Out {
            position,
            relativity,
        })
        .collect()
}

/// Where [`InertialKernel::fill`] puts D, the clock reading and the light time in f64.
pub(super) struct Relativity<'a> {
    pub(super) dop: &'a mut [f64],
    pub(super) clk: &'a mut [f64],
    pub(super) lt: &'a mut [f64],
}

/// Where [`InertialKernel::fill`] puts the f32 copies ([`F32Vertices`]) of the vertices it fills.
pub(super) struct F32Out<'a> {
    pub(super) position: &'a mut [[f32; 3]],
    pub(super) relativity: &'a mut [[f32; 3]],
}

/// One block of [`InertialKernel`] results, structure of arrays.
#[derive(Default)]
pub(super) struct Block {
    pub(super) x: [f64; LANES],
    pub(super) y: [f64; LANES],
    pub(super) z: [f64; LANES],
    pub(super) doppler: [f64; LANES],
    pub(super) clock: [f64; LANES],
    pub(super) light: [f64; LANES],
}
