//! [`Gray`]: an 8-bit grey image, read from PGM or PNG and written as both.
//!
//! Colour PNGs are turned grey with ITU-R 601 luma, L = (299 R + 587 G +
//! 114 B) / 1000 rounded down, the conversion the shared Tsukuba PGMs were
//! made with (Pillow's `convert('L')`), so a PNG and its PGM give the same
//! pixels.

use crate::error::ScenarioError;
use std::path::Path;

/// An 8-bit grey image, row-major.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Gray {
    /// Width in pixels.
    pub width: usize,
    /// Height in pixels.
    pub height: usize,
    /// Pixels, row by row.
    pub pixels: Vec<u8>,
}

impl Gray {
    /// A black image.
    pub fn new(width: usize, height: usize) -> Gray {
        Gray { width, height, pixels: vec![0; width * height] }
    }

    /// Pixel at (x, y).
    pub fn at(&self, x: usize, y: usize) -> u8 {
        self.pixels[y * self.width + x]
    }

    /// Read a PGM or PNG file.
    pub fn read(path: &Path) -> Result<Gray, ScenarioError> {
        let err = |message: String| ScenarioError::Image { path: path.display().to_string(), message };
        let bytes = std::fs::read(path).map_err(|e| err(format!("cannot read: {e}")))?;
        let img = image::load_from_memory(&bytes).map_err(|e| err(format!("not a PGM or PNG image: {e}")))?;
        let (width, height) = (img.width() as usize, img.height() as usize);
        let pixels = match img {
            image::DynamicImage::ImageLuma8(g) => g.into_raw(),
            other => other
                .to_rgb8()
                .pixels()
                .map(|p| ((299 * p[0] as u32 + 587 * p[1] as u32 + 114 * p[2] as u32) / 1000) as u8)
                .collect(),
        };
        Ok(Gray { width, height, pixels })
    }

    /// The image as binary PGM (P5) bytes.
    pub fn pgm(&self) -> Vec<u8> {
        let mut out = format!("P5\n{} {}\n255\n", self.width, self.height).into_bytes();
        out.extend_from_slice(&self.pixels);
        out
    }

    /// The image as PNG bytes.
    pub fn png(&self) -> Vec<u8> {
        let mut out = std::io::Cursor::new(Vec::new());
        let img = image::GrayImage::from_raw(self.width as u32, self.height as u32, self.pixels.clone());
        if let Some(img) = img {
            let _ = img.write_to(&mut out, image::ImageFormat::Png);
        }
        out.into_inner()
    }
}
