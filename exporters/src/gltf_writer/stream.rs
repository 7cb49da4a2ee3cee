//! Frame files streamed from the frames themselves ([`StreamWriter`]).

use super::encoded::{fill, write_views, EncodedFrame};
use crate::ExportError;
use relexport::{Frame, Plan};

/// Writes frame files streamed from the frames themselves: one per worker, reused frame after
/// frame. What a frame shares with the plan (constant colours, a static object's geometry) is
/// converted once and kept here; a frame's own buffers are converted and checked as they are
/// written, and the positions and `_RELATIVITY` values the solve already rounded to f32
/// ([`ObjectFrame::written_f32`](relexport::ObjectFrame::written_f32), asked for with [`relexport::FrameOutputs::FILE`]) are written as
/// they are — no copy of a frame's values, or of its file, in memory.
#[derive(Debug, Clone, Default)]
pub struct StreamWriter {
    held: EncodedFrame,
}

impl StreamWriter {
    /// A writer for the frames of `plan` that holds what they share, converted once
    /// ([`EncodedFrame::shared_with_frames`]); its clones share those buffers.
    ///
    /// # Errors
    /// [`ExportError::NonFinite`] as for [`EncodedFrame::shared_with_frames`].
    pub fn new(plan: &Plan, first_frame: u32) -> Result<StreamWriter, ExportError> {
        Ok(StreamWriter {
            held: EncodedFrame::shared_with_frames(plan, first_frame)?,
        })
    }

    /// What it holds: the conversions of the shared buffers of the last frame prepared (and of
    /// every frame of the plan).
    pub fn held(&self) -> &EncodedFrame {
        &self.held
    }

    /// Checks `frame` (positions finite in f32, through their bounds; held buffers converted)
    /// and returns it ready to be written.
    ///
    /// # Errors
    /// [`ExportError::NonFinite`] when a value would not be finite in f32.
    pub fn prepare<'a>(
        &'a mut self,
        plan: &'a Plan,
        frame: &'a Frame,
    ) -> Result<StreamedFrame<'a>, ExportError> {
        fill(plan, frame, &mut self.held, true)?;
        Ok(StreamedFrame {
            plan,
            frame,
            held: &self.held,
        })
    }
}

/// A frame prepared by [`StreamWriter::prepare`], tied to that frame and that writer.
#[derive(Debug, Clone, Copy)]
pub struct StreamedFrame<'a> {
    plan: &'a Plan,
    frame: &'a Frame,
    held: &'a EncodedFrame,
}

impl StreamedFrame<'_> {
    /// Writes the frame as a .glb: the held buffers as they are, the frame's own ones converted
    /// to f32 as they are written. A value found not finite while streaming stops the write with
    /// [`ExportError::NonFinite`] inside the I/O error ([`ExportError::io`] takes it out).
    pub fn write(&self, w: &mut impl std::io::Write) -> std::io::Result<()> {
        write_views(self.plan, self.held, Some(self.frame), w)
    }
}
