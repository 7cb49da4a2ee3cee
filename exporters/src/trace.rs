//! Reference images from the exact ray tracer ([`relexport::trace`]), written as PNG or EXR, with
//! an optional comparison against the mesh pipeline's preview of the same frame.

use crate::preview::{render, save, PreviewOptions};
use crate::ExportError;
use relexport::trace::{agreement, Agreement, TraceOptions, Tracer};
use relexport::Plan;
use std::path::PathBuf;

/// Largest N of N×N samples per pixel.
pub const MAX_SAMPLES: u32 = 64;

/// What `relexport trace` writes.
#[derive(Debug, Clone, PartialEq)]
pub struct TraceJob {
    /// Frames `a..=b`.
    pub frames: (u32, u32),
    /// Where: one image file (`.png` 8-bit sRGB or `.exr` linear) for one frame, or, with
    /// `folder`, a folder of `trace_NNNNN.png` (`.exr` with `exr`).
    pub output: PathBuf,
    /// Write a folder of frames.
    pub folder: bool,
    /// EXR frames in the folder.
    pub exr: bool,
    /// Multiplies radiance before display encoding (PNG). Default value: 1.
    pub exposure: f64,
    /// Also rasterize each frame with the mesh pipeline and measure the difference.
    pub compare: bool,
    /// Samples, size, geometry and shading of the tracer.
    pub options: TraceOptions,
}

/// One traced frame, as written.
#[derive(Debug, Clone, PartialEq)]
pub struct TracedFrame {
    /// The frame index.
    pub frame: u32,
    /// The file written.
    pub path: PathBuf,
    /// Image size.
    pub size: [u32; 2],
    /// Pixels at least half covered.
    pub covered: usize,
    /// With `compare`: how the mesh pipeline's preview differs.
    pub agreement: Option<Agreement>,
}

impl TraceJob {
    /// Checks the arguments that need no scene: samples, exposure, and the kind of output.
    ///
    /// # Errors
    /// [`ExportError::Usage`] naming the argument.
    pub fn check(&self) -> Result<(), ExportError> {
        let usage = |m: String| Err(ExportError::Usage(m));
        if !(self.exposure.is_finite() && self.exposure > 0.0) {
            return usage(format!(
                "--exposure must be a positive number, got {}",
                self.exposure
            ));
        }
        let n = self.options.samples;
        if n == 0 || n > MAX_SAMPLES {
            return usage(format!(
                "--samples {n}: must be in 1..={MAX_SAMPLES} (N×N samples per pixel)"
            ));
        }
        let is_image = self
            .output
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("png") || e.eq_ignore_ascii_case("exr"));
        match (self.folder, is_image) {
            (false, false) => usage(format!(
                "-o {}: the output must be a .png or .exr file (or a folder, with --frames)",
                self.output.display()
            )),
            (true, true) => usage(format!(
                "-o {}: with --frames the output is a folder (frames are written as trace_NNNNN.png)",
                self.output.display()
            )),
            _ => Ok(()),
        }
    }
}

/// Traces the job's frames (rows in parallel on the current rayon pool), writes each image
/// atomically and hands it to `done`. `tick` is called once per traced row.
///
/// # Errors
/// Bad arguments ([`TraceJob::check`]), a frame outside the scene, a scene the tracer cannot
/// trace (named with `scene_name`), or the first file that cannot be written.
pub fn write_traces(
    plan: &Plan,
    scene_name: &str,
    job: &TraceJob,
    tick: &(dyn Fn() + Sync),
    done: &mut dyn FnMut(&TracedFrame),
) -> Result<(), ExportError> {
    job.check()?;
    let total = plan.scene.time.frames;
    let (a, b) = job.frames;
    if a > b || b >= total {
        return Err(ExportError::Usage(format!(
            "--frame {b}: the scene has frames 0..{}",
            total - 1
        )));
    }
    let tracer = Tracer::new(plan, &job.options)
        .map_err(|e| ExportError::Usage(format!("{scene_name}: {e}")))?;
    let camera = *tracer.camera();
    if job.folder {
        std::fs::create_dir_all(&job.output).map_err(|e| ExportError::io(&job.output, e))?;
    }
    for k in a..=b {
        let traced = tracer.trace(k, tick);
        let path = if job.folder {
            let ext = if job.exr { "exr" } else { "png" };
            job.output.join(format!("trace_{k:05}.{ext}"))
        } else {
            job.output.clone()
        };
        save(&path, &traced.to_image(), job.exposure)?;
        let agreement = job.compare.then(|| {
            let options = PreviewOptions {
                size: Some([camera.width, camera.height]),
                ..PreviewOptions::DEFAULT
            };
            agreement(&traced, &render(plan, None, k, &options))
        });
        done(&TracedFrame {
            frame: k,
            path,
            size: [camera.width, camera.height],
            covered: traced.coverage.iter().filter(|&&c| c >= 0.5).count(),
            agreement,
        });
    }
    Ok(())
}
