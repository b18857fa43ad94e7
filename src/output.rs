//! Rendered pixels and image files: PNG for 8-bit, OpenEXR or Radiance HDR for float.

use std::path::{Path, PathBuf};

use image::{ImageFormat, Rgba32FImage, RgbaImage};

use crate::error::{Error, Result};
use crate::scene::{Encoding, Tonemap};

/// A frame read back from the GPU.
#[derive(Debug, Clone)]
pub enum Pixels {
    /// 8-bit RGBA, sRGB-encoded.
    Ldr(RgbaImage),
    /// Linear float RGBA.
    Hdr(Rgba32FImage),
}

pub fn srgb_to_linear(c: f32) -> f32 {
    if c <= 0.04045 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}

pub fn linear_to_srgb(c: f32) -> f32 {
    let c = if c.is_nan() { 0.0 } else { c.clamp(0.0, 1.0) };
    if c <= 0.003_130_8 {
        c * 12.92
    } else if c >= 1.0 {
        1.0 // the formula gives 0.99999994 in f32
    } else {
        1.055 * c.powf(1.0 / 2.4) - 0.055
    }
}

/// Lays equally sized images out in a grid, `columns` wide, row by row: for side-by-side
/// comparisons. Empty input gives a 1x1 black image.
pub fn tile(images: &[RgbaImage], columns: u32) -> RgbaImage {
    let Some(first) = images.first() else { return RgbaImage::new(1, 1) };
    let (w, h) = first.dimensions();
    let columns = columns.max(1);
    let rows = (images.len() as u32).div_ceil(columns);
    let mut out = RgbaImage::new(w * columns.min(images.len() as u32), h * rows);
    for (i, img) in images.iter().enumerate() {
        let (x, y) = ((i as u32 % columns) * w, (i as u32 / columns) * h);
        image::imageops::overlay(&mut out, img, x as i64, y as i64);
    }
    out
}

/// Tone maps linear HDR pixels and encodes them to 8 bits.
pub fn encode(hdr: &Rgba32FImage, tonemap: Tonemap, exposure: f32, encoding: Encoding) -> RgbaImage {
    let map = |c: f32| {
        let c = if c.is_finite() {
            (c * exposure).max(0.0)
        } else if c > 0.0 {
            f32::MAX
        } else {
            0.0
        };
        let t = match tonemap {
            Tonemap::None => c,
            Tonemap::Reinhard => c / (1.0 + c),
            // Narkowicz 2015, the ACES filmic curve fitted.
            Tonemap::Aces => (c * (2.51 * c + 0.03)) / (c * (2.43 * c + 0.59) + 0.14),
        };
        let t = if t.is_finite() { t.clamp(0.0, 1.0) } else { 1.0 };
        let e = match encoding {
            Encoding::Srgb => linear_to_srgb(t),
            Encoding::Gamma22 => t.powf(1.0 / 2.2),
        };
        (e * 255.0 + 0.5) as u8
    };
    RgbaImage::from_fn(hdr.width(), hdr.height(), |x, y| {
        let p = hdr.get_pixel(x, y).0;
        image::Rgba([map(p[0]), map(p[1]), map(p[2]), (p[3].clamp(0.0, 1.0) * 255.0 + 0.5) as u8])
    })
}

impl Pixels {
    pub fn dimensions(&self) -> (u32, u32) {
        match self {
            Pixels::Ldr(i) => i.dimensions(),
            Pixels::Hdr(i) => i.dimensions(),
        }
    }

    /// As 8-bit sRGB; float pixels are clamped to [0, 1] and encoded.
    pub fn to_rgba8(&self) -> RgbaImage {
        match self {
            Pixels::Ldr(i) => i.clone(),
            Pixels::Hdr(i) => RgbaImage::from_fn(i.width(), i.height(), |x, y| {
                let p = i.get_pixel(x, y).0;
                let q = |v: f32| (v * 255.0 + 0.5) as u8;
                image::Rgba([q(linear_to_srgb(p[0])), q(linear_to_srgb(p[1])), q(linear_to_srgb(p[2])), q(p[3].clamp(0.0, 1.0))])
            }),
        }
    }

    /// As linear float; 8-bit pixels are decoded from sRGB.
    pub fn to_rgba32f(&self) -> Rgba32FImage {
        match self {
            Pixels::Hdr(i) => i.clone(),
            Pixels::Ldr(i) => Rgba32FImage::from_fn(i.width(), i.height(), |x, y| {
                let p = i.get_pixel(x, y).0;
                let f = |v: u8| srgb_to_linear(v as f32 / 255.0);
                image::Rgba([f(p[0]), f(p[1]), f(p[2]), p[3] as f32 / 255.0])
            }),
        }
    }

    /// Writes the file named by `path`, choosing the format by its extension (`.png`,
    /// `.exr`, `.hdr`). The file is written beside its final name and renamed into place,
    /// so an existing file is never left half-overwritten.
    pub fn save(&self, path: &Path) -> Result<()> {
        let format = ImageFormat::from_path(path).map_err(|e| Error::Encode { path: path.into(), source: e })?;
        let tmp = temp_name(path);
        let written = match format {
            ImageFormat::Png => self.to_rgba8().save_with_format(&tmp, format),
            ImageFormat::OpenExr => self.to_rgba32f().save_with_format(&tmp, format),
            ImageFormat::Hdr => image::DynamicImage::ImageRgba32F(self.to_rgba32f()).to_rgb32f().save_with_format(&tmp, format),
            _ => {
                return Err(Error::invalid(
                    format!("output {}", path.display()),
                    "unsupported extension; use .png (8-bit) or .exr / .hdr (float)",
                ))
            }
        };
        if let Err(source) = written {
            let _ = std::fs::remove_file(&tmp);
            return Err(Error::Encode { path: path.into(), source });
        }
        std::fs::rename(&tmp, path).map_err(|source| Error::Write { path: path.into(), source })
    }
}

fn temp_name(path: &Path) -> PathBuf {
    let mut name = path.file_name().map(|n| n.to_os_string()).unwrap_or_default();
    name.push(".partial");
    let mut tmp = path.with_file_name(name);
    // Keep the real extension last so the encoder is chosen by the right format.
    if let Some(ext) = path.extension() {
        tmp.set_extension(format!("partial.{}", ext.to_string_lossy()));
    }
    tmp
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn srgb_round_trip() {
        for i in 0..=255u8 {
            let c = i as f32 / 255.0;
            let back = linear_to_srgb(srgb_to_linear(c));
            assert!((back - c).abs() < 1e-5, "{i}: {back}");
        }
        assert_eq!(linear_to_srgb(f32::NAN), 0.0);
        assert_eq!(linear_to_srgb(10.0), 1.0);
    }

    #[test]
    fn tone_maps_stay_in_range_and_are_monotonic() {
        let values = [0.0f32, 0.01, 0.5, 1.0, 4.0, 1e6, f32::INFINITY, f32::NAN, -1.0];
        for tm in [Tonemap::None, Tonemap::Reinhard, Tonemap::Aces] {
            let img = Rgba32FImage::from_fn(values.len() as u32, 1, |x, _| image::Rgba([values[x as usize]; 4]));
            let out = encode(&img, tm, 1.0, Encoding::Srgb);
            let reds: Vec<u8> = out.pixels().map(|p| p.0[0]).collect();
            assert!(reds[..7].windows(2).all(|w| w[0] <= w[1]), "{tm:?}: {reds:?}");
            assert_eq!((reds[7], reds[8]), (0, 0), "{tm:?}: NaN and negatives go to black");
            assert_eq!(reds[6], 255, "{tm:?}: infinity saturates");
        }
        let g = encode(&Rgba32FImage::from_pixel(1, 1, image::Rgba([0.5; 4])), Tonemap::None, 1.0, Encoding::Gamma22);
        assert_eq!(g.get_pixel(0, 0).0[0], (0.5f32.powf(1.0 / 2.2) * 255.0 + 0.5) as u8);
    }

    #[test]
    fn temp_name_keeps_extension() {
        assert_eq!(temp_name(Path::new("out/a.png")), Path::new("out/a.png.partial.png"));
    }
}
