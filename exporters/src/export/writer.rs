//! How one worker writes its frames: one way per output format, each with its own buffers.

use super::{ExportOptions, Format};
use crate::files::{write_atomic, write_atomic_with};
use crate::gltf_writer::{EncodedFrame, StreamWriter};
use crate::manifest;
use crate::{gltf_writer, ExportError};
use relexport::FrameOutputs;
use relexport::Plan;
use std::path::Path;

/// How one worker writes its frames: one way per output format, each with its own buffers.
#[derive(Clone)]
pub(super) enum FrameWriter {
    /// Frame files streamed from the frame ([`StreamWriter`]).
    Stream(StreamWriter),
    /// Frame files of a bundle export: converted frames, which the bundle keeps.
    Bundle {
        /// The buffers of the next frame.
        buffers: EncodedFrame,
        /// What every frame shares, converted once: a kept frame's buffers are replaced by it.
        shared: EncodedFrame,
    },
    /// POV-Ray scenes and their texture images.
    Pov,
}

impl FrameWriter {
    pub(super) fn new(
        plan: &Plan,
        first: u32,
        options: ExportOptions,
    ) -> Result<FrameWriter, ExportError> {
        Ok(match (options.format, options.bundle) {
            (Format::Gltf, false) => FrameWriter::Stream(StreamWriter::new(plan, first)?),
            (Format::Gltf, true) => {
                let shared = EncodedFrame::shared_with_frames(plan, first)?;
                FrameWriter::Bundle {
                    buffers: shared.clone(),
                    shared,
                }
            }
            (Format::Pov, _) => FrameWriter::Pov,
        })
    }

    /// What the frames it writes must carry.
    pub(super) fn outputs(&self) -> FrameOutputs {
        match self {
            FrameWriter::Stream(_) => FrameOutputs::FILE,
            FrameWriter::Bundle { .. } => FrameOutputs::DEFAULT,
            FrameWriter::Pov => FrameOutputs::IMAGE,
        }
    }

    /// Writes frame `frame` into `out`; returns the manifest's list of the files written (the
    /// frame's file first) and, for a bundle, the converted frame. `encode` receives the time
    /// spent converting before the first byte is written.
    pub(super) fn write(
        &mut self,
        plan: &Plan,
        frame: &relexport::Frame,
        out: &Path,
        encode: &mut std::time::Duration,
    ) -> Result<(WrittenFrame, Option<EncodedFrame>), ExportError> {
        let started = std::time::Instant::now();
        let k = frame.index;
        match self {
            FrameWriter::Stream(writer) => {
                let prepared = writer.prepare(plan, frame)?;
                *encode = started.elapsed();
                let file = manifest::frame_file_name(k);
                write_atomic_with(&out.join(&file), |w| prepared.write(w))?;
                Ok((WrittenFrame::file(file), None))
            }
            FrameWriter::Bundle { buffers, shared } => {
                gltf_writer::encode_into(plan, frame, buffers)?;
                *encode = started.elapsed();
                let file = manifest::frame_file_name(k);
                write_atomic_with(&out.join(&file), |w| buffers.write(plan, w))?;
                // The bundle keeps the frame's buffers; the worker starts new ones.
                Ok((
                    WrittenFrame::file(file),
                    Some(std::mem::replace(buffers, shared.clone())),
                ))
            }
            FrameWriter::Pov => {
                let file = manifest::frame_file_name(k).replace(".glb", ".pov");
                let pov = crate::pov_writer::frame_pov(plan, frame)?;
                *encode = started.elapsed();
                // The images first: a scene on disk finds what it reads.
                let textures = pov.write(out)?;
                write_atomic(&out.join(&file), pov.scene.as_bytes())?;
                Ok((WrittenFrame { file, textures }, None))
            }
        }
    }
}

/// The files one frame was written to.
pub(super) struct WrittenFrame {
    /// The frame's file.
    pub(super) file: String,
    /// The texture images it reads (POV-Ray), in object order.
    pub(super) textures: Vec<String>,
}

impl WrittenFrame {
    fn file(file: String) -> WrittenFrame {
        WrittenFrame {
            file,
            textures: Vec::new(),
        }
    }
}
