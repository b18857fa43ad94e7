//! Filling device-local buffers and images through a staging buffer.

use std::sync::Arc;

use ash::vk;

use super::barrier::{self, ImageState};
use super::buffer::{Buffer, BufferDesc, BufferMemory};
use super::commands::Commands;
use super::conv::ColorFormat;
use super::device::Device;
use super::image::{Image, ImageDesc};
use crate::error::{Error, Result};

fn staging(device: &Arc<Device>, bytes: &[u8], name: &str) -> Result<Buffer> {
    let desc = BufferDesc { size: bytes.len() as u64, usage: vk::BufferUsageFlags::TRANSFER_SRC, memory: BufferMemory::Upload };
    let mut staging = Buffer::new(device, desc, &format!("{name} staging"))?;
    staging.write(bytes)?;
    Ok(staging)
}

/// A device-local buffer holding `bytes`.
pub fn buffer(
    device: &Arc<Device>,
    cmds: &mut Commands,
    usage: vk::BufferUsageFlags,
    bytes: &[u8],
    name: &str,
) -> Result<Buffer> {
    let staging = staging(device, bytes, name)?;
    let desc = BufferDesc { size: bytes.len() as u64, usage: usage | vk::BufferUsageFlags::TRANSFER_DST, memory: BufferMemory::Device };
    let dst = Buffer::new(device, desc, name)?;
    cmds.run(|dev, cmd| {
        let region = [vk::BufferCopy { src_offset: 0, dst_offset: 0, size: desc.size }];
        // SAFETY: both buffers are live and large enough; `cmd` is recording.
        unsafe { dev.cmd_copy_buffer(cmd, staging.raw, dst.raw, &region) };
        Ok(())
    })?;
    Ok(dst)
}

/// A sampled 2D texture (one mip level) from tightly packed pixels, left ready for fragment
/// shaders to read.
pub fn texture(
    device: &Arc<Device>,
    cmds: &mut Commands,
    width: u32,
    height: u32,
    format: ColorFormat,
    pixels: &[u8],
    name: &str,
) -> Result<Image> {
    let expected = width as u64 * height as u64 * format.bytes_per_pixel();
    if pixels.len() as u64 != expected {
        return Err(Error::invalid(
            format!("texture {name}"),
            format!("{} bytes given for {width}x{height} {format:?}, expected {expected}", pixels.len()),
        ));
    }
    let staging = staging(device, pixels, name)?;
    let image = Image::new(device, ImageDesc::texture(width, height, format), name)?;
    cmds.run(|dev, cmd| {
        let range = image.full_range();
        barrier::record(dev, cmd, &[barrier::image_transition(image.raw, range, ImageState::Undefined, ImageState::TransferDst)], &[]);
        let region = [vk::BufferImageCopy::default()
            .image_subresource(vk::ImageSubresourceLayers {
                aspect_mask: vk::ImageAspectFlags::COLOR,
                mip_level: 0,
                base_array_layer: 0,
                layer_count: 1,
            })
            .image_extent(vk::Extent3D { width, height, depth: 1 })];
        // SAFETY: the image is in TRANSFER_DST layout and the buffer holds the whole level.
        unsafe { dev.cmd_copy_buffer_to_image(cmd, staging.raw, image.raw, vk::ImageLayout::TRANSFER_DST_OPTIMAL, &region) };
        barrier::record(
            dev,
            cmd,
            &[barrier::image_transition(image.raw, range, ImageState::TransferDst, ImageState::FragmentShaderRead)],
            &[],
        );
        Ok(())
    })?;
    Ok(image)
}
