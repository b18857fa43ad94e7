//! Filling device-local buffers and images through a staging buffer.

use std::sync::Arc;

use ash::vk;

use super::barrier::{self, ImageState};
use super::buffer::{Buffer, BufferDesc, BufferMemory};
use super::commands::Commands;
use super::conv::ColorFormat;
use super::device::Device;
use super::image::{Image, ImageDesc};
use super::mipmaps;
use crate::error::{Error, Result};

/// Records: the whole image to TRANSFER_DST, then the staged regions copied in.
fn record_fill(dev: &ash::Device, cmd: vk::CommandBuffer, staging: &Buffer, image: &Image, regions: &[vk::BufferImageCopy]) {
    barrier::record(
        dev,
        cmd,
        &[barrier::image_transition(image.raw, image.full_range(), ImageState::Undefined, ImageState::TransferDst)],
        &[],
    );
    // SAFETY: the image is TRANSFER_DST and the caller sized the staging buffer for the regions.
    unsafe { dev.cmd_copy_buffer_to_image(cmd, staging.raw, image.raw, vk::ImageLayout::TRANSFER_DST_OPTIMAL, regions) };
}

/// Records: every level and layer from TRANSFER_DST to readable by fragment shaders.
fn record_ready(dev: &ash::Device, cmd: vk::CommandBuffer, image: &Image) {
    let ready = barrier::image_transition(image.raw, image.full_range(), ImageState::TransferDst, ImageState::FragmentShaderRead);
    barrier::record(dev, cmd, &[ready], &[]);
}

fn staging(device: &Arc<Device>, bytes: &[u8], name: &str) -> Result<Buffer> {
    let desc = BufferDesc { size: bytes.len() as u64, usage: vk::BufferUsageFlags::TRANSFER_SRC, memory: BufferMemory::Upload };
    let mut staging = Buffer::new(device, desc, &format!("{name} staging"))?;
    staging.write(bytes)?;
    Ok(staging)
}

/// A device-local buffer holding `bytes`.
pub fn buffer(device: &Arc<Device>, cmds: &mut Commands, usage: vk::BufferUsageFlags, bytes: &[u8], name: &str) -> Result<Buffer> {
    let staging = staging(device, bytes, name)?;
    let desc = BufferDesc { size: bytes.len() as u64, usage: usage | vk::BufferUsageFlags::TRANSFER_DST, memory: BufferMemory::Device };
    let dst = Buffer::new(device, desc, name)?;
    cmds.run_settled(|dev, cmd| {
        let region = [vk::BufferCopy { src_offset: 0, dst_offset: 0, size: desc.size }];
        // SAFETY: both buffers are live and large enough; `cmd` is recording.
        unsafe { dev.cmd_copy_buffer(cmd, staging.raw, dst.raw, &region) };
        Ok(())
    })?;
    Ok(dst)
}

/// How a texture's mip chain was made.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MipPath {
    /// One level only: nothing samples it with mipmaps.
    None,
    /// Linear blits on the GPU, level by level.
    Blit,
    /// Built on the CPU: the format has no linear blit support on this device.
    Cpu,
}

/// A sampled texture from tightly packed pixels, with a full mip chain when `mipmapped`,
/// left ready for fragment shaders.
#[allow(clippy::too_many_arguments)]
pub fn mipmapped_texture(
    device: &Arc<Device>,
    cmds: &mut Commands,
    width: u32,
    height: u32,
    format: ColorFormat,
    pixels: &[u8],
    mipmapped: bool,
    name: &str,
) -> Result<(Image, MipPath)> {
    let path = match (mipmapped && mipmaps::level_count(width, height) > 1, mipmaps::can_blit(device, format.vk())) {
        (false, _) => MipPath::None,
        (true, true) => MipPath::Blit,
        (true, false) => {
            log::info!("texture {name}: {format:?} has no linear blits here; building its mip chain on the CPU");
            MipPath::Cpu
        }
    };
    texture_by(device, cmds, width, height, format, pixels, path, name).map(|i| (i, path))
}

/// Like `mipmapped_texture`, with the way the chain is made chosen by the caller (tests
/// compare both ways). `MipPath::Blit` must only be asked for where `can_blit` holds.
#[allow(clippy::too_many_arguments)]
pub fn texture_by(
    device: &Arc<Device>,
    cmds: &mut Commands,
    width: u32,
    height: u32,
    format: ColorFormat,
    pixels: &[u8],
    path: MipPath,
    name: &str,
) -> Result<Image> {
    if path == MipPath::Blit && !mipmaps::can_blit(device, format.vk()) {
        return Err(Error::UnsupportedFormat { format: format!("{format:?}"), feature: "linear blits (for mip generation)" });
    }
    let expected = width as u64 * height as u64 * format.bytes_per_pixel();
    if pixels.len() as u64 != expected {
        return Err(Error::invalid(
            format!("texture {name}"),
            format!("{} bytes given for {width}x{height} {format:?}, expected {expected}", pixels.len()),
        ));
    }
    let levels = if path == MipPath::None { 1 } else { mipmaps::level_count(width, height) };
    let cpu = if path == MipPath::Cpu { mipmaps::cpu_levels(width, height, format, pixels) } else { Vec::new() };
    let mut bytes = pixels.to_vec();
    let mut offsets = vec![0u64];
    for l in &cpu {
        offsets.push(bytes.len() as u64);
        bytes.extend_from_slice(l);
    }
    let staging = staging(device, &bytes, name)?;
    let mut desc = ImageDesc::texture(width, height, format);
    desc.mip_levels = levels;
    // Blits read levels; readback (tests, tools) reads them too.
    desc.usage |= vk::ImageUsageFlags::TRANSFER_SRC;
    let image = Image::new(device, desc, name)?;
    cmds.run_settled(|dev, cmd| {
        let regions: Vec<_> = offsets
            .iter()
            .enumerate()
            .map(|(level, offset)| {
                let (w, h) = mipmaps::level_size(width, height, level as u32);
                vk::BufferImageCopy::default()
                    .buffer_offset(*offset)
                    .image_subresource(vk::ImageSubresourceLayers {
                        aspect_mask: vk::ImageAspectFlags::COLOR,
                        mip_level: level as u32,
                        base_array_layer: 0,
                        layer_count: 1,
                    })
                    .image_extent(vk::Extent3D { width: w, height: h, depth: 1 })
            })
            .collect();
        record_fill(dev, cmd, &staging, &image, &regions);
        if path == MipPath::Blit {
            mipmaps::record_blits(dev, cmd, &image);
        } else {
            record_ready(dev, cmd, &image);
        }
        Ok(())
    })?;
    Ok(image)
}

/// Reads one mip level of a texture (in FragmentShaderRead) back to the host, tightly packed.
pub fn read_level(device: &Arc<Device>, cmds: &mut Commands, image: &Image, level: u32) -> Result<Vec<u8>> {
    let (w, h) = mipmaps::level_size(image.desc.width, image.desc.height, level);
    let bpp = match image.desc.format {
        vk::Format::R32G32B32A32_SFLOAT => 16,
        vk::Format::R16G16B16A16_SFLOAT => 8,
        _ => 4,
    };
    let desc = BufferDesc { size: w as u64 * h as u64 * bpp, usage: vk::BufferUsageFlags::TRANSFER_DST, memory: BufferMemory::Readback };
    let buffer = Buffer::new(device, desc, "level readback")?;
    let range = vk::ImageSubresourceRange { base_mip_level: level, level_count: 1, ..image.full_range() };
    cmds.run_settled(|dev, cmd| {
        barrier::record(
            dev,
            cmd,
            &[barrier::image_transition(image.raw, range, ImageState::FragmentShaderRead, ImageState::TransferSrc)],
            &[],
        );
        let region = [vk::BufferImageCopy::default()
            .image_subresource(vk::ImageSubresourceLayers {
                aspect_mask: vk::ImageAspectFlags::COLOR,
                mip_level: level,
                base_array_layer: 0,
                layer_count: 1,
            })
            .image_extent(vk::Extent3D { width: w, height: h, depth: 1 })];
        // SAFETY: the level is TRANSFER_SRC and the buffer holds it.
        unsafe { dev.cmd_copy_image_to_buffer(cmd, image.raw, vk::ImageLayout::TRANSFER_SRC_OPTIMAL, buffer.raw, &region) };
        barrier::record(
            dev,
            cmd,
            &[barrier::image_transition(image.raw, range, ImageState::TransferSrc, ImageState::FragmentShaderRead)],
            &[barrier::transfer_to_host(buffer.raw)],
        );
        Ok(())
    })?;
    buffer.mapped().map(<[u8]>::to_vec).ok_or_else(|| Error::invalid("level readback", "buffer not host-visible"))
}

/// A sampled 2D texture with one mip level, from tightly packed pixels.
pub fn texture(
    device: &Arc<Device>,
    cmds: &mut Commands,
    width: u32,
    height: u32,
    format: ColorFormat,
    pixels: &[u8],
    name: &str,
) -> Result<Image> {
    texture_by(device, cmds, width, height, format, pixels, MipPath::None, name)
}

/// A cube map (one level) from six tightly packed faces in the order +x, -x, +y, -y, +z, -z.
pub fn cube(device: &Arc<Device>, cmds: &mut Commands, size: u32, format: ColorFormat, faces: &[&[u8]; 6], name: &str) -> Result<Image> {
    let face_bytes = size as u64 * size as u64 * format.bytes_per_pixel();
    if faces.iter().any(|f| f.len() as u64 != face_bytes) {
        return Err(Error::invalid(format!("cube map {name}"), format!("each face must be {face_bytes} bytes")));
    }
    let staging = staging(device, &faces.concat(), name)?;
    let image = Image::new(device, ImageDesc::texture(size, size, format).cube(), name)?;
    cmds.run_settled(|dev, cmd| {
        let regions: Vec<_> = (0..6u32)
            .map(|layer| {
                vk::BufferImageCopy::default()
                    .buffer_offset(layer as u64 * face_bytes)
                    .image_subresource(vk::ImageSubresourceLayers {
                        aspect_mask: vk::ImageAspectFlags::COLOR,
                        mip_level: 0,
                        base_array_layer: layer,
                        layer_count: 1,
                    })
                    .image_extent(vk::Extent3D { width: size, height: size, depth: 1 })
            })
            .collect();
        record_fill(dev, cmd, &staging, &image, &regions);
        record_ready(dev, cmd, &image);
        Ok(())
    })?;
    Ok(image)
}
