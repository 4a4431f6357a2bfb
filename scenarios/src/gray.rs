//! [`Gray`]: an 8-bit grey image, read from PGM or PNG and written as both.
//!
//! Colour PNGs are turned grey with ITU-R 601 luma in Pillow's fixed point,
//! L = (19595 R + 38470 G + 7471 B + 2^15) >> 16 (`convert('L')`), the
//! conversion the shared Tsukuba and Adirondack PGMs were made with, so a PNG
//! and its PGM give the same pixels (every pixel of both pairs, checked
//! against the files when `../shared/data` is present).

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
        let err = |message: String| ScenarioError::Image { path: path.display().to_string(), message, at: None };
        let bytes = s40_mapping::files::read_bytes(path).map_err(|e| err(format!("cannot read: {e}")))?;
        let img = image::load_from_memory(&bytes).map_err(|e| err(format!("not a PGM or PNG image: {e}")))?;
        let (width, height) = (img.width() as usize, img.height() as usize);
        if width == 0 || height == 0 {
            return Err(err(format!("{width}x{height}: an image has at least one pixel each way")));
        }
        let pixels = match img {
            image::DynamicImage::ImageLuma8(g) => g.into_raw(),
            other => other
                .to_rgb8()
                .pixels()
                .map(|p| luma(p[0], p[1], p[2]))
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

/// ITU-R 601 luma as Pillow computes it (`ImagingConvert`, `L24 >> 16`).
pub fn luma(r: u8, g: u8, b: u8) -> u8 {
    ((19595 * r as u32 + 38470 * g as u32 + 7471 * b as u32 + 0x8000) >> 16) as u8
}

#[cfg(test)]
mod tests {
    #[test]
    fn an_empty_image_is_refused() {
        let dir = std::env::temp_dir().join(format!("s40-gray-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(dir.join("e.pgm"), "P15\n0").unwrap();
        let e = super::Gray::read(&dir.join("e.pgm")).unwrap_err().to_string();
        assert!(e.contains("5x0: an image has at least one pixel"), "{e}");
    }

    #[test]
    fn luma_matches_pillow() {
        // Values Pillow's convert('L') gives for these RGB pixels.
        assert_eq!(super::luma(255, 255, 255), 255);
        assert_eq!(super::luma(0, 0, 0), 0);
        assert_eq!(super::luma(255, 0, 0), 76);
        assert_eq!(super::luma(0, 255, 0), 150);
        assert_eq!(super::luma(0, 0, 255), 29);
        assert_eq!(super::luma(10, 20, 30), 18);
    }
}
