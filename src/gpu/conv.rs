//! Pure mappings between Ashlar's own values and `vk::*`. No Vulkan calls here.

use ash::vk;

use crate::error::{Error, Result};

/// Colour formats an offscreen target or texture can have.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ColorFormat {
    /// 8-bit, sRGB-encoded by the hardware on write; shading stays linear.
    Rgba8Srgb,
    /// 8-bit, stored as written (data textures).
    Rgba8Unorm,
    Rgba16F,
    Rgba32F,
}

impl ColorFormat {
    pub fn vk(self) -> vk::Format {
        match self {
            ColorFormat::Rgba8Srgb => vk::Format::R8G8B8A8_SRGB,
            ColorFormat::Rgba8Unorm => vk::Format::R8G8B8A8_UNORM,
            ColorFormat::Rgba16F => vk::Format::R16G16B16A16_SFLOAT,
            ColorFormat::Rgba32F => vk::Format::R32G32B32A32_SFLOAT,
        }
    }
    pub fn bytes_per_pixel(self) -> u64 {
        match self {
            ColorFormat::Rgba8Srgb | ColorFormat::Rgba8Unorm => 4,
            ColorFormat::Rgba16F => 8,
            ColorFormat::Rgba32F => 16,
        }
    }
    pub fn is_float(self) -> bool {
        matches!(self, ColorFormat::Rgba16F | ColorFormat::Rgba32F)
    }
}

impl std::str::FromStr for ColorFormat {
    type Err = Error;
    fn from_str(s: &str) -> Result<Self> {
        match s.to_ascii_lowercase().as_str() {
            "rgba8" | "rgba8_srgb" | "srgb" => Ok(ColorFormat::Rgba8Srgb),
            "rgba8_unorm" => Ok(ColorFormat::Rgba8Unorm),
            "rgba16f" => Ok(ColorFormat::Rgba16F),
            "rgba32f" => Ok(ColorFormat::Rgba32F),
            _ => Err(Error::invalid(format!("format {s:?}"), "expected rgba8, rgba8_unorm, rgba16f or rgba32f")),
        }
    }
}

pub const DEPTH_FORMAT: vk::Format = vk::Format::D32_SFLOAT;

pub fn version_string(v: u32) -> String {
    format!("{}.{}.{}", vk::api_version_major(v), vk::api_version_minor(v), vk::api_version_patch(v))
}

/// The sample counts in a flag set, ascending.
pub fn sample_counts(flags: vk::SampleCountFlags) -> Vec<u32> {
    (0..7).map(|b| 1u32 << b).filter(|n| flags.contains(vk::SampleCountFlags::from_raw(*n))).collect()
}

/// A sample count as a flag, if it is a power of two Vulkan knows (1..=64).
pub fn sample_count_flag(n: u32) -> Option<vk::SampleCountFlags> {
    (n.is_power_of_two() && n <= 64).then(|| vk::SampleCountFlags::from_raw(n))
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum CullMode {
    None,
    #[default]
    Back,
    Front,
}

impl CullMode {
    pub fn vk(self) -> vk::CullModeFlags {
        match self {
            CullMode::None => vk::CullModeFlags::NONE,
            CullMode::Back => vk::CullModeFlags::BACK,
            CullMode::Front => vk::CullModeFlags::FRONT,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sample_counts_round_trip() {
        let flags = vk::SampleCountFlags::TYPE_1 | vk::SampleCountFlags::TYPE_4;
        assert_eq!(sample_counts(flags), vec![1, 4]);
        assert_eq!(sample_count_flag(4), Some(vk::SampleCountFlags::TYPE_4));
        assert_eq!(sample_count_flag(3), None);
        assert_eq!(sample_count_flag(128), None);
    }

    #[test]
    fn formats_parse_and_map() {
        assert_eq!("RGBA16F".parse::<ColorFormat>().unwrap().vk(), vk::Format::R16G16B16A16_SFLOAT);
        assert_eq!(ColorFormat::Rgba32F.bytes_per_pixel(), 16);
        assert!("rgb8".parse::<ColorFormat>().unwrap_err().to_string().contains("\"rgb8\""));
        assert_eq!(version_string(vk::make_api_version(0, 1, 3, 230)), "1.3.230");
    }
}
