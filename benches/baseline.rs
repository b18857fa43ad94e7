//! The smallest raw-ash program that renders the benchmark frame: one pipeline, dynamic
//! rendering, a copy to a host buffer, a fence wait, and the host copy out of the mapping.
//! No allocator, no wrappers, no validation: the floor Ashlar's overhead is measured against.

use std::time::{Duration, Instant};

use ash::vk;

use crate::raw_vk::{PipelineDesc, RawVk};

/// Field order is drop order: `Drop` destroys what was made from the device, then `vk` goes.
pub struct Baseline {
    pipeline: vk::Pipeline,
    layout: vk::PipelineLayout,
    image: vk::Image,
    view: vk::ImageView,
    buffer: vk::Buffer,
    memory: [vk::DeviceMemory; 2],
    mapped: *const u8,
    width: u32,
    height: u32,
    pub setup: Duration,
    vk: RawVk,
}

impl Baseline {
    /// # Safety
    /// Plain raw Vulkan on the system's first device, with no checks: for the benchmark only.
    pub unsafe fn new(width: u32, height: u32, vert: &[u8], frag: &[u8]) -> Baseline {
        let t0 = Instant::now();
        let vk = RawVk::new();
        let device = &vk.device;
        let format = vk::Format::R8G8B8A8_SRGB;
        let usage = vk::ImageUsageFlags::COLOR_ATTACHMENT | vk::ImageUsageFlags::TRANSFER_SRC;
        let (image, view, image_mem) = vk.image(format, vk::SampleCountFlags::TYPE_1, usage, width, height);
        let size = width as u64 * height as u64 * 4;
        let buffer =
            device.create_buffer(&vk::BufferCreateInfo::default().size(size).usage(vk::BufferUsageFlags::TRANSFER_DST), None).unwrap();
        let (buffer_mem, mapped) = vk.allocate(device.get_buffer_memory_requirements(buffer), true);
        device.bind_buffer_memory(buffer, buffer_mem, 0).unwrap();
        let layout = device.create_pipeline_layout(&vk::PipelineLayoutCreateInfo::default(), None).unwrap();
        let pipeline = vk.pipeline(&PipelineDesc {
            vert,
            frag,
            layout,
            color: format,
            depth: None,
            samples: vk::SampleCountFlags::TYPE_1,
            cull: vk::CullModeFlags::NONE,
            vertex_bindings: &[],
            vertex_attributes: &[],
        });
        Baseline { pipeline, layout, image, view, buffer, memory: [image_mem, buffer_mem], mapped, width, height, setup: t0.elapsed(), vk }
    }

    /// One frame: record, submit, wait, copy the pixels out of the mapping into `out`.
    ///
    /// # Safety
    /// `out` must be `width * height * 4` bytes.
    pub unsafe fn frame(&mut self, out: &mut [u8]) {
        let (d, cmd) = (&self.vk.device, self.vk.cmd);
        let range =
            vk::ImageSubresourceRange { aspect_mask: vk::ImageAspectFlags::COLOR, level_count: 1, layer_count: 1, ..Default::default() };
        self.vk.begin();
        let to_attachment = [vk::ImageMemoryBarrier2::default()
            .src_stage_mask(vk::PipelineStageFlags2::COLOR_ATTACHMENT_OUTPUT)
            .src_access_mask(vk::AccessFlags2::COLOR_ATTACHMENT_WRITE)
            .dst_stage_mask(vk::PipelineStageFlags2::COLOR_ATTACHMENT_OUTPUT)
            .dst_access_mask(vk::AccessFlags2::COLOR_ATTACHMENT_WRITE)
            .old_layout(vk::ImageLayout::UNDEFINED)
            .new_layout(vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL)
            .image(self.image)
            .subresource_range(range)];
        d.cmd_pipeline_barrier2(cmd, &vk::DependencyInfo::default().image_memory_barriers(&to_attachment));
        let color = [vk::RenderingAttachmentInfo::default()
            .image_view(self.view)
            .image_layout(vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL)
            .load_op(vk::AttachmentLoadOp::CLEAR)
            .store_op(vk::AttachmentStoreOp::STORE)
            .clear_value(vk::ClearValue { color: vk::ClearColorValue { float32: [0.0, 0.0, 0.0, 1.0] } })];
        let extent = vk::Extent2D { width: self.width, height: self.height };
        let area = vk::Rect2D { offset: vk::Offset2D::default(), extent };
        d.cmd_begin_rendering(cmd, &vk::RenderingInfo::default().render_area(area).layer_count(1).color_attachments(&color));
        d.cmd_set_viewport(
            cmd,
            0,
            &[vk::Viewport { width: extent.width as f32, height: extent.height as f32, max_depth: 1.0, ..Default::default() }],
        );
        d.cmd_set_scissor(cmd, 0, &[area]);
        d.cmd_bind_pipeline(cmd, vk::PipelineBindPoint::GRAPHICS, self.pipeline);
        d.cmd_draw(cmd, 3, 1, 0, 0);
        d.cmd_end_rendering(cmd);
        self.vk.copy_out_and_wait(self.image, self.buffer, self.width, self.height);
        out.copy_from_slice(std::slice::from_raw_parts(self.mapped, out.len()));
    }
}

impl Drop for Baseline {
    fn drop(&mut self) {
        // SAFETY: nothing of the baseline's is in use once the device is idle.
        unsafe { self.vk.destroy(self.pipeline, self.layout, &[(self.image, self.view)], &[self.buffer], &self.memory) };
    }
}
