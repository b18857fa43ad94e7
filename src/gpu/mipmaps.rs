//! Mip chains: generated on the GPU with `vkCmdBlitImage`, level by level, where the format
//! supports linear blits; otherwise built on the CPU and uploaded level by level. The choice
//! is logged and reported, never a validation error.

use ash::vk;

use super::barrier::{self, ImageState};
use super::conv::ColorFormat;
use super::device::Device;
use super::image::Image;
use crate::color::{linear_to_srgb, srgb_to_linear};

/// Levels of a full chain: each `max(1, size >> 1)` down to 1x1.
pub fn level_count(width: u32, height: u32) -> u32 {
    32 - width.max(height).max(1).leading_zeros()
}

pub fn level_size(width: u32, height: u32, level: u32) -> (u32, u32) {
    ((width >> level).max(1), (height >> level).max(1))
}

/// Whether the device can blit-filter this format (checked, never assumed).
pub fn can_blit(device: &Device, format: vk::Format) -> bool {
    let needed = vk::FormatFeatureFlags::BLIT_SRC | vk::FormatFeatureFlags::BLIT_DST | vk::FormatFeatureFlags::SAMPLED_IMAGE_FILTER_LINEAR;
    device.format_properties(format).optimal_tiling_features.contains(needed)
}

fn level_range(image: &Image, level: u32) -> vk::ImageSubresourceRange {
    vk::ImageSubresourceRange { base_mip_level: level, level_count: 1, ..image.full_range() }
}

/// Records a linear blit of `src`'s level `src_level` (in TRANSFER_SRC) onto the whole of
/// `dst`'s level `dst_level` (in TRANSFER_DST). Halving a level this way samples exactly
/// between four texels: a 2x2 box filter. The format must support linear blits (`can_blit`).
pub fn blit_linear(dev: &ash::Device, cmd: vk::CommandBuffer, src: &Image, src_level: u32, dst: &Image, dst_level: u32) {
    let layers =
        |mip_level| vk::ImageSubresourceLayers { aspect_mask: vk::ImageAspectFlags::COLOR, mip_level, base_array_layer: 0, layer_count: 1 };
    let corner = |img: &Image, level: u32| {
        let (w, h) = level_size(img.desc.width, img.desc.height, level);
        vk::Offset3D { x: w as i32, y: h as i32, z: 1 }
    };
    let blit = vk::ImageBlit {
        src_subresource: layers(src_level),
        src_offsets: [vk::Offset3D::default(), corner(src, src_level)],
        dst_subresource: layers(dst_level),
        dst_offsets: [vk::Offset3D::default(), corner(dst, dst_level)],
    };
    // SAFETY: the caller has the levels in TRANSFER_SRC and TRANSFER_DST and checked that
    // the format supports linear blits.
    unsafe {
        dev.cmd_blit_image(
            cmd,
            src.raw,
            vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
            dst.raw,
            vk::ImageLayout::TRANSFER_DST_OPTIMAL,
            &[blit],
            vk::Filter::LINEAR,
        )
    };
}

/// Records the chain for an image whose every level is in TRANSFER_DST and whose level 0
/// holds the picture; leaves every level ready for fragment shaders.
pub fn record_blits(dev: &ash::Device, cmd: vk::CommandBuffer, image: &Image) {
    for level in 1..image.desc.mip_levels {
        let src = level_range(image, level - 1);
        barrier::record(dev, cmd, &[barrier::image_transition(image.raw, src, ImageState::TransferDst, ImageState::TransferSrc)], &[]);
        blit_linear(dev, cmd, image, level - 1, image, level);
    }
    // Every level but the last is TRANSFER_SRC now; the last is still TRANSFER_DST.
    let last = image.desc.mip_levels - 1;
    let mut to_read = Vec::new();
    if last > 0 {
        let upper = vk::ImageSubresourceRange { base_mip_level: 0, level_count: last, ..image.full_range() };
        to_read.push(barrier::image_transition(image.raw, upper, ImageState::TransferSrc, ImageState::FragmentShaderRead));
    }
    to_read.push(barrier::image_transition(image.raw, level_range(image, last), ImageState::TransferDst, ImageState::FragmentShaderRead));
    barrier::record(dev, cmd, &to_read, &[]);
}

/// The chain below level 0 on the CPU: each texel the area-weighted mean of the source
/// texels it covers (fractional at odd sizes, so every level keeps the base's mean),
/// averaged in linear light for sRGB data.
pub fn cpu_levels(width: u32, height: u32, format: ColorFormat, base: &[u8]) -> Vec<Vec<u8>> {
    let to_f = |bytes: &[u8]| -> Vec<f32> {
        match format {
            ColorFormat::Rgba32F => bytemuck::pod_collect_to_vec(bytes),
            ColorFormat::Rgba8Srgb => bytes
                .chunks(4)
                .flat_map(|p| {
                    [
                        srgb_to_linear(p[0] as f32 / 255.0),
                        srgb_to_linear(p[1] as f32 / 255.0),
                        srgb_to_linear(p[2] as f32 / 255.0),
                        p[3] as f32 / 255.0,
                    ]
                })
                .collect(),
            ColorFormat::Rgba16F => bytes.chunks_exact(2).map(|h| half::f16::from_le_bytes([h[0], h[1]]).to_f32()).collect(),
            ColorFormat::Rgba8Unorm => bytes.iter().map(|b| *b as f32 / 255.0).collect(),
        }
    };
    let from_f = |v: &[f32]| -> Vec<u8> {
        match format {
            ColorFormat::Rgba32F => bytemuck::cast_slice(v).to_vec(),
            ColorFormat::Rgba8Srgb => v
                .chunks(4)
                .flat_map(|p| {
                    [linear_to_srgb(p[0]), linear_to_srgb(p[1]), linear_to_srgb(p[2]), p[3]]
                        .map(|c| (c.clamp(0.0, 1.0) * 255.0 + 0.5) as u8)
                })
                .collect(),
            ColorFormat::Rgba16F => v.iter().flat_map(|c| half::f16::from_f32(*c).to_le_bytes()).collect(),
            ColorFormat::Rgba8Unorm => v.iter().map(|c| (c.clamp(0.0, 1.0) * 255.0 + 0.5) as u8).collect(),
        }
    };
    // The source texels [x0, x1) covers and how much of each.
    let footprint = |i: u32, dst: u32, src: u32| -> Vec<(u32, f64)> {
        let (a, b) = (i as f64 * src as f64 / dst as f64, (i + 1) as f64 * src as f64 / dst as f64);
        (a.floor() as u32..(b.ceil() as u32).min(src)).map(|s| (s, (b.min(s as f64 + 1.0) - a.max(s as f64)).max(0.0))).collect()
    };
    let mut out = Vec::new();
    let mut prev = to_f(base);
    let (mut pw, mut ph) = (width, height);
    for level in 1..level_count(width, height) {
        let (w, h) = level_size(width, height, level);
        // Sizes in usize: w * h * 4 in u32 wraps past 2^32 (a 32768 x 32768 base).
        let mut next = vec![0f32; w as usize * h as usize * 4];
        for y in 0..h {
            let fy = footprint(y, h, ph);
            for x in 0..w {
                let fx = footprint(x, w, pw);
                let (mut sum, mut total) = ([0f64; 4], 0f64);
                for &(sy, wy) in &fy {
                    for &(sx, wx) in &fx {
                        let i = (sy as usize * pw as usize + sx as usize) * 4;
                        (0..4).for_each(|c| sum[c] += prev[i + c] as f64 * wx * wy);
                        total += wx * wy;
                    }
                }
                let o = (y as usize * w as usize + x as usize) * 4;
                (0..4).for_each(|c| next[o + c] = (sum[c] / total) as f32);
            }
        }
        out.push(from_f(&next));
        prev = next;
        (pw, ph) = (w, h);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn level_sizes_halve_to_one_for_any_size() {
        assert_eq!(level_count(1, 1), 1);
        assert_eq!(level_count(4096, 4096), 13);
        assert_eq!(level_count(300, 7), 9);
        assert_eq!(level_size(300, 7, 3), (37, 1));
        assert_eq!(level_size(300, 7, 8), (1, 1));
    }

    #[test]
    fn cpu_chain_keeps_the_mean() {
        // Odd, non-square, in linear 8-bit: the mean of each level stays the base mean.
        let (w, h) = (6u32, 4u32);
        let base: Vec<u8> = (0..w * h).flat_map(|i| [(i * 10) as u8, 50, 200, 255]).collect();
        let levels = cpu_levels(w, h, ColorFormat::Rgba8Unorm, &base);
        assert_eq!(levels.len(), 2);
        let mean = |px: &[u8]| px.chunks(4).map(|p| p[0] as f64).sum::<f64>() / (px.len() / 4) as f64;
        assert!((mean(&levels[0]) - mean(&base)).abs() < 1.0 && (mean(&levels[1]) - mean(&base)).abs() < 1.0);
        assert_eq!((levels[0].len(), levels[1].len()), (3 * 2 * 4, 4));
    }

    #[test]
    fn cpu_chain_averages_half_floats_as_numbers() {
        // A 2x2 RGBA16F texture of HDR values: level 1 is their mean, not a mean of bytes.
        let values = [[0.5f32, 2.0, 100.0, 1.0], [1.5, 4.0, -8.0, 0.0], [3.0, 0.25, 60000.0, 1.0], [7.0, 0.75, 0.125, 0.5]];
        let base: Vec<u8> = values.iter().flatten().flat_map(|v| half::f16::from_f32(*v).to_le_bytes()).collect();
        let levels = cpu_levels(2, 2, ColorFormat::Rgba16F, &base);
        assert_eq!(levels.len(), 1);
        assert_eq!(levels[0].len(), 8, "one RGBA16F texel");
        for c in 0..4 {
            let want = values.iter().map(|v| v[c]).sum::<f32>() / 4.0;
            let got = half::f16::from_le_bytes([levels[0][2 * c], levels[0][2 * c + 1]]).to_f32();
            assert!((got - want).abs() <= want.abs() * 1e-3, "channel {c}: {got}, want {want}");
        }
    }
}
