//! Texture image files: PNG and JPEG, decoded from sRGB to linear albedo
//! ([`relexport::mesh::Texture`]). An alpha channel is ignored (relexport's surfaces are
//! opaque).

use crate::files::read_regular;
use crate::ImportError;
use relexport::mesh::{Texture, MAX_TEXTURE_SIDE};
use relexport::raster::srgb_decode;
use std::path::Path;

/// Largest texture file read, bytes (256 MiB).
pub const TEXTURE_FILE_LIMIT: u64 = 256 << 20;

/// Reads a texture file.
///
/// # Errors
/// [`ImportError`]: the file and what is wrong with it.
pub fn load(path: &Path) -> Result<Texture, ImportError> {
    let at = |message: String| ImportError::new(path, message);
    let bytes = read_regular(path, TEXTURE_FILE_LIMIT).map_err(at)?;
    decode(&bytes).map_err(at)
}

/// Decodes PNG or JPEG bytes (by content, not by name) into a linear texture; the error says what
/// is wrong with the bytes (the caller names where they came from).
pub fn decode(bytes: &[u8]) -> Result<Texture, String> {
    let reader = || {
        image::ImageReader::new(std::io::Cursor::new(bytes))
            .with_guessed_format()
            .map_err(|e| format!("cannot read the image: {e}"))
    };
    match reader()?.format() {
        Some(image::ImageFormat::Png | image::ImageFormat::Jpeg) => {}
        Some(other) => {
            return Err(format!(
                "unsupported image format {other:?} (textures must be PNG or JPEG)"
            ))
        }
        None => return Err("not a PNG or JPEG image".to_string()),
    }
    let (width, height) = reader()?
        .into_dimensions()
        .map_err(|e| format!("not a valid image: {e}"))?;
    if width > MAX_TEXTURE_SIDE || height > MAX_TEXTURE_SIDE || width == 0 || height == 0 {
        return Err(format!(
            "the image is {width} × {height} texels; textures may have 1 to {MAX_TEXTURE_SIDE} on a side"
        ));
    }
    let image = reader()?
        .decode()
        .map_err(|e| format!("not a valid image: {e}"))?;
    // 8-bit images through a table of the 256 decoded values; deeper ones value by value.
    let texels: Vec<[f32; 3]> =
        if image.color().bytes_per_pixel() / image.color().channel_count() == 1 {
            let table: Vec<f32> = (0..=255u8)
                .map(|v| srgb_decode(f64::from(v) / 255.0) as f32)
                .collect();
            image
                .to_rgb8()
                .pixels()
                .map(|p| p.0.map(|c| table[usize::from(c)]))
                .collect()
        } else {
            image
                .to_rgb16()
                .pixels()
                .map(|p| p.0.map(|c| srgb_decode(f64::from(c) / 65535.0) as f32))
                .collect()
        };
    Texture::new(width, height, texels).map_err(|e| e.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn png(width: u32, height: u32, rgb: &[u8]) -> Vec<u8> {
        let mut out = Vec::new();
        image::codecs::png::PngEncoder::new(&mut out)
            .write_image(rgb, width, height, image::ExtendedColorType::Rgb8)
            .unwrap();
        out
    }

    use image::ImageEncoder;

    #[test]
    fn png_texels_are_decoded_from_srgb() {
        let t = decode(&png(2, 1, &[0, 128, 255, 188, 188, 188])).unwrap();
        assert_eq!((t.width(), t.height()), (2, 1));
        let a = t.texel(0, 0);
        assert_eq!(a.x, 0.0);
        // sRGB 128 is linear 0.2158605 (IEC 61966-2-1); 255 is 1; 188 is 0.5029.
        assert!((a.y - 0.215_860_5).abs() < 1e-6, "{a}");
        assert!((a.z - 1.0).abs() < 1e-7);
        assert!((t.texel(1, 0).x - 0.502_886_5).abs() < 1e-6);
    }

    #[test]
    fn other_bytes_are_refused_with_a_reason() {
        assert!(decode(b"not an image at all")
            .unwrap_err()
            .contains("PNG or JPEG"));
        let mut p = png(4, 4, &[9; 48]);
        p.truncate(p.len() / 2);
        assert!(decode(&p).unwrap_err().contains("not a valid image"));
    }
}
