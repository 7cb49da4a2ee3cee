//! The pieces of a .glb's binary chunk: converted f32 buffers written as they are, and a
//! frame's own f64 buffers converted to f32 and checked finite as they are written.

use crate::ExportError;
use glam::DVec3;

/// A piece of the binary chunk, borrowed: converted f32 buffers and indices as they are, or a
/// frame's own f64 buffers converted to f32 as they are written (checked finite beforehand).
#[derive(Clone, Copy)]
pub(super) enum Piece<'a> {
    F32(&'a [f32]),
    U32(&'a [u32]),
    /// Vectors, converted as they are, or the display colour of HDR colours (`true`).
    Vec3(&'a [DVec3], bool, Checked<'a>),
    /// Per vertex (D, clock at emission, light travel time).
    Relativity(&'a [f64], &'a [f64], &'a [f64], Checked<'a>),
    /// The same, as the solve rounded them ([`relexport::F32Vertices`]), with the first vertex
    /// not finite in f32 and its value, if any (refused as it would be written).
    Relativity32(&'a [[f32; 3]], Option<(usize, f64)>, Checked<'a>),
    /// Raw bytes (an image), padded with zeros to a multiple of 4.
    Bytes(&'a [u8]),
}

/// What a streamed piece names when a value is not finite in f32.
#[derive(Clone, Copy)]
pub(super) struct Checked<'a> {
    pub(super) frame: u32,
    pub(super) object: &'a str,
    pub(super) what: &'static str,
}

impl Checked<'_> {
    /// The error refusing `value` of `vertex`.
    pub(super) fn refused(&self, (vertex, value): (usize, f64)) -> ExportError {
        ExportError::NonFinite {
            frame: self.frame,
            object: self.object.to_string(),
            vertex,
            what: self.what,
            value,
        }
    }
}

impl Piece<'_> {
    pub(super) fn byte_len(&self) -> usize {
        match self {
            Piece::F32(v) => 4 * v.len(),
            Piece::Bytes(b) => b.len().next_multiple_of(4),
            Piece::U32(v) => 4 * v.len(),
            Piece::Vec3(v, ..) => 12 * v.len(),
            Piece::Relativity(d, ..) => 12 * d.len(),
            Piece::Relativity32(r, ..) => 12 * r.len(),
        }
    }

    /// Writes the values little-endian: on a little-endian machine their memory as it is, else
    /// through a small buffer.
    pub(super) fn write(&self, w: &mut impl std::io::Write) -> std::io::Result<()> {
        match *self {
            Piece::Vec3(v, false, check) => {
                return write_converted(w, v.len(), |i| v[i].to_array(), check);
            }
            Piece::Vec3(v, true, check) => {
                let display = relexport::spectrum::display_color;
                return write_converted(w, v.len(), |i| display(v[i]).to_array(), check);
            }
            Piece::Relativity(d, c, l, check) => {
                return write_converted(w, d.len(), |i| [d[i], c[i], l[i]], check);
            }
            Piece::Relativity32(r, problem, check) => {
                if let Some(p) = problem {
                    return Err(std::io::Error::other(check.refused(p)));
                }
                return Piece::F32(r.as_flattened()).write(w);
            }
            Piece::Bytes(b) => {
                w.write_all(b)?;
                return w.write_all(&[0u8; 3][..b.len().next_multiple_of(4) - b.len()]);
            }
            Piece::F32(_) | Piece::U32(_) => {}
        }
        #[cfg(target_endian = "little")]
        {
            let bytes: &[u8] = match self {
                // SAFETY: f32 and u32 have no padding and every bit pattern of their bytes is a
                // valid u8; the slice covers exactly the values' memory, borrowed from `self`.
                Piece::F32(v) => unsafe {
                    std::slice::from_raw_parts(v.as_ptr().cast::<u8>(), 4 * v.len())
                },
                // SAFETY: as above.
                Piece::U32(v) => unsafe {
                    std::slice::from_raw_parts(v.as_ptr().cast::<u8>(), 4 * v.len())
                },
                Piece::Vec3(..)
                | Piece::Relativity(..)
                | Piece::Relativity32(..)
                | Piece::Bytes(_) => {
                    unreachable!("written above")
                }
            };
            w.write_all(bytes)
        }
        #[cfg(not(target_endian = "little"))]
        match self {
            Piece::F32(v) => write_words(w, v.iter().map(|x| x.to_le_bytes())),
            Piece::U32(v) => write_words(w, v.iter().map(|x| x.to_le_bytes())),
            Piece::Vec3(..) | Piece::Relativity(..) | Piece::Relativity32(..) | Piece::Bytes(_) => {
                unreachable!("written above")
            }
        }
    }
}

/// Writes `n` vectors `value(i)` as little-endian f32, through a small buffer; the first value
/// (lowest index) that is not finite in f32 stops the write with an [`ExportError::NonFinite`]
/// inside the I/O error (see [`ExportError::io`]).
pub(super) fn write_converted(
    w: &mut impl std::io::Write,
    n: usize,
    value: impl Fn(usize) -> [f64; 3],
    check: Checked<'_>,
) -> std::io::Result<()> {
    const VERTICES: usize = 8192;
    let mut buf = [[0f32; 3]; VERTICES];
    for start in (0..n).step_by(VERTICES) {
        let end = n.min(start + VERTICES);
        let mut finite = true;
        for (i, out) in (start..end).zip(buf.iter_mut()) {
            *out = value(i).map(|x| x as f32);
            finite &= out[0].is_finite() & out[1].is_finite() & out[2].is_finite();
        }
        if !finite {
            let first = (start..end)
                .find_map(|i| {
                    let v = value(i);
                    v.into_iter()
                        .find(|x| !(*x as f32).is_finite())
                        .map(|x| (i, x))
                })
                .expect("a value that is not finite");
            return Err(std::io::Error::other(check.refused(first)));
        }
        Piece::F32(buf[..end - start].as_flattened()).write(w)?;
    }
    Ok(())
}

#[cfg(not(target_endian = "little"))]
pub(super) fn write_words(
    w: &mut impl std::io::Write,
    mut words: impl Iterator<Item = [u8; 4]>,
) -> std::io::Result<()> {
    let mut buf = [0u8; 4096];
    loop {
        let mut n = 0;
        for word in words.by_ref().take(buf.len() / 4) {
            buf[n..n + 4].copy_from_slice(&word);
            n += 4;
        }
        if n == 0 {
            return Ok(());
        }
        w.write_all(&buf[..n])?;
    }
}
