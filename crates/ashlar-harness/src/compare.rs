//! Comparing a rendered image with a reference. Pure: no GPU, no files.

use image::{Rgba, RgbaImage};

use ashlar::error::{Error, Result};

/// When two images count as the same picture.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tolerance {
    /// A pixel is "different" when any channel differs by more than this (0..=255).
    pub max_channel_diff: u8,
    /// The fraction of pixels allowed to be different.
    pub max_different_fraction: f64,
}

impl Tolerance {
    /// For golden images rendered by the same driver on another CPU: llvmpipe's sRGB
    /// encoding can differ in the lowest bit between CPU vendors, and edge coverage can
    /// move a handful of pixels.
    pub const GOLDEN: Tolerance = Tolerance { max_channel_diff: 2, max_different_fraction: 0.001 };
    pub const EXACT: Tolerance = Tolerance { max_channel_diff: 0, max_different_fraction: 0.0 };
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Comparison {
    pub max_channel_diff: u8,
    pub mean_abs_diff: f64,
    /// Pixels with some channel differing by more than the tolerance's channel bound.
    pub different_pixels: u64,
    pub pixels: u64,
    /// Peak signal-to-noise ratio over RGB in dB; infinite for identical images.
    pub psnr_db: f64,
    pub tolerance: Tolerance,
}

impl Comparison {
    pub fn different_fraction(&self) -> f64 {
        self.different_pixels as f64 / self.pixels.max(1) as f64
    }
    pub fn passes(&self) -> bool {
        self.different_fraction() <= self.tolerance.max_different_fraction
    }
}

impl std::fmt::Display for Comparison {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "max channel diff {}, mean abs diff {:.4}, {} of {} pixels differ by more than {} ({:.4}%, allowed {:.4}%), PSNR {:.2} dB",
            self.max_channel_diff,
            self.mean_abs_diff,
            self.different_pixels,
            self.pixels,
            self.tolerance.max_channel_diff,
            100.0 * self.different_fraction(),
            100.0 * self.tolerance.max_different_fraction,
            self.psnr_db
        )
    }
}

pub fn compare(actual: &RgbaImage, expected: &RgbaImage, tolerance: Tolerance) -> Result<Comparison> {
    if actual.dimensions() != expected.dimensions() {
        return Err(Error::invalid(
            "image comparison",
            format!("actual is {:?} but the reference is {:?}", actual.dimensions(), expected.dimensions()),
        ));
    }
    let (mut max, mut sum, mut sq, mut different) = (0u8, 0u64, 0u64, 0u64);
    for (a, e) in actual.pixels().zip(expected.pixels()) {
        let mut pixel_max = 0u8;
        for c in 0..4 {
            let d = a.0[c].abs_diff(e.0[c]);
            pixel_max = pixel_max.max(d);
            sum += d as u64;
            if c < 3 {
                sq += (d as u64) * (d as u64);
            }
        }
        max = max.max(pixel_max);
        if pixel_max > tolerance.max_channel_diff {
            different += 1;
        }
    }
    let pixels = actual.width() as u64 * actual.height() as u64;
    let mse = sq as f64 / (3 * pixels.max(1)) as f64;
    let psnr_db = if mse == 0.0 { f64::INFINITY } else { 10.0 * (255.0f64 * 255.0 / mse).log10() };
    Ok(Comparison {
        max_channel_diff: max,
        mean_abs_diff: sum as f64 / (4 * pixels.max(1)) as f64,
        different_pixels: different,
        pixels,
        psnr_db,
        tolerance,
    })
}

/// A picture of where two images differ: black where equal, brighter red the larger the
/// difference (amplified 4x so one-bit differences are still visible as dark red).
pub fn difference_image(actual: &RgbaImage, expected: &RgbaImage) -> RgbaImage {
    RgbaImage::from_fn(actual.width(), actual.height(), |x, y| {
        let (a, e) = (actual.get_pixel(x, y), expected.get_pixel_checked(x, y).copied().unwrap_or(Rgba([0; 4])));
        let d = (0..4).map(|c| a.0[c].abs_diff(e.0[c])).max().unwrap_or(0);
        let v = (d as u32 * 4).min(255) as u8;
        let floor = if d > 0 { 64u8.max(v) } else { 0 };
        Rgba([floor, 0, 0, 255])
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn identical_images_pass_exactly() {
        let a = RgbaImage::from_pixel(4, 4, Rgba([10, 20, 30, 255]));
        let c = compare(&a, &a, Tolerance::EXACT).unwrap();
        assert!(c.passes() && c.psnr_db.is_infinite() && c.max_channel_diff == 0);
    }

    #[test]
    fn counts_pixels_over_the_bound() {
        let a = RgbaImage::from_pixel(10, 10, Rgba([100, 100, 100, 255]));
        let mut b = a.clone();
        b.put_pixel(0, 0, Rgba([103, 100, 100, 255]));
        b.put_pixel(1, 0, Rgba([101, 100, 100, 255]));
        let c = compare(&b, &a, Tolerance { max_channel_diff: 2, max_different_fraction: 0.0 }).unwrap();
        assert_eq!((c.different_pixels, c.max_channel_diff), (1, 3));
        assert!(!c.passes());
        let c = compare(&b, &a, Tolerance { max_channel_diff: 2, max_different_fraction: 0.01 }).unwrap();
        assert!(c.passes());
        assert!(c.psnr_db.is_finite() && c.psnr_db > 40.0);
    }

    #[test]
    fn size_mismatch_is_an_error() {
        let a = RgbaImage::new(2, 2);
        let b = RgbaImage::new(3, 2);
        assert!(compare(&a, &b, Tolerance::EXACT).unwrap_err().to_string().contains("(2, 2)"));
    }
}
