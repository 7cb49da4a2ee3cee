//! Textures: images of linear RGB values over a mesh's texture coordinates.
//!
//! Texture coordinates follow glTF: (u, v) = (0, 0) is the top-left corner of the image, u runs
//! right and v down, and texel (x, y) covers [x/W, (x+1)/W] × [y/H, (y+1)/H] with its centre at
//! ((x + ½)/W, (y + ½)/H). A texture is sampled bilinearly between texel centres and clamped to
//! its edge texels (glTF's `CLAMP_TO_EDGE`): relexport bakes what the observer sees of each
//! texel, which needs every surface point to have one place in the image, so coordinates outside
//! [0, 1] (tiling) are refused when a mesh is validated ([`crate::mesh::MeshError::UvOutOfRange`]).
//!
//! An albedo texture holds reflectance in [0, 1] per channel (decoded from sRGB by whoever reads
//! the image file); a baked texture ([`crate::shading::bake`]) holds observed linear radiance.

use glam::{DVec2, DVec3};

/// Largest texture side accepted, texels.
pub const MAX_TEXTURE_SIDE: u32 = 8192;

/// How far texture coordinates may lie outside [0, 1] (rounding in mesh files) before a mesh is
/// refused.
pub const UV_SLACK: f64 = 1e-3;

/// A rectangular image of linear RGB values, row-major from the top-left.
#[derive(Debug, Clone, PartialEq)]
pub struct Texture {
    width: u32,
    height: u32,
    texels: Vec<[f32; 3]>,
}

/// Why a texture was refused by [`Texture::new`].
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TextureError {
    /// Zero or more than [`MAX_TEXTURE_SIDE`] texels on a side.
    #[error("a texture of {width} × {height} texels: each side must be 1 to {MAX_TEXTURE_SIDE}")]
    Size {
        /// Width given.
        width: u32,
        /// Height given.
        height: u32,
    },
    /// The texel array does not hold width × height texels.
    #[error("a texture of {width} × {height} needs {} texels, got {got}", u64::from(*width) * u64::from(*height))]
    Length {
        /// Width given.
        width: u32,
        /// Height given.
        height: u32,
        /// Texels given.
        got: usize,
    },
    /// A texel value is NaN, infinite or negative.
    #[error("texel ({x}, {y}) is {value:?}: values must be finite and non-negative")]
    Value {
        /// Column.
        x: u32,
        /// Row.
        y: u32,
        /// The texel.
        value: [f32; 3],
    },
}

impl Texture {
    /// A texture of `width` × `height` texels, row-major from the top-left.
    ///
    /// # Errors
    /// A side of 0 or above [`MAX_TEXTURE_SIDE`], the wrong number of texels, or a texel that is
    /// not finite and non-negative.
    pub fn new(width: u32, height: u32, texels: Vec<[f32; 3]>) -> Result<Texture, TextureError> {
        let side = 1..=MAX_TEXTURE_SIDE;
        if !side.contains(&width) || !side.contains(&height) {
            return Err(TextureError::Size { width, height });
        }
        if texels.len() as u64 != u64::from(width) * u64::from(height) {
            return Err(TextureError::Length {
                width,
                height,
                got: texels.len(),
            });
        }
        if let Some(i) = texels
            .iter()
            .position(|t| !t.iter().all(|c| c.is_finite() && *c >= 0.0))
        {
            return Err(TextureError::Value {
                x: i as u32 % width,
                y: i as u32 / width,
                value: texels[i],
            });
        }
        Ok(Texture {
            width,
            height,
            texels,
        })
    }

    /// A texture of observed radiance ([`crate::shading::bake`]): any finite value (linear sRGB
    /// can be negative out of gamut).
    pub(crate) fn baked(width: u32, height: u32, texels: Vec<[f32; 3]>) -> Texture {
        assert_eq!(
            texels.len(),
            width as usize * height as usize,
            "one texel per place"
        );
        Texture {
            width,
            height,
            texels,
        }
    }

    /// Width in texels.
    pub fn width(&self) -> u32 {
        self.width
    }

    /// Height in texels.
    pub fn height(&self) -> u32 {
        self.height
    }

    /// The texels, row-major from the top-left.
    pub fn texels(&self) -> &[[f32; 3]] {
        &self.texels
    }

    /// Texel (`x`, `y`).
    #[inline]
    pub fn texel(&self, x: u32, y: u32) -> DVec3 {
        let t = self.texels[y as usize * self.width as usize + x as usize];
        DVec3::new(f64::from(t[0]), f64::from(t[1]), f64::from(t[2]))
    }

    /// The bilinear sample at texture coordinates `uv`, clamped to the edge texels.
    pub fn sample(&self, uv: DVec2) -> DVec3 {
        let (w, h) = (f64::from(self.width), f64::from(self.height));
        // Texel space with texel centres at integers.
        let x = (uv.x * w - 0.5).clamp(0.0, w - 1.0);
        let y = (uv.y * h - 0.5).clamp(0.0, h - 1.0);
        let (x0, y0) = (x.floor(), y.floor());
        let (fx, fy) = (x - x0, y - y0);
        let (x0, y0) = (x0 as u32, y0 as u32);
        let (x1, y1) = ((x0 + 1).min(self.width - 1), (y0 + 1).min(self.height - 1));
        let top = self.texel(x0, y0) * (1.0 - fx) + self.texel(x1, y0) * fx;
        let bottom = self.texel(x0, y1) * (1.0 - fx) + self.texel(x1, y1) * fx;
        top * (1.0 - fy) + bottom * fy
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn two_by_two() -> Texture {
        Texture::new(
            2,
            2,
            vec![[0.0; 3], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
        )
        .unwrap()
    }

    #[test]
    fn samples_at_texel_centres_are_the_texels() {
        let t = two_by_two();
        for (x, y) in [(0, 0), (1, 0), (0, 1), (1, 1)] {
            let uv = DVec2::new((x as f64 + 0.5) / 2.0, (y as f64 + 0.5) / 2.0);
            assert_eq!(t.sample(uv), t.texel(x, y));
        }
    }

    #[test]
    fn bilinear_between_centres_and_clamped_outside() {
        let t = two_by_two();
        // Midway between all four centres: their mean.
        let mid = t.sample(DVec2::splat(0.5));
        assert!(
            (mid - DVec3::splat(0.25)).abs().max_element() < 1e-15,
            "{mid}"
        );
        // A quarter of the way from texel (0,0)'s centre to (1,0)'s.
        let q = t.sample(DVec2::new(0.375, 0.25));
        assert!(
            (q - DVec3::new(0.25, 0.0, 0.0)).abs().max_element() < 1e-15,
            "{q}"
        );
        // Corners and beyond clamp to the corner texels.
        assert_eq!(t.sample(DVec2::new(0.0, 0.0)), t.texel(0, 0));
        assert_eq!(t.sample(DVec2::new(1.0, 1.0)), t.texel(1, 1));
        assert_eq!(t.sample(DVec2::new(-3.0, 7.0)), t.texel(0, 1));
    }

    #[test]
    fn bad_textures_are_refused() {
        assert!(matches!(
            Texture::new(0, 4, vec![]),
            Err(TextureError::Size { .. })
        ));
        assert!(matches!(
            Texture::new(MAX_TEXTURE_SIDE + 1, 1, vec![]),
            Err(TextureError::Size { .. })
        ));
        assert!(matches!(
            Texture::new(2, 2, vec![[0.0; 3]; 3]),
            Err(TextureError::Length { got: 3, .. })
        ));
        let mut texels = vec![[0.5; 3]; 6];
        texels[4] = [0.1, f32::NAN, 0.0];
        assert!(matches!(
            Texture::new(3, 2, texels),
            Err(TextureError::Value { x: 1, y: 1, .. })
        ));
        assert!(matches!(
            Texture::new(1, 1, vec![[0.0, -1.0, 0.0]]),
            Err(TextureError::Value { x: 0, y: 0, .. })
        ));
    }
}
