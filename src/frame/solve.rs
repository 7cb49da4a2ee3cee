//! The original vertices of one object in one frame: the light-cone solve of every vertex (the
//! lane kernel, or the general solve), then their colours.

use super::colour::colour_originals;
use super::general::apparent_general;
use super::kernel::{apparent_vertex, f32_chunks, F32Out, InertialKernel, Relativity};
use super::{
    reuse, ObjectFrame, ObjectPlan, Observation, PositionBounds, StageTimes, PARALLEL_CHUNK,
};
use crate::scene::Effects;
use glam::DVec3;
use rayon::prelude::*;
use std::time::Instant;

/// Computes every original vertex of `obj` at observer time `tau`; returns how many general
/// light-cone solves did not converge.
pub(super) fn compute_object(
    obj: &ObjectPlan,
    observer: &Observation,
    effects: &Effects,
    c: f64,
    f32_vertices: bool,
    out: &mut ObjectFrame,
    times: &mut StageTimes,
) -> usize {
    let started = Instant::now();
    let (t_o, x_o) = (observer.event.t, observer.event.x);
    // Offset of the object origin from the observer at the observation time.
    let base = obj.origin + obj.beta.vector() * t_o - x_o;
    let n = obj.rest.len();
    let (dir, k) = obj.contraction_axis;
    let light_delay = effects.light_delay;
    let general = !obj.motion.is_inertial();
    out.triangles = None;
    let kernel = (!general && !observer.galilean).then(|| InertialKernel::new(obj, observer, c));
    // The f32 copies are filled by the lane kernel only. They replace the f64 relativity
    // buffers of an object whose colour and shape cannot depend on them.
    let f32_len = if f32_vertices && kernel.is_some() {
        n
    } else {
        0
    };
    let f32_only = f32_len > 0
        && obj.constant.is_some()
        && obj.patterns.is_empty()
        && obj.texture.is_none()
        && obj.edges.is_empty();
    let f64_len = if f32_only { 0 } else { n };
    out.clock.resize(f64_len, 0.0);
    let (positions, doppler, light_time, clock) = (
        reuse(&mut out.positions, n),
        reuse(&mut out.doppler, f64_len),
        reuse(&mut out.light_time, f64_len),
        &mut out.clock,
    );
    let written = &mut out.f32_vertices;
    written.position.resize(f32_len, [0.0; 3]);
    written.relativity.resize(f32_len, [0.0; 3]);
    let fill = |start: usize,
                pos: &mut [DVec3],
                rel: Option<Relativity<'_>>,
                f32_out: Option<F32Out<'_>>|
     -> (usize, PositionBounds, Option<(usize, f64)>) {
        let rest = &obj.rest[start..start + pos.len()];
        if let Some(kernel) = &kernel {
            let (bounds, problem) = kernel.fill(light_delay, rest, pos, rel, f32_out);
            return (0, bounds, problem.map(|(i, x)| (start + i, x)));
        }
        let Relativity { dop, clk, lt } = rel.expect("f64 buffers without the lane kernel");
        let mut failed = 0;
        let mut bounds = PositionBounds::default();
        for (j, &r) in rest.iter().enumerate() {
            let (x, d, tc, l) = if general {
                let (v, ok) = apparent_general(obj, observer, r, light_delay);
                failed += usize::from(!ok);
                v
            } else {
                // The rest view: no relativity.
                apparent_vertex(
                    base + (r - dir * (r.dot(dir) * k)),
                    -obj.beta.vector().dot(r),
                    t_o,
                    obj.beta,
                    obj.gamma,
                    observer,
                    light_delay,
                )
            };
            pos[j] = x;
            bounds = bounds.with(x);
            dop[j] = d;
            clk[j] = tc / c;
            lt[j] = l / c;
        }
        (failed, bounds, None)
    };
    type Part = (usize, PositionBounds, Option<(usize, f64)>);
    let merge = |a: Part, b: Part| (a.0 + b.0, a.1.union(b.1), a.2.or(b.2));
    let none = || (0, PositionBounds::default(), None);
    let (failed, bounds, problem) = if n <= PARALLEL_CHUNK {
        let rel = (!f32_only).then_some(Relativity {
            dop: doppler,
            clk: clock,
            lt: light_time,
        });
        let f32_out = (f32_len > 0).then_some(F32Out {
            position: &mut written.position,
            relativity: &mut written.relativity,
        });
        fill(0, positions, rel, f32_out)
    } else if f32_only {
        positions
            .par_chunks_mut(PARALLEL_CHUNK)
            .zip(f32_chunks(written))
            .enumerate()
            .map(|(k, (pos, f32_out))| fill(k * PARALLEL_CHUNK, pos, None, Some(f32_out)))
            .reduce(none, merge)
    } else {
        let originals = positions
            .par_chunks_mut(PARALLEL_CHUNK)
            .zip(doppler.par_chunks_mut(PARALLEL_CHUNK))
            .zip(clock.par_chunks_mut(PARALLEL_CHUNK))
            .zip(light_time.par_chunks_mut(PARALLEL_CHUNK))
            .enumerate()
            .map(|(k, (((pos, dop), clk), lt))| (k, pos, Relativity { dop, clk, lt }));
        if f32_len > 0 {
            originals
                .zip(f32_chunks(written))
                .map(|((k, pos, rel), f32_out)| {
                    fill(k * PARALLEL_CHUNK, pos, Some(rel), Some(f32_out))
                })
                .reduce(none, merge)
        } else {
            originals
                .map(|(k, pos, rel)| fill(k * PARALLEL_CHUNK, pos, Some(rel), None))
                .reduce(none, merge)
        }
    };
    written.relativity_problem = problem;
    out.original_bounds = bounds;
    let solved = Instant::now();
    times.solve += solved - started;
    colour_originals(obj, out);
    times.colour += solved.elapsed();
    failed
}
