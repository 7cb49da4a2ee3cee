//! The original vertices of one object in one frame: the light-cone solve of every vertex (the
//! lane kernel, or the general solve), then their colours.

use super::colour::colour_originals;
use super::general::apparent_general;
use super::kernel::{apparent_vertex, f32_chunks, F32Out, InertialKernel, Relativity};
use super::lighting::LightField;
use super::spin::apparent_spinning;
use super::{
    reuse, FrameOutputs, ObjectFrame, ObjectPlan, Observation, PositionBounds, StageTimes,
    PARALLEL_CHUNK,
};
use crate::scene::Effects;
use glam::DVec3;
use rayon::prelude::*;
use std::time::Instant;

/// Computes every original vertex of `obj` at observer time `tau`; returns how many general
/// light-cone solves did not converge.
pub(super) fn compute_object(
    obj: &ObjectPlan,
    (observer, lights): (&Observation, Option<&LightField>),
    effects: &Effects,
    c: f64,
    outputs: FrameOutputs,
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
    let spinning = obj.spinning.as_ref();
    out.triangles = None;
    let kernel = (!general && spinning.is_none() && !observer.galilean)
        .then(|| InertialKernel::new(obj, observer, c));
    // The f32 copies are filled by the lane kernel only. The f64 relativity buffers are left
    // empty where the caller did not ask for them and nothing in the frame reads them: colours
    // and triangles that cannot depend on D or the clock, and the lane kernel to fill the rest.
    let f32_len = if outputs.f32_vertices && kernel.is_some() {
        n
    } else {
        0
    };
    let needed = obj.constant.is_none()
        || !obj.patterns.is_empty()
        || obj.texture.is_some()
        || !obj.edges.is_empty();
    let f64_len = if outputs.f64_relativity || needed || kernel.is_none() {
        n
    } else {
        0
    };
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
            let (x, d, tc, l) = if let Some(spin) = spinning {
                let (v, ok) = apparent_spinning(spin, observer, &spin.point(Some(start + j), r));
                failed += usize::from(!ok);
                v
            } else if general {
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
    // Per chunk of vertices: where its D, clock and light time go, in f64 and as f32 copies.
    let rel: Vec<Option<Relativity<'_>>> = if f64_len > 0 {
        doppler
            .chunks_mut(PARALLEL_CHUNK)
            .zip(clock.chunks_mut(PARALLEL_CHUNK))
            .zip(light_time.chunks_mut(PARALLEL_CHUNK))
            .map(|((dop, clk), lt)| Some(Relativity { dop, clk, lt }))
            .collect()
    } else {
        (0..n.div_ceil(PARALLEL_CHUNK)).map(|_| None).collect()
    };
    let copies: Vec<Option<F32Out<'_>>> = if f32_len > 0 {
        f32_chunks(written).into_iter().map(Some).collect()
    } else {
        (0..n.div_ceil(PARALLEL_CHUNK)).map(|_| None).collect()
    };
    let (failed, bounds, problem) = if n <= PARALLEL_CHUNK {
        let (rel, copies) = (rel.into_iter().next(), copies.into_iter().next());
        fill(0, positions, rel.flatten(), copies.flatten())
    } else {
        positions
            .par_chunks_mut(PARALLEL_CHUNK)
            .zip(rel)
            .zip(copies)
            .enumerate()
            .map(|(k, ((pos, rel), f32_out))| fill(k * PARALLEL_CHUNK, pos, rel, f32_out))
            .reduce(none, merge)
    };
    written.relativity_problem = problem;
    out.original_bounds = bounds;
    let solved = Instant::now();
    times.solve += solved - started;
    colour_originals(obj, observer, lights, c, out);
    times.colour += solved.elapsed();
    failed
}
