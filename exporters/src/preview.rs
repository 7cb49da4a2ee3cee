//! Preview images: the frames `export` would write, drawn by the core rasterizer
//! ([`relexport::raster`]) and saved as PNG (8-bit sRGB), EXR (linear float) or an animated GIF.

use crate::files::write_atomic;
use crate::ExportError;
use image::codecs::gif::{GifEncoder, Repeat};
use image::{Delay, Frame as GifFrame, ImageFormat, Rgb32FImage, RgbImage, RgbaImage};
use relexport::raster::{self, Camera, DrawMesh, Image, Rasterizer};
use relexport::{Frame, Plan};
use std::borrow::Cow;
use std::io::Cursor;
use std::path::Path;

/// Background of previews (linear RGB).
pub const BACKGROUND: [f32; 3] = [0.0, 0.0, 0.0];

/// What to draw and how.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PreviewOptions {
    /// Image size; `None` uses the scene's resolution. Default value: `None`.
    pub size: Option<[u32; 2]>,
    /// Multiplies linear radiance before display encoding. Default value: 1.
    pub exposure: f64,
    /// Draw the rest view ([`Plan::rest_view`]: no relativistic effect at all) to the left of
    /// the relativistic view, with the same camera. Default value: false.
    pub side_by_side: bool,
}

impl PreviewOptions {
    /// The defaults.
    pub const DEFAULT: PreviewOptions = PreviewOptions {
        size: None,
        exposure: 1.0,
        side_by_side: false,
    };
}

impl Default for PreviewOptions {
    fn default() -> Self {
        Self::DEFAULT
    }
}

/// Rasterizes a computed frame with the scene's camera. Positions and colours are first rounded
/// to f32 exactly as the .glb stores them, so a preview is the image of the exported frame.
pub fn render_frame(plan: &Plan, frame: &Frame, size: Option<[u32; 2]>) -> Image {
    let mut raster = Rasterizer::default();
    render_frame_into(&mut raster, plan, frame, size);
    raster.into_image()
}

/// [`render_frame`] with `raster`'s buffers, which it keeps for the next frame.
pub fn render_frame_into<'r>(
    raster: &'r mut Rasterizer,
    plan: &Plan,
    frame: &Frame,
    size: Option<[u32; 2]>,
) -> &'r Image {
    let draw: Vec<DrawMesh<'_>> = plan
        .objects
        .iter()
        .zip(&frame.objects)
        .map(|(o, f)| DrawMesh {
            positions: &f.positions,
            colors: &f.rgb_hdr,
            triangles: f.triangles(o),
            as_f32: true,
            texture: f
                .uvs
                .as_deref()
                .map(|uvs| uvs.as_slice())
                .zip(f.texture.as_deref()),
        })
        .collect();
    raster.render(
        &camera(plan, size, Some(frame.observer_time)),
        &draw,
        BACKGROUND,
    )
}

/// The scene's camera, at `size` when given, turned as at observer time `tau` when given.
fn camera(plan: &Plan, size: Option<[u32; 2]>, tau: Option<f64>) -> Camera {
    let o = &plan.scene.observer;
    let camera = match tau {
        Some(tau) if !o.turns.is_empty() => Camera::from_observer_at(o, tau),
        _ => Camera::from_observer(o),
    };
    match size {
        Some([w, h]) => camera.with_size(w, h),
        None => camera,
    }
}

/// Rasterizes meshes given as (positions, colours) with the scene's camera.
pub fn render_meshes(
    plan: &Plan,
    meshes: &[(Vec<glam::DVec3>, Vec<glam::DVec3>)],
    triangles: &[&[[u32; 3]]],
    size: Option<[u32; 2]>,
) -> Image {
    let draw: Vec<DrawMesh<'_>> = meshes
        .iter()
        .zip(triangles)
        .map(|((p, c), t)| DrawMesh {
            positions: p,
            colors: c,
            triangles: t,
            as_f32: false,
            texture: None,
        })
        .collect();
    raster::render(&camera(plan, size, None), &draw, BACKGROUND)
}

/// Renders frame `k`, with the rest view on the left when asked.
pub fn render(plan: &Plan, rest: Option<&Plan>, k: u32, options: &PreviewOptions) -> Image {
    render_with(&mut Rasterizer::default(), plan, rest, k, options).into_owned()
}

/// [`render`] with `raster`'s buffers, which it keeps for the next frame.
fn render_with<'r>(
    raster: &'r mut Rasterizer,
    plan: &Plan,
    rest: Option<&Plan>,
    k: u32,
    options: &PreviewOptions,
) -> Cow<'r, Image> {
    // An image asks the core for what it draws: positions, colours, triangles.
    let drawn = |p: &Plan| {
        let mut f = Frame::default();
        p.frame_with(k, &mut f, relexport::FrameOutputs::IMAGE);
        f
    };
    match rest {
        Some(r) => {
            let left = render_frame_into(raster, r, &drawn(r), options.size).clone();
            let img = render_frame_into(raster, plan, &drawn(plan), options.size);
            Cow::Owned(beside(&left, img))
        }
        None => Cow::Borrowed(render_frame_into(raster, plan, &drawn(plan), options.size)),
    }
}

fn beside(left: &Image, right: &Image) -> Image {
    let (w, h) = (left.width + right.width, left.height);
    let mut color = Vec::with_capacity((w * h) as usize);
    let mut coverage = Vec::with_capacity((w * h) as usize);
    for row in 0..h as usize {
        for img in [left, right] {
            let r = row * img.width as usize..(row + 1) * img.width as usize;
            color.extend_from_slice(&img.color[r.clone()]);
            coverage.extend_from_slice(&img.coverage[r]);
        }
    }
    Image {
        width: w,
        height: h,
        color,
        coverage,
    }
}

/// Encodes an image as PNG (8-bit sRGB) or, for `.exr`, as linear float EXR.
pub fn encode(img: &Image, exposure: f64, exr: bool) -> Vec<u8> {
    let mut out = Cursor::new(Vec::new());
    if exr {
        let data: Vec<f32> = img
            .color
            .iter()
            .flatten()
            .map(|x| x * exposure as f32)
            .collect();
        Rgb32FImage::from_raw(img.width, img.height, data)
            .expect("buffer size matches")
            .write_to(&mut out, ImageFormat::OpenExr)
            .expect("EXR encodes in memory");
    } else {
        RgbImage::from_raw(img.width, img.height, img.to_srgb8(exposure))
            .expect("buffer size matches")
            .write_to(&mut out, ImageFormat::Png)
            .expect("PNG encodes in memory");
    }
    out.into_inner()
}

/// Encodes the coverage mask as an 8-bit grey PNG: 255 where a mesh covers the pixel, else 0.
pub fn encode_coverage(img: &Image) -> Vec<u8> {
    let data: Vec<u8> = img
        .coverage
        .iter()
        .map(|&c| if c == 0 { 0 } else { 255 })
        .collect();
    let mut out = Cursor::new(Vec::new());
    image::GrayImage::from_raw(img.width, img.height, data)
        .expect("buffer size matches")
        .write_to(&mut out, ImageFormat::Png)
        .expect("PNG encodes in memory");
    out.into_inner()
}

/// Writes an image file atomically; `.exr` paths get EXR, others PNG.
pub fn save(path: &Path, img: &Image, exposure: f64) -> Result<(), ExportError> {
    let exr = path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("exr"));
    write_atomic(path, &encode(img, exposure, exr))
}

/// Encodes frames as an animated, looping GIF at `fps`.
pub fn encode_gif(frames: &[Image], exposure: f64, fps: f64) -> Vec<u8> {
    let mut out = Vec::new();
    {
        let mut enc = GifEncoder::new_with_speed(&mut out, 10);
        enc.set_repeat(Repeat::Infinite).expect("in-memory GIF");
        let delay = Delay::from_numer_denom_ms((1000.0 / fps).round().max(10.0) as u32, 1);
        for img in frames {
            let rgba: Vec<u8> = img
                .to_srgb8(exposure)
                .chunks_exact(3)
                .flat_map(|c| [c[0], c[1], c[2], 255])
                .collect();
            let buf =
                RgbaImage::from_raw(img.width, img.height, rgba).expect("buffer size matches");
            enc.encode_frame(GifFrame::from_parts(buf, 0, 0, delay))
                .expect("in-memory GIF");
        }
    }
    out
}

/// What `relexport preview` writes: one image, a folder of frames, and/or an animated GIF.
#[derive(Debug, Clone, PartialEq)]
pub struct PreviewJob {
    /// One frame to an image file (`.png` 8-bit sRGB or `.exr` linear), with its coverage mask
    /// (8-bit PNG) when a path is given.
    pub image: Option<(u32, std::path::PathBuf, Option<std::path::PathBuf>)>,
    /// Frames `a..=b` into a folder, as `frame_NNNNN.png` (or `.exr` when the flag is set).
    pub folder: Option<((u32, u32), std::path::PathBuf, bool)>,
    /// Frames `a..=b` as one looping GIF at the scene's fps.
    pub gif: Option<((u32, u32), std::path::PathBuf)>,
    /// Size, exposure and side-by-side rest view.
    pub options: PreviewOptions,
}

/// What a [`PreviewJob`] wrote.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct PreviewSummary {
    /// The single image: its path, size and covered pixel count.
    pub image: Option<(std::path::PathBuf, [u32; 2], usize)>,
    /// Frames written to the folder.
    pub folder_frames: u32,
    /// Frames in the GIF.
    pub gif_frames: usize,
}

/// Runs a [`PreviewJob`] on the current rayon pool: frames render in parallel, every file is
/// written atomically. `tick` is called once per rendered frame of the folder and the GIF.
///
/// # Errors
/// A bad exposure or frame index (nothing written), or the first file that cannot be written.
pub fn write_previews(
    plan: &Plan,
    job: &PreviewJob,
    tick: &(dyn Fn() + Sync),
) -> Result<PreviewSummary, ExportError> {
    use rayon::prelude::*;
    let options = &job.options;
    if !(options.exposure.is_finite() && options.exposure > 0.0) {
        return Err(ExportError::Usage(format!(
            "--exposure must be a positive number, got {}",
            options.exposure
        )));
    }
    let total = plan.scene.time.frames;
    let ranges = job.folder.iter().map(|(r, ..)| *r);
    let ranges = ranges.chain(job.gif.iter().map(|(r, _)| *r));
    let frames = ranges.flat_map(|(a, b)| [a, b]);
    if let Some(k) = job
        .image
        .iter()
        .map(|(k, ..)| *k)
        .chain(frames)
        .find(|&k| k >= total)
    {
        return Err(ExportError::Usage(format!(
            "--frame {k}: the scene has frames 0..{}",
            total - 1
        )));
    }
    let rest = options.side_by_side.then(|| plan.rest_view());
    let mut summary = PreviewSummary {
        image: None,
        folder_frames: 0,
        gif_frames: 0,
    };
    if let Some(((a, b), path)) = &job.gif {
        let images: Vec<Image> = (*a..=*b)
            .into_par_iter()
            .map_init(Rasterizer::default, |raster, k| {
                let img = render_with(raster, plan, rest.as_ref(), k, options).into_owned();
                tick();
                img
            })
            .collect();
        write_atomic(
            path,
            &encode_gif(&images, options.exposure, plan.scene.time.fps),
        )?;
        summary.gif_frames = images.len();
    }
    if let Some(((a, b), dir, exr)) = &job.folder {
        std::fs::create_dir_all(dir).map_err(|e| ExportError::io(dir, e))?;
        let ext = if *exr { "exr" } else { "png" };
        (*a..=*b)
            .into_par_iter()
            .try_for_each_init(Rasterizer::default, |raster, k| {
                let img = render_with(raster, plan, rest.as_ref(), k, options);
                save(
                    &dir.join(format!("frame_{k:05}.{ext}")),
                    &img,
                    options.exposure,
                )?;
                tick();
                Ok::<(), ExportError>(())
            })?;
        summary.folder_frames = b - a + 1;
    }
    if let Some((k, path, coverage)) = &job.image {
        let img = render(plan, rest.as_ref(), *k, options);
        save(path, &img, options.exposure)?;
        if let Some(mask) = coverage {
            write_atomic(mask, &encode_coverage(&img))?;
        }
        summary.image = Some((path.clone(), [img.width, img.height], img.covered()));
    }
    Ok(summary)
}
