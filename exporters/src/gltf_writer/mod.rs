//! One frame as a binary glTF 2.0 (.glb).
//!
//! Layout: one node per object (named as the object, identity transform, positions already in the
//! observer frame; extras carry β and γ), a camera node `observer` oriented by look/up, one
//! `KHR_materials_unlit` material whose colour comes from COLOR_0, and per vertex
//!
//! | attribute     | type        | content |
//! |---------------|-------------|---------|
//! | `POSITION`    | f32 VEC3    | apparent position, exact min/max |
//! | `COLOR_0`     | f32 VEC3    | display colour, linear, in [0, 1] |
//! | `_RGB_HDR`    | f32 VEC3    | unclamped linear sRGB |
//! | `_RELATIVITY` | f32 VEC3    | (D = ν_obs/ν_emit, clock reading at emission, light travel time) |
//!
//! Every custom attribute is float VEC3: Blender's importer crashes, depending on Python's hash
//! seed, when one primitive's custom attributes differ in type. The output is deterministic: the
//! same frame gives the same bytes.
//!
//! [`BundleWriter`] puts many frames into one file (`export --bundle`): one node per frame
//! (`frame_NNNNN`, its objects as children) and one animation of the frame nodes' scale with
//! STEP keys, frame k shown (scale 1) from time (k − ½)/fps to (k + ½)/fps and hidden (scale 0)
//! otherwise. The keys sit half a frame early because Blender's importer maps time t to frame
//! t·fps in floating point (f32 times put many keys a hair after their frame): half a frame of
//! margin keeps every frame and every motion-blur subframe on the right mesh. No extension is
//! required to read it.

mod builder;
mod bundle;
mod convert;
mod encoded;
mod pieces;
mod stream;

pub use bundle::{bundle_node_name, BundleWriter};
pub use encoded::{encode, encode_into, EncodedFrame, EncodedObject};
pub use stream::{StreamWriter, StreamedFrame};

use crate::ExportError;
use relexport::{Frame, Plan};

/// The generator string written into every file.
pub const GENERATOR: &str = concat!("relexport ", env!("CARGO_PKG_VERSION"));

/// Near clipping distance of the exported camera, in scene length units.
pub const CAMERA_ZNEAR: f32 = 0.01;

/// A baked texture as the PNG image a frame carries: each texel's display colour (hue kept,
/// [`relexport::spectrum::display_color`]) in 8-bit sRGB.
pub fn texture_png(texture: &relexport::mesh::Texture) -> Vec<u8> {
    use image::ImageEncoder;
    let rgb: Vec<u8> = texture
        .texels()
        .iter()
        .flat_map(|t| relexport::raster::display_srgb8(*t, 1.0))
        .collect();
    let mut out = Vec::new();
    image::codecs::png::PngEncoder::new_with_quality(
        &mut out,
        image::codecs::png::CompressionType::Fast,
        image::codecs::png::FilterType::Adaptive,
    )
    .write_image(
        &rgb,
        texture.width(),
        texture.height(),
        image::ExtendedColorType::Rgb8,
    )
    .expect("encoding a PNG in memory");
    out
}

/// Encodes a computed frame as .glb bytes.
///
/// # Errors
/// [`ExportError::NonFinite`] when a value would not be finite in f32 (nothing is written).
pub fn frame_glb(plan: &Plan, frame: &Frame) -> Result<Vec<u8>, ExportError> {
    let mut out = Vec::new();
    encode(plan, frame)?
        .write(plan, &mut out)
        .expect("writing to memory");
    Ok(out)
}
