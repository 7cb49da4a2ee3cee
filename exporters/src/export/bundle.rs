//! A bundle export's chunks: frames collected in order into `.part` files, renamed to their
//! final names when the chunk count is known.

use crate::files::{self, write_atomic_with};
use crate::gltf_writer::EncodedFrame;
use crate::manifest;
use crate::{gltf_writer, ExportError};
use relexport::Plan;
use std::path::{Path, PathBuf};

/// Collects bundle frames and writes a chunk when it is full. Chunks are first written under
/// temporary names and renamed when the chunk count is known.
pub(super) struct Bundler<'a> {
    pub(super) out: &'a Path,
    /// The frames of this export and of the whole scene (for the file names).
    pub(super) range: (u32, u32),
    pub(super) frames: u32,
    pub(super) max_bytes: usize,
    pub(super) current: gltf_writer::BundleWriter,
    pub(super) written: Vec<(PathBuf, [u32; 2])>,
}

impl Bundler<'_> {
    pub(super) fn push(&mut self, plan: &Plan, frame: EncodedFrame) -> Result<(), ExportError> {
        if self.current.range().is_some()
            && self.current.byte_size() + frame.byte_size() > self.max_bytes
        {
            self.flush(plan)?;
        }
        self.current.push(frame);
        Ok(())
    }

    fn flush(&mut self, plan: &Plan) -> Result<(), ExportError> {
        let Some((a, b)) = self.current.range() else {
            return Ok(());
        };
        let bundle = std::mem::take(&mut self.current);
        let path = self
            .out
            .join(files::bundle_part_name(self.range, self.written.len()));
        write_atomic_with(&path, |w| bundle.write(plan, w))?;
        self.written.push((path, [a, b]));
        Ok(())
    }

    pub(super) fn finish(mut self, plan: &Plan) -> Result<Vec<manifest::BundleFile>, ExportError> {
        self.flush(plan)?;
        let n = self.written.len();
        let files: Vec<manifest::BundleFile> = self
            .written
            .into_iter()
            .enumerate()
            .map(|(i, (tmp, frames))| {
                let file = manifest::bundle_file_name(i, n, self.range, self.frames);
                let path = self.out.join(&file);
                std::fs::rename(&tmp, &path).map_err(|e| ExportError::io(&path, e))?;
                Ok(manifest::BundleFile { file, frames })
            })
            .collect::<Result<_, ExportError>>()?;
        Ok(files)
    }
}
