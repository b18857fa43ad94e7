//! Samplers, described by plain values.

use std::sync::Arc;

use ash::vk;

use super::device::Device;
use crate::error::{Result, VkContext};

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum Filter {
    Nearest,
    #[default]
    Linear,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum Wrap {
    #[default]
    Repeat,
    MirroredRepeat,
    ClampToEdge,
    ClampToBorder,
}

#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SamplerDesc {
    pub mag: Filter,
    pub min: Filter,
    pub mipmap: Filter,
    pub wrap: Wrap,
    /// 1 turns anisotropic filtering off; larger values are clamped to the device limit.
    pub anisotropy: f32,
    /// Depth comparison for shadow maps (`sampler2DShadow`).
    pub compare: Option<vk::CompareOp>,
    /// With `ClampToBorder`.
    pub border: Border,
    /// Sample only the base level, even of a mipmapped image.
    pub base_level_only: bool,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum Border {
    #[default]
    TransparentBlack,
    Black,
    White,
}

impl SamplerDesc {
    pub fn nearest() -> Self {
        SamplerDesc { mag: Filter::Nearest, min: Filter::Nearest, mipmap: Filter::Nearest, ..Default::default() }
    }
}

fn map_filter(f: Filter) -> vk::Filter {
    match f {
        Filter::Nearest => vk::Filter::NEAREST,
        Filter::Linear => vk::Filter::LINEAR,
    }
}

fn map_wrap(w: Wrap) -> vk::SamplerAddressMode {
    match w {
        Wrap::Repeat => vk::SamplerAddressMode::REPEAT,
        Wrap::MirroredRepeat => vk::SamplerAddressMode::MIRRORED_REPEAT,
        Wrap::ClampToEdge => vk::SamplerAddressMode::CLAMP_TO_EDGE,
        Wrap::ClampToBorder => vk::SamplerAddressMode::CLAMP_TO_BORDER,
    }
}

pub struct Sampler {
    pub(crate) raw: vk::Sampler,
    pub desc: SamplerDesc,
    device: Arc<Device>,
}

impl Sampler {
    pub fn new(device: &Arc<Device>, desc: SamplerDesc, name: &str) -> Result<Sampler> {
        let anisotropy = desc.anisotropy.clamp(1.0, device.info.max_anisotropy);
        let info = vk::SamplerCreateInfo::default()
            .mag_filter(map_filter(desc.mag))
            .min_filter(map_filter(desc.min))
            .mipmap_mode(match desc.mipmap {
                Filter::Nearest => vk::SamplerMipmapMode::NEAREST,
                Filter::Linear => vk::SamplerMipmapMode::LINEAR,
            })
            .address_mode_u(map_wrap(desc.wrap))
            .address_mode_v(map_wrap(desc.wrap))
            .address_mode_w(map_wrap(desc.wrap))
            .anisotropy_enable(anisotropy > 1.0)
            .max_anisotropy(anisotropy)
            .compare_enable(desc.compare.is_some())
            .compare_op(desc.compare.unwrap_or(vk::CompareOp::ALWAYS))
            .max_lod(if desc.base_level_only { 0.0 } else { vk::LOD_CLAMP_NONE })
            .border_color(match desc.border {
                Border::TransparentBlack => vk::BorderColor::FLOAT_TRANSPARENT_BLACK,
                Border::Black => vk::BorderColor::FLOAT_OPAQUE_BLACK,
                Border::White => vk::BorderColor::FLOAT_OPAQUE_WHITE,
            });
        // SAFETY: a valid create info on a live device.
        let raw = unsafe { device.raw.create_sampler(&info, None) }.vk("vkCreateSampler")?;
        device.set_name(raw, name);
        Ok(Sampler { raw, desc, device: device.clone() })
    }
}

impl Drop for Sampler {
    fn drop(&mut self) {
        // SAFETY: no GPU work using the sampler is pending.
        unsafe { self.device.raw.destroy_sampler(self.raw, None) };
    }
}
