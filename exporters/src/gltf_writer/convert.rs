//! Conversion of f64 frame buffers to f32, checked finite, in parallel chunks, with exact
//! bounds; shared buffers converted once and held.

use crate::ExportError;
use glam::DVec3;
use relexport::PositionBounds;

/// Values converted per parallel task.
pub(super) const CONVERT_CHUNK: usize = 16384;

/// Converts `n` values `value(i)` to f32 into `out` (reused; or only checks them, with no
/// `out`), in parallel chunks, with their bounds when `bounds` (else the bounds returned are
/// empty); the first value (lowest index) that is not finite in f32 is an error. Rounding to
/// f32 is monotonic, so the bounds are those of the values as written.
pub(super) fn convert_vec3(
    frame: u32,
    object: &str,
    what: &'static str,
    n: usize,
    value: impl Fn(usize) -> [f64; 3] + Sync,
    bounds: bool,
    out: Option<&mut Vec<[f32; 3]>>,
) -> Result<([f32; 3], [f32; 3]), ExportError> {
    use rayon::prelude::*;
    let empty = ([f32::INFINITY; 3], [f32::NEG_INFINITY; 3]);
    let chunk = |c: usize, mut slice: Option<&mut [[f32; 3]]>| {
        let start = c * CONVERT_CHUNK;
        let end = n.min(start + CONVERT_CHUNK);
        let (mut lo, mut hi) = empty;
        let mut finite = true;
        for i in start..end {
            let q = value(i).map(|x| x as f32);
            finite &= q[0].is_finite() & q[1].is_finite() & q[2].is_finite();
            if bounds {
                for k in 0..3 {
                    lo[k] = lo[k].min(q[k]);
                    hi[k] = hi[k].max(q[k]);
                }
            }
            if let Some(slice) = slice.as_deref_mut() {
                slice[i - start] = q;
            }
        }
        if !finite {
            let (i, k) = (start..end)
                .find_map(|i| {
                    (0..3)
                        .find(|&k| !(value(i)[k] as f32).is_finite())
                        .map(|k| (i, k))
                })
                .expect("a value that is not finite");
            return Err((i, value(i)[k]));
        }
        Ok((lo, hi))
    };
    let merge = |a: ([f32; 3], [f32; 3]), b: ([f32; 3], [f32; 3])| {
        (
            [0, 1, 2].map(|k| a.0[k].min(b.0[k])),
            [0, 1, 2].map(|k| a.1[k].max(b.1[k])),
        )
    };
    let chunks = n.div_ceil(CONVERT_CHUNK);
    let parts: Vec<Result<_, (usize, f64)>> = match out {
        Some(out) => {
            out.resize(n, [0.0; 3]);
            if chunks <= 1 {
                out.chunks_mut(CONVERT_CHUNK)
                    .enumerate()
                    .map(|(c, slice)| chunk(c, Some(slice)))
                    .collect()
            } else {
                out.par_chunks_mut(CONVERT_CHUNK)
                    .enumerate()
                    .map(|(c, slice)| chunk(c, Some(slice)))
                    .collect()
            }
        }
        None if chunks <= 1 => (0..chunks).map(|c| chunk(c, None)).collect(),
        None => (0..chunks)
            .into_par_iter()
            .map(|c| chunk(c, None))
            .collect(),
    };
    parts
        .into_iter()
        .try_fold(empty, |acc, part| part.map(|b| merge(acc, b)))
        .map_err(|(vertex, value)| ExportError::NonFinite {
            frame,
            object: object.to_string(),
            vertex,
            what,
            value,
        })
}

pub(super) type SharedVec3 = std::sync::Arc<Vec<glam::DVec3>>;

/// Where [`convert_shared`] puts a buffer's f32 bounds, and the bounds of its first values known
/// beforehand (see [`f32_bounds`]).
pub(super) struct BoundsOut<'a> {
    pub(super) out: &'a mut ([f32; 3], [f32; 3]),
    pub(super) known: (usize, PositionBounds),
}

/// Converts a frame buffer with [`convert_vec3`] unless it is the very buffer `source` holds
/// (shared buffers cannot change while held); holds it when it is shared (the plan's constant
/// colours, a static object's geometry), never a frame's own buffer, which frames reuse. With
/// `stream`, a frame's own buffer is only checked and left to be converted as it is written
/// (returns true then).
#[allow(clippy::too_many_arguments)]
pub(super) fn convert_shared(
    frame: u32,
    object: &str,
    what: &'static str,
    (data, map): (&SharedVec3, impl Fn(DVec3) -> DVec3 + Sync),
    mut bounds: Option<BoundsOut<'_>>,
    out: &mut Vec<[f32; 3]>,
    source: &mut Option<SharedVec3>,
    stream: bool,
) -> Result<bool, ExportError> {
    if source
        .as_ref()
        .is_some_and(|s| std::sync::Arc::ptr_eq(s, data))
    {
        return Ok(false);
    }
    let values: &[glam::DVec3] = data;
    let shared = std::sync::Arc::strong_count(data) > 1;
    let streamed = stream && !shared;
    if streamed {
        // Checked as it is written; only the bounds are needed now (of the identity map: the
        // positions).
        out.clear();
        *source = None;
        match bounds.as_mut() {
            None => return Ok(true),
            Some(BoundsOut { out, known }) => {
                if let Some(b) = f32_bounds(values, *known) {
                    **out = b;
                    return Ok(true);
                }
            }
        }
    }
    let b = convert_vec3(
        frame,
        object,
        what,
        values.len(),
        |i| map(values[i]).to_array(),
        bounds.is_some(),
        if streamed {
            out.clear();
            None
        } else {
            Some(out)
        },
    );
    *source = (b.is_ok() && shared).then(|| data.clone());
    let b = b?;
    if let Some(bounds) = bounds {
        *bounds.out = b;
    }
    Ok(streamed)
}

/// The bounds of `values` in f32 when every value is finite in f32 (else `None`): the f64
/// bounds rounded, since rounding to f32 is monotonic. `known` holds the bounds of the first
/// `known.0` values, found as they were computed; only the rest are read.
pub(super) fn f32_bounds(
    values: &[DVec3],
    known: (usize, PositionBounds),
) -> Option<([f32; 3], [f32; 3])> {
    use rayon::prelude::*;
    let rest = &values[known.0.min(values.len())..];
    let rest = if rest.len() <= CONVERT_CHUNK {
        PositionBounds::of(rest)
    } else {
        rest.par_chunks(CONVERT_CHUNK)
            .map(PositionBounds::of)
            .reduce(PositionBounds::default, PositionBounds::union)
    };
    let b = known.1.union(rest);
    let (lo, hi) = (b.min.as_vec3().to_array(), b.max.as_vec3().to_array());
    (b.finite && lo.iter().chain(&hi).all(|x| x.is_finite())).then_some((lo, hi))
}
