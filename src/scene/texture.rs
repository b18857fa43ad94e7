//! Texture images from files through `image`, with decoder limits against decompression
//! bombs. Colour images become 8-bit RGBA (sRGB or linear); Radiance HDR and OpenEXR stay
//! linear float.

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::gpu::ColorFormat;

/// How a texture's values are encoded.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ColorSpace {
    /// Colour data, decoded to linear by the sampler.
    Srgb,
    /// Data (normals, heights) used as stored.
    Linear,
}

/// Larger than any device's maxImageDimension2D that Ashlar has met; the device's own limit
/// is checked again at upload.
pub const MAX_DIMENSION: u32 = 16384;
/// The most a decoder may allocate for one image: 8192 x 8192 RGBA8 twice over, or a
/// 4096 x 4096 float environment map; a decompression bomb's claim beyond it is refused
/// before its pixels are allocated.
pub const MAX_DECODE_BYTES: u64 = 512 << 20;

#[derive(Debug, Clone, PartialEq)]
pub struct TextureData {
    pub width: u32,
    pub height: u32,
    pub format: ColorFormat,
    /// Tightly packed rows of `format`.
    pub pixels: Vec<u8>,
}

/// The largest image file read.
pub const MAX_FILE_BYTES: u64 = 1 << 30;

/// Decodes an image within the limits (`name` for errors): a header claiming 2^31 pixels or
/// a decompression bomb is refused before its pixels are allocated.
pub fn decode_image(bytes: &[u8], name: &str) -> Result<image::DynamicImage, String> {
    let reader = image::ImageReader::new(std::io::Cursor::new(bytes));
    let mut reader = reader.with_guessed_format().map_err(|e| format!("texture {name}: {e}"))?;
    let mut limits = image::Limits::default();
    limits.max_image_width = Some(MAX_DIMENSION);
    limits.max_image_height = Some(MAX_DIMENSION);
    limits.max_alloc = Some(MAX_DECODE_BYTES);
    reader.limits(limits);
    reader.decode().map_err(|e| format!("texture {name}: {e}"))
}

/// Reads an image file; `Err` names the file and the problem.
pub fn load(path: &Path, space: ColorSpace) -> Result<TextureData, String> {
    let name = path.display().to_string();
    let bytes = crate::files::read_input(path, MAX_FILE_BYTES).map_err(|e| format!("texture {name}: cannot open: {e}"))?;
    from_image(decode_image(&bytes, &name)?, &name, space)
}

/// An image as a texture in the slot's colour space.
pub fn from_image(img: image::DynamicImage, name: &str, space: ColorSpace) -> Result<TextureData, String> {
    let (width, height) = (img.width(), img.height());
    if width == 0 || height == 0 {
        return Err(format!("texture {name}: the image is {width}x{height}"));
    }
    let float = matches!(img.color(), image::ColorType::Rgb32F | image::ColorType::Rgba32F);
    Ok(if float {
        // HDR and EXR hold linear values whatever the slot asks.
        TextureData { width, height, format: ColorFormat::Rgba32F, pixels: bytemuck::cast_slice(img.to_rgba32f().as_raw()).to_vec() }
    } else {
        // RGB images are expanded to RGBA: 3-channel formats lack blit support on lavapipe
        // (and many GPUs), and RGBA keeps one upload and mip path for everything.
        let format = if space == ColorSpace::Srgb { ColorFormat::Rgba8Srgb } else { ColorFormat::Rgba8Unorm };
        TextureData { width, height, format, pixels: img.to_rgba8().into_raw() }
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bad_files_name_the_file() {
        let dir = std::env::temp_dir().join(format!("ashlar-tex-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let missing = load(&dir.join("nope.png"), ColorSpace::Srgb).unwrap_err();
        assert!(missing.contains("nope.png") && missing.contains("cannot open"), "{missing}");
        let corrupt = dir.join("corrupt.png");
        std::fs::write(&corrupt, b"\x89PNG\r\n\x1a\nnot really").unwrap();
        assert!(load(&corrupt, ColorSpace::Srgb).unwrap_err().contains("corrupt.png"));
        // A PNG header claiming 100000x100000 pixels: refused by the limits, not allocated.
        let crc32 = |bytes: &[u8]| {
            let mut c = !0u32;
            for b in bytes {
                c ^= *b as u32;
                for _ in 0..8 {
                    c = if c & 1 != 0 { 0xEDB8_8320 ^ (c >> 1) } else { c >> 1 };
                }
            }
            !c
        };
        let mut ihdr = b"IHDR".to_vec();
        ihdr.extend(100_000u32.to_be_bytes());
        ihdr.extend(100_000u32.to_be_bytes());
        ihdr.extend([8, 6, 0, 0, 0]);
        let mut bomb = b"\x89PNG\r\n\x1a\n\x00\x00\x00\x0d".to_vec();
        bomb.extend(&ihdr);
        bomb.extend(crc32(&ihdr).to_be_bytes());
        let path = dir.join("bomb.png");
        std::fs::write(&path, bomb).unwrap();
        let e = load(&path, ColorSpace::Srgb).unwrap_err();
        assert!(e.contains("bomb.png") && e.to_lowercase().contains("limit"), "{e}");
        let ok = dir.join("ok.png");
        image::RgbImage::from_pixel(3, 2, image::Rgb([10, 20, 30])).save(&ok).unwrap();
        let t = load(&ok, ColorSpace::Linear).unwrap();
        assert_eq!((t.width, t.height, t.format, t.pixels.len()), (3, 2, ColorFormat::Rgba8Unorm, 24));
        assert_eq!(&t.pixels[..4], &[10, 20, 30, 255]);
        let _ = std::fs::remove_dir_all(&dir);
    }

    /// assets/tiles.jpg was written by another encoder (libjpeg-turbo through Pillow, quality
    /// 95, 4:4:4) from a closed form: 4x4 tiles of 64 px, colour (tx + ty) mod 4 of four,
    /// 4-px grey grout at each tile's top and left. Its tile interiors must decode to those
    /// colours within JPEG's error.
    #[test]
    fn a_real_jpeg_decodes_to_the_pattern_it_was_made_from() {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/tiles.jpg");
        let t = load(&path, ColorSpace::Srgb).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!((t.width, t.height, t.format), (256, 256, ColorFormat::Rgba8Srgb));
        let colors = [[200, 60, 40], [40, 160, 70], [50, 80, 200], [230, 200, 60]];
        let mut worst = 0i32;
        for y in 0..256usize {
            for x in 0..256usize {
                // Interiors only: JPEG rings for a few pixels at each sharp edge.
                let (ix, iy) = (x % 64, y % 64);
                if !(12..60).contains(&ix) || !(12..60).contains(&iy) {
                    continue;
                }
                let want = colors[(x / 64 + y / 64) % 4];
                let got = &t.pixels[(y * 256 + x) * 4..][..4];
                for c in 0..3 {
                    worst = worst.max((got[c] as i32 - want[c]).abs());
                }
                assert_eq!(got[3], 255);
            }
        }
        assert!(worst <= 4, "tile interiors differ from the source by up to {worst} levels");
    }
}
