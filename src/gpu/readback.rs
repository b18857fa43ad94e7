//! Copying a rendered image into host memory and out as `image` crate buffers.

use std::sync::Arc;

use ash::vk;
use image::{Rgba32FImage, RgbaImage};

use super::barrier;
use super::buffer::{Buffer, BufferDesc, BufferMemory};
use super::conv::ColorFormat;
use super::device::Device;
use super::image::Image;
use crate::error::{Error, Result};

/// A host-visible buffer the size of one colour image, reused frame after frame.
pub struct Readback {
    buffer: Buffer,
    pub width: u32,
    pub height: u32,
    pub format: ColorFormat,
}

impl Readback {
    /// `for_shaders`: shaders read it as a storage buffer after the copy (auto exposure's
    /// histogram), which puts it under the device's storage-buffer range.
    pub fn new(device: &Arc<Device>, width: u32, height: u32, format: ColorFormat, for_shaders: bool, name: &str) -> Result<Readback> {
        let size = width as u64 * height as u64 * format.bytes_per_pixel();
        let usage = match for_shaders {
            true => vk::BufferUsageFlags::TRANSFER_DST | vk::BufferUsageFlags::STORAGE_BUFFER,
            false => vk::BufferUsageFlags::TRANSFER_DST,
        };
        let desc = BufferDesc { size, usage, memory: BufferMemory::Readback };
        Ok(Readback { buffer: Buffer::new(device, desc, name)?, width, height, format })
    }

    /// Records the copy of a single-sampled image (already in TRANSFER_SRC layout) into the
    /// buffer, and the barrier that makes it visible to the host after the fence wait.
    pub fn record_copy(&self, dev: &ash::Device, cmd: vk::CommandBuffer, image: &Image) {
        self.record_image_copy(dev, cmd, image);
        barrier::record(dev, cmd, &[], &[barrier::transfer_to_host(self.buffer.raw)]);
    }

    /// The copy alone, for a caller that derives the barriers (the frame graph).
    pub fn record_image_copy(&self, dev: &ash::Device, cmd: vk::CommandBuffer, image: &Image) {
        let region = [vk::BufferImageCopy::default()
            .image_subresource(vk::ImageSubresourceLayers {
                aspect_mask: image.desc.aspect(),
                mip_level: 0,
                base_array_layer: 0,
                layer_count: 1,
            })
            .image_extent(vk::Extent3D { width: self.width, height: self.height, depth: 1 })];
        // SAFETY: the image is TRANSFER_SRC and the buffer is large enough for the extent.
        unsafe { dev.cmd_copy_image_to_buffer(cmd, image.raw, vk::ImageLayout::TRANSFER_SRC_OPTIMAL, self.buffer.raw, &region) };
    }

    pub fn buffer(&self) -> &Buffer {
        &self.buffer
    }

    pub fn buffer_raw(&self) -> vk::Buffer {
        self.buffer.raw
    }

    /// The bytes of host memory the buffer holds.
    pub fn memory_size(&self) -> u64 {
        self.buffer.memory_size()
    }

    fn bytes(&self) -> Result<&[u8]> {
        self.buffer.mapped().ok_or_else(|| Error::invalid("readback", "the readback buffer is not host-visible"))
    }

    /// The pixels as 8-bit RGBA, as stored (sRGB-encoded for an sRGB target).
    pub fn rgba8(&self) -> Result<RgbaImage> {
        let mut out = RgbaImage::new(self.width, self.height);
        self.rgba8_into(&mut out)?;
        Ok(out)
    }

    /// Like `rgba8`, into an existing image of the same size (no allocation per frame).
    pub fn rgba8_into(&self, out: &mut RgbaImage) -> Result<()> {
        if !matches!(self.format, ColorFormat::Rgba8Srgb | ColorFormat::Rgba8Unorm) {
            return Err(Error::invalid("readback", format!("an 8-bit image was asked of a {:?} target", self.format)));
        }
        if out.dimensions() != (self.width, self.height) {
            return Err(Error::invalid("readback", format!("output is {:?}, target is {}x{}", out.dimensions(), self.width, self.height)));
        }
        out.copy_from_slice(self.bytes()?);
        Ok(())
    }

    /// The pixels as linear 32-bit float RGBA (from RGBA16F or RGBA32F targets).
    pub fn rgba32f(&self) -> Result<Rgba32FImage> {
        let mut out = Rgba32FImage::new(self.width, self.height);
        self.rgba32f_into(&mut out)?;
        Ok(out)
    }

    /// Like `rgba32f`, into an existing image of the same size (no allocation per frame).
    pub fn rgba32f_into(&self, out: &mut Rgba32FImage) -> Result<()> {
        if out.dimensions() != (self.width, self.height) {
            return Err(Error::invalid("readback", format!("output is {:?}, target is {}x{}", out.dimensions(), self.width, self.height)));
        }
        let bytes = self.bytes()?;
        match self.format {
            ColorFormat::Rgba32F => bytemuck::cast_slice_mut::<f32, u8>(out).copy_from_slice(bytes),
            ColorFormat::Rgba16F => {
                let halves = bytes.chunks_exact(2).map(|h| half::f16::from_le_bytes([h[0], h[1]]).to_f32());
                out.iter_mut().zip(halves).for_each(|(o, h)| *o = h);
            }
            other => return Err(Error::invalid("readback", format!("a float image was asked of a {other:?} target"))),
        }
        Ok(())
    }
}
