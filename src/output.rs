//! Rendered pixels and image files: PNG for 8-bit, OpenEXR or Radiance HDR for float.

use std::path::Path;

use image::{ImageFormat, Rgba32FImage, RgbaImage};

use crate::error::{Error, Result};
use crate::scene::{Encoding, Tonemap};

/// A frame read back from the GPU.
#[derive(Debug, Clone, PartialEq)]
pub enum Pixels {
    /// 8-bit RGBA, sRGB-encoded.
    Ldr(RgbaImage),
    /// Linear float RGBA.
    Hdr(Rgba32FImage),
}

pub use crate::color::{linear_to_srgb, srgb_to_linear};
pub use crate::files::write_file;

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
    let mut out = RgbaImage::new(hdr.width(), hdr.height());
    encode_into(hdr, tonemap, exposure, encoding, &mut out);
    out
}

/// `encode` into an image of the same size (the caller checks the size).
pub fn encode_into(hdr: &Rgba32FImage, tonemap: Tonemap, exposure: f32, encoding: Encoding, out: &mut RgbaImage) {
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
    for (o, p) in out.pixels_mut().zip(hdr.pixels()) {
        let p = p.0;
        *o = image::Rgba([map(p[0]), map(p[1]), map(p[2]), (p[3].clamp(0.0, 1.0) * 255.0 + 0.5) as u8]);
    }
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
            Pixels::Ldr(i) => crate::color::srgb8_to_linear(i),
        }
    }

    /// Writes the file named by `path`, choosing the format by its extension (`.png`,
    /// `.exr`, `.hdr`). The image is encoded in memory first and the file written beside its
    /// final name and renamed into place (`write_file`), so a failure leaves nothing new and
    /// an existing file untouched.
    pub fn save(&self, path: &Path) -> Result<()> {
        write_file(path, &self.encode(path)?)
    }

    /// The bytes `save` writes to `path` (its extension picks the format).
    pub fn encode(&self, path: &Path) -> Result<Vec<u8>> {
        let format = output_format(path)?;
        let mut bytes = std::io::Cursor::new(Vec::new());
        let encoded = match format {
            ImageFormat::Png => self.to_rgba8().write_to(&mut bytes, format),
            ImageFormat::OpenExr => self.to_rgba32f().write_to(&mut bytes, format),
            _ => image::DynamicImage::ImageRgba32F(self.to_rgba32f()).to_rgb32f().write_to(&mut bytes, format),
        };
        encoded.map_err(|cause| Error::Encode { path: path.into(), cause })?;
        Ok(bytes.into_inner())
    }
}

/// The image format an output path names: `.png`, `.exr` or `.hdr`, else an error that
/// names the path. Pure, so callers check it before any rendering starts.
pub fn output_format(path: &Path) -> Result<ImageFormat> {
    let ext = path.extension().map(|e| e.to_string_lossy().to_lowercase()).unwrap_or_default();
    match ext.as_str() {
        "png" => Ok(ImageFormat::Png),
        "exr" => Ok(ImageFormat::OpenExr),
        "hdr" => Ok(ImageFormat::Hdr),
        _ => Err(Error::invalid(
            format!("output {}", path.display()),
            format!(
                "unsupported extension {}; use .png (8-bit) or .exr / .hdr (float)",
                if ext.is_empty() { "(none)".to_string() } else { format!(".{ext}") }
            ),
        )),
    }
}

/// Checks, before any work, that an image can be written at `path`: a supported extension,
/// not a directory, and a parent folder that exists (or that `create_parent` will make).
pub fn check_output_path(path: &Path, create_parent: bool) -> Result<()> {
    output_format(path)?;
    check_writable(path, create_parent)
}

/// `path` is not a directory, and its folder exists or will be made.
pub fn check_writable(path: &Path, create_parent: bool) -> Result<()> {
    let fail = |problem: &str| Error::invalid(format!("output {}", path.display()), problem);
    if path.is_dir() {
        return Err(fail("is a directory; give a file name"));
    }
    let parent = path.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
    if !create_parent && !parent.is_dir() {
        return Err(fail(&format!("its folder {} does not exist", parent.display())));
    }
    Ok(())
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

    fn listing(dir: &Path) -> Vec<(String, Vec<u8>)> {
        let mut v: Vec<_> = std::fs::read_dir(dir)
            .unwrap()
            .map(|e| {
                let e = e.unwrap();
                let bytes = if e.path().is_file() { std::fs::read(e.path()).unwrap() } else { Vec::new() };
                (e.file_name().to_string_lossy().into_owned(), bytes)
            })
            .collect();
        v.sort();
        v
    }

    #[test]
    fn a_failed_write_leaves_nothing_new_and_clobbers_nothing() {
        let dir = std::env::temp_dir().join(format!("ashlar-out-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(dir.join("taken.png")).unwrap();
        std::fs::write(dir.join("kept.png"), b"earlier picture").unwrap();
        let before = listing(&dir);
        let px = Pixels::Ldr(RgbaImage::new(2, 2));
        // A directory where the file should go; a folder that does not exist; a bad extension.
        for (path, says) in [
            (dir.join("taken.png"), "directory"),
            (dir.join("missing/a.png"), "No such file"),
            (dir.join("kept.bmp"), "unsupported extension .bmp"),
        ] {
            let e = px.save(&path).unwrap_err().to_string();
            assert!(e.contains(&path.display().to_string()) && e.contains(says), "{e}");
            assert_eq!(listing(&dir), before, "{}: nothing new, nothing clobbered", path.display());
        }
        assert!(check_output_path(&dir.join("taken.png"), false).unwrap_err().to_string().contains("is a directory"));
        assert!(check_output_path(&dir.join("missing/a.png"), false).unwrap_err().to_string().contains("does not exist"));
        assert!(check_output_path(&dir.join("missing/a.png"), true).is_ok());
        assert!(check_output_path(&dir.join("a.BMP"), true).unwrap_err().to_string().contains(".bmp"));
        // A good write replaces the file whole and leaves no temporary beside it.
        px.save(&dir.join("kept.png")).unwrap();
        let after = listing(&dir);
        assert_eq!(after.len(), before.len());
        assert!(after.iter().any(|(n, b)| n == "kept.png" && b.starts_with(b"\x89PNG")));
        let _ = std::fs::remove_dir_all(&dir);
    }
}
