//! 2D images and their views: raw handle + description + allocation, freed in `Drop`.

use std::sync::Arc;

use ash::vk;
use gpu_allocator::vulkan::{Allocation, AllocationCreateDesc, AllocationScheme};
use gpu_allocator::MemoryLocation;

use super::conv::{self, ColorFormat, DEPTH_FORMAT};
use super::device::Device;
use crate::error::{Error, Result, VkContext};

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct ImageDesc {
    pub width: u32,
    pub height: u32,
    pub format: vk::Format,
    pub usage: vk::ImageUsageFlags,
    pub samples: u32,
    pub mip_levels: u32,
    /// Array layers; with more than one (or `array_view`) the view is a 2D array and each
    /// layer also gets a view of its own, for rendering into.
    pub layers: u32,
    pub array_view: bool,
    /// Six layers seen as a cube map.
    pub cube: bool,
}

impl ImageDesc {
    pub fn color(width: u32, height: u32, format: ColorFormat) -> Self {
        ImageDesc {
            width,
            height,
            format: format.vk(),
            usage: vk::ImageUsageFlags::COLOR_ATTACHMENT | vk::ImageUsageFlags::TRANSFER_SRC,
            samples: 1,
            mip_levels: 1,
            layers: 1,
            array_view: false,
            cube: false,
        }
    }
    pub fn depth(width: u32, height: u32) -> Self {
        ImageDesc {
            width,
            height,
            format: DEPTH_FORMAT,
            usage: vk::ImageUsageFlags::DEPTH_STENCIL_ATTACHMENT,
            samples: 1,
            mip_levels: 1,
            layers: 1,
            array_view: false,
            cube: false,
        }
    }
    /// A sampled texture filled by a transfer.
    pub fn texture(width: u32, height: u32, format: ColorFormat) -> Self {
        ImageDesc { usage: vk::ImageUsageFlags::SAMPLED | vk::ImageUsageFlags::TRANSFER_DST, ..Self::color(width, height, format) }
    }
    pub fn samples(self, samples: u32) -> Self {
        ImageDesc { samples, ..self }
    }
    pub fn usage(self, usage: vk::ImageUsageFlags) -> Self {
        ImageDesc { usage, ..self }
    }
    /// A layered image seen as a 2D array (shadow maps: one layer per light).
    pub fn array(self, layers: u32) -> Self {
        ImageDesc { layers, array_view: true, ..self }
    }
    /// A cube map: six square layers (+x, -x, +y, -y, +z, -z).
    pub fn cube(self) -> Self {
        ImageDesc { layers: 6, cube: true, ..self }
    }
    /// Every level and layer of an image of this description.
    pub fn full_range(&self) -> vk::ImageSubresourceRange {
        vk::ImageSubresourceRange {
            aspect_mask: self.aspect(),
            base_mip_level: 0,
            level_count: self.mip_levels,
            base_array_layer: 0,
            layer_count: self.layers.max(1),
        }
    }

    pub fn aspect(&self) -> vk::ImageAspectFlags {
        if self.format == DEPTH_FORMAT {
            vk::ImageAspectFlags::DEPTH
        } else {
            vk::ImageAspectFlags::COLOR
        }
    }
}

/// Checks a requested size against the device before anything is created.
pub fn check_extent(device: &Device, width: u32, height: u32) -> Result<()> {
    if width == 0 || height == 0 {
        return Err(Error::ZeroSizedImage { width, height });
    }
    let limit = device.info.max_image_dimension_2d;
    if width > limit || height > limit {
        return Err(Error::ImageTooLarge { width, height, limit });
    }
    Ok(())
}

pub struct Image {
    pub(crate) raw: vk::Image,
    pub(crate) view: vk::ImageView,
    /// One view per layer of an array image; empty otherwise.
    pub(crate) layer_views: Vec<vk::ImageView>,
    pub desc: ImageDesc,
    allocation: Option<Allocation>,
    device: Arc<Device>,
}

impl Image {
    /// The bytes of device memory this image holds (its allocation, alignment included; 0
    /// where it is bound into memory another owns, as a frame graph's transients are).
    pub fn memory_size(&self) -> u64 {
        self.allocation.as_ref().map_or(0, |a| a.size())
    }

    pub fn new(device: &Arc<Device>, desc: ImageDesc, name: &str) -> Result<Image> {
        let (mut image, requirements) = Image::unbound(device, desc, name)?;
        let alloc = device.allocate(&AllocationCreateDesc {
            name,
            requirements,
            location: MemoryLocation::GpuOnly,
            linear: false,
            allocation_scheme: AllocationScheme::GpuAllocatorManaged,
        })?;
        // SAFETY: the allocation satisfies the image's requirements and lives as long as it.
        let (memory, offset) = unsafe { (alloc.memory(), alloc.offset()) };
        image.allocation = Some(alloc);
        // SAFETY: as above.
        unsafe { image.bind(memory, offset, name) }?;
        Ok(image)
    }

    /// An image with no memory yet, and its memory requirements: `new` allocates and binds
    /// it; memory shared by several images (`gpu::aliased`) binds them itself.
    pub(crate) fn unbound(device: &Arc<Device>, desc: ImageDesc, name: &str) -> Result<(Image, vk::MemoryRequirements)> {
        check_extent(device, desc.width, desc.height)?;
        let samples = conv::sample_count_flag(desc.samples)
            .ok_or_else(|| Error::invalid(format!("image {name}"), format!("{} samples is not a power of two", desc.samples)))?;
        let info = vk::ImageCreateInfo::default()
            .flags(if desc.cube { vk::ImageCreateFlags::CUBE_COMPATIBLE } else { vk::ImageCreateFlags::empty() })
            .image_type(vk::ImageType::TYPE_2D)
            .format(desc.format)
            .extent(vk::Extent3D { width: desc.width, height: desc.height, depth: 1 })
            .mip_levels(desc.mip_levels)
            .array_layers(desc.layers.max(1))
            .samples(samples)
            .tiling(vk::ImageTiling::OPTIMAL)
            .usage(desc.usage)
            .initial_layout(vk::ImageLayout::UNDEFINED);
        // SAFETY: a valid create info on a live device.
        let raw = unsafe { device.raw.create_image(&info, None) }.vk("vkCreateImage")?;
        let image = Image { raw, view: vk::ImageView::null(), layer_views: Vec::new(), desc, allocation: None, device: device.clone() };
        // SAFETY: `raw` was just created on this device.
        let requirements = unsafe { device.raw.get_image_memory_requirements(raw) };
        // A 16384² RGBA32F image needs 4 GiB: name the image and the limit, not "out of memory".
        if requirements.size > device.info.max_memory_allocation_size {
            return Err(Error::TooLarge {
                what: format!("image {name} ({}x{}, {:?}, {} samples)", desc.width, desc.height, desc.format, desc.samples),
                size: requirements.size,
                limit_name: "maxMemoryAllocationSize",
                limit: device.info.max_memory_allocation_size,
            });
        }
        device.set_name(raw, name);
        Ok((image, requirements))
    }

    /// Binds the image to `memory` at `offset` and makes its views.
    ///
    /// # Safety
    /// The image is not bound yet (this is called once, after `unbound`), and the memory at
    /// `offset` satisfies its requirements and outlives it.
    pub(crate) unsafe fn bind(&mut self, memory: vk::DeviceMemory, offset: u64, name: &str) -> Result<()> {
        let device = self.device.clone();
        // SAFETY: the caller's promise.
        unsafe { device.raw.bind_image_memory(self.raw, memory, offset) }.vk("vkBindImageMemory")?;
        let desc = self.desc;
        // Transfer-only images (blit intermediates) cannot have views.
        let viewable = vk::ImageUsageFlags::SAMPLED
            | vk::ImageUsageFlags::STORAGE
            | vk::ImageUsageFlags::COLOR_ATTACHMENT
            | vk::ImageUsageFlags::DEPTH_STENCIL_ATTACHMENT
            | vk::ImageUsageFlags::INPUT_ATTACHMENT;
        if !desc.usage.intersects(viewable) {
            return Ok(());
        }
        let is_array = !desc.cube && (desc.array_view || desc.layers > 1);
        let view_type = match (desc.cube, is_array) {
            (true, _) => vk::ImageViewType::CUBE,
            (false, true) => vk::ImageViewType::TYPE_2D_ARRAY,
            (false, false) => vk::ImageViewType::TYPE_2D,
        };
        let raw = self.raw;
        let view_info =
            vk::ImageViewCreateInfo::default().image(raw).view_type(view_type).format(desc.format).subresource_range(self.full_range());
        // SAFETY: the image is bound to memory and the range lies within it.
        self.view = unsafe { device.raw.create_image_view(&view_info, None) }.vk("vkCreateImageView")?;
        if is_array {
            for layer in 0..desc.layers {
                let range = vk::ImageSubresourceRange { base_array_layer: layer, layer_count: 1, ..self.full_range() };
                let info = vk::ImageViewCreateInfo::default()
                    .image(raw)
                    .view_type(vk::ImageViewType::TYPE_2D)
                    .format(desc.format)
                    .subresource_range(range);
                // SAFETY: as above, one layer of the image.
                let view = unsafe { device.raw.create_image_view(&info, None) }.vk("vkCreateImageView")?;
                device.set_name(view, &format!("{name} layer {layer}"));
                self.layer_views.push(view);
            }
        }
        device.set_name(self.view, &format!("{name} view"));
        Ok(())
    }

    /// The Vulkan handle, for code that records its own commands on Ashlar's device.
    pub fn handle(&self) -> vk::Image {
        self.raw
    }

    pub fn full_range(&self) -> vk::ImageSubresourceRange {
        self.desc.full_range()
    }

    pub fn extent(&self) -> vk::Extent2D {
        vk::Extent2D { width: self.desc.width, height: self.desc.height }
    }
}

impl Drop for Image {
    fn drop(&mut self) {
        // SAFETY: GPU work using the image has completed (frames wait on their fence).
        unsafe {
            for v in self.layer_views.drain(..) {
                self.device.raw.destroy_image_view(v, None);
            }
            if self.view != vk::ImageView::null() {
                self.device.raw.destroy_image_view(self.view, None);
            }
            self.device.raw.destroy_image(self.raw, None);
        }
        if let Some(a) = self.allocation.take() {
            self.device.free(a, "image");
        }
    }
}
