//! Image metrics against a reference: FLIP (perceptual, NVIDIA's), PSNR, SSIM, maximum
//! absolute difference. Pure: no GPU, no files.

use image::{GrayImage, RgbImage, RgbaImage};
use serde::{Deserialize, Serialize};

use ashlar::error::{Error, Result};

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Metrics {
    /// Mean FLIP error over all pixels, 0 (same) ..= 1.
    pub flip_mean: f64,
    pub flip_p50: f64,
    pub flip_p95: f64,
    pub flip_p99: f64,
    pub flip_max: f64,
    /// Peak signal-to-noise ratio over RGB, dB; infinite for identical images.
    pub psnr: f64,
    /// Structural similarity of the luma, 1 for identical images.
    pub ssim: f64,
    /// The largest difference in any channel, 0..=255.
    pub max_abs: u8,
}

/// FLIP's default: a 0.7 m wide 4K monitor viewed from 0.7 m (67 pixels per degree).
pub const PIXELS_PER_DEGREE: f32 = nv_flip::DEFAULT_PIXELS_PER_DEGREE;

fn rgb(img: &RgbaImage) -> RgbImage {
    image::DynamicImage::ImageRgba8(img.clone()).to_rgb8()
}

fn check_sizes(actual: &RgbaImage, reference: &RgbaImage) -> Result<()> {
    if actual.dimensions() != reference.dimensions() {
        return Err(Error::invalid(
            "image comparison",
            format!("actual is {:?} but the reference is {:?}", actual.dimensions(), reference.dimensions()),
        ));
    }
    Ok(())
}

/// The per-pixel FLIP error map, row-major, each in 0..=1.
pub fn flip_map(actual: &RgbaImage, reference: &RgbaImage) -> Result<Vec<f32>> {
    check_sizes(actual, reference)?;
    let (w, h) = actual.dimensions();
    let r = nv_flip::FlipImageRgb8::with_data(w, h, &rgb(reference));
    let t = nv_flip::FlipImageRgb8::with_data(w, h, &rgb(actual));
    Ok(nv_flip::flip(r, t, PIXELS_PER_DEGREE).to_vec())
}

/// The relative MSE of the luminance of `actual` against `reference` (float pictures):
/// the mean over pixels of (x - y)^2 / (y^2 + eps), eps = `REL_MSE_EPSILON`.
pub fn rel_mse(actual: &image::Rgba32FImage, reference: &image::Rgba32FImage) -> Result<f64> {
    if actual.dimensions() != reference.dimensions() {
        return Err(Error::invalid(
            "image comparison",
            format!("actual is {:?} but the reference is {:?}", actual.dimensions(), reference.dimensions()),
        ));
    }
    let lum = |p: &image::Rgba<f32>| ashlar::color::luminance([0, 1, 2].map(|c| p.0[c] as f64));
    let eps = ashlar::scene::render_settings::REL_MSE_EPSILON;
    let n = actual.pixels().count().max(1) as f64;
    Ok(actual.pixels().zip(reference.pixels()).map(|(a, r)| (lum(a) - lum(r)).powi(2) / (lum(r).powi(2) + eps)).sum::<f64>() / n)
}

/// The FLIP error map as a picture (the magma colour map: black is no difference).
pub fn flip_heatmap(actual: &RgbaImage, reference: &RgbaImage) -> Result<RgbaImage> {
    check_sizes(actual, reference)?;
    let (w, h) = actual.dimensions();
    let r = nv_flip::FlipImageRgb8::with_data(w, h, &rgb(reference));
    let t = nv_flip::FlipImageRgb8::with_data(w, h, &rgb(actual));
    let colored = nv_flip::flip(r, t, PIXELS_PER_DEGREE).apply_color_lut(&nv_flip::magma_lut()).to_vec();
    let rgb = RgbImage::from_raw(w, h, colored).ok_or_else(|| Error::invalid("FLIP heat map", "unexpected size"))?;
    Ok(image::DynamicImage::ImageRgb8(rgb).to_rgba8())
}

fn percentile(sorted: &[f32], p: f64) -> f64 {
    if sorted.is_empty() {
        return 0.0;
    }
    let i = ((sorted.len() - 1) as f64 * p).round() as usize;
    sorted[i.min(sorted.len() - 1)] as f64
}

fn luma(img: &RgbaImage) -> GrayImage {
    image::DynamicImage::ImageRgba8(img.clone()).to_luma8()
}

pub fn measure(actual: &RgbaImage, reference: &RgbaImage) -> Result<Metrics> {
    check_sizes(actual, reference)?;
    let mut flip = flip_map(actual, reference)?;
    let flip_mean = flip.iter().map(|v| *v as f64).sum::<f64>() / flip.len().max(1) as f64;
    flip.sort_by(f32::total_cmp);
    let (mut sq, mut max_abs) = (0f64, 0u8);
    for (a, r) in actual.pixels().zip(reference.pixels()) {
        for c in 0..4 {
            let d = a.0[c].abs_diff(r.0[c]);
            max_abs = max_abs.max(d);
            if c < 3 {
                sq += (d as f64) * (d as f64);
            }
        }
    }
    let mse = sq / (3.0 * (actual.width() as f64 * actual.height() as f64).max(1.0));
    let psnr = if mse == 0.0 { f64::INFINITY } else { 10.0 * (255.0f64 * 255.0 / mse).log10() };
    // SSIM needs windows of 8x8; smaller images fall back to exact equality.
    let ssim = if actual.width() >= 8 && actual.height() >= 8 {
        image_compare::gray_similarity_structure(&image_compare::Algorithm::MSSIMSimple, &luma(actual), &luma(reference))
            .map_err(|e| Error::invalid("SSIM", e.to_string()))?
            .score
    } else if actual == reference {
        1.0
    } else {
        0.0
    };
    Ok(Metrics {
        flip_mean,
        flip_p50: percentile(&flip, 0.50),
        flip_p95: percentile(&flip, 0.95),
        flip_p99: percentile(&flip, 0.99),
        flip_max: percentile(&flip, 1.0),
        psnr,
        ssim,
        max_abs,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use image::Rgba;

    fn checker(w: u32, h: u32, shift: u8) -> RgbaImage {
        RgbaImage::from_fn(w, h, |x, y| {
            let v: u8 = if (x / 4 + y / 4) % 2 == 0 { 200 } else { 40 };
            Rgba([v.saturating_add(shift), v, v, 255])
        })
    }

    #[test]
    fn identical_images_have_no_error() {
        let a = checker(32, 32, 0);
        let m = measure(&a, &a).unwrap();
        assert_eq!((m.flip_mean, m.flip_max, m.max_abs), (0.0, 0.0, 0));
        assert!(m.psnr.is_infinite() && (m.ssim - 1.0).abs() < 1e-9);
    }

    #[test]
    fn errors_grow_with_the_difference() {
        let a = checker(32, 32, 0);
        let small = measure(&checker(32, 32, 4), &a).unwrap();
        let large = measure(&checker(32, 32, 40), &a).unwrap();
        assert!(small.flip_mean > 0.0 && large.flip_mean > small.flip_mean, "{small:?} {large:?}");
        assert!(large.psnr < small.psnr && small.max_abs == 4 && large.max_abs == 40);
        let inverted = RgbaImage::from_fn(32, 32, |x, y| {
            let p = a.get_pixel(x, y).0;
            Rgba([255 - p[0], 255 - p[1], 255 - p[2], 255])
        });
        let m = measure(&inverted, &a).unwrap();
        assert!(m.ssim < 0.5 && m.flip_mean > 0.3, "{m:?}");
        assert!(flip_heatmap(&inverted, &a).unwrap().dimensions() == (32, 32));
    }
}
