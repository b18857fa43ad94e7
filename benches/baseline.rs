//! The smallest raw-ash program that renders the benchmark frame: one pipeline, dynamic
//! rendering, a copy to a host buffer, a fence wait, and the host copy out of the mapping.
//! No allocator, no wrappers, no validation: the floor Ashlar's overhead is measured against.

use std::time::{Duration, Instant};

use ash::vk;

pub struct Baseline {
    _entry: ash::Entry,
    instance: ash::Instance,
    device: ash::Device,
    queue: vk::Queue,
    pool: vk::CommandPool,
    cmd: vk::CommandBuffer,
    fence: vk::Fence,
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
}

fn memory_type(props: &vk::PhysicalDeviceMemoryProperties, bits: u32, want: &[vk::MemoryPropertyFlags]) -> u32 {
    for flags in want {
        for i in 0..props.memory_type_count {
            if bits & (1 << i) != 0 && props.memory_types[i as usize].property_flags.contains(*flags) {
                return i;
            }
        }
    }
    panic!("no memory type");
}

impl Baseline {
    /// # Safety
    /// Plain raw Vulkan on the system's first device, with no checks: for the benchmark only.
    pub unsafe fn new(width: u32, height: u32, vert: &[u8], frag: &[u8]) -> Baseline {
        let t0 = Instant::now();
        let entry = ash::Entry::load().unwrap();
        let app = vk::ApplicationInfo::default().api_version(vk::API_VERSION_1_3);
        let instance = entry.create_instance(&vk::InstanceCreateInfo::default().application_info(&app), None).unwrap();
        let physical = instance.enumerate_physical_devices().unwrap()[0];
        let family = instance
            .get_physical_device_queue_family_properties(physical)
            .iter()
            .position(|f| f.queue_flags.contains(vk::QueueFlags::GRAPHICS))
            .unwrap() as u32;
        let prio = [1.0];
        let queues = [vk::DeviceQueueCreateInfo::default().queue_family_index(family).queue_priorities(&prio)];
        let mut f13 = vk::PhysicalDeviceVulkan13Features::default().dynamic_rendering(true).synchronization2(true);
        let device = instance
            .create_device(physical, &vk::DeviceCreateInfo::default().queue_create_infos(&queues).push_next(&mut f13), None)
            .unwrap();
        let queue = device.get_device_queue(family, 0);
        let mem = instance.get_physical_device_memory_properties(physical);
        let format = vk::Format::R8G8B8A8_SRGB;

        let image = device
            .create_image(
                &vk::ImageCreateInfo::default()
                    .image_type(vk::ImageType::TYPE_2D)
                    .format(format)
                    .extent(vk::Extent3D { width, height, depth: 1 })
                    .mip_levels(1)
                    .array_layers(1)
                    .samples(vk::SampleCountFlags::TYPE_1)
                    .usage(vk::ImageUsageFlags::COLOR_ATTACHMENT | vk::ImageUsageFlags::TRANSFER_SRC),
                None,
            )
            .unwrap();
        let req = device.get_image_memory_requirements(image);
        let image_mem = device
            .allocate_memory(
                &vk::MemoryAllocateInfo::default().allocation_size(req.size).memory_type_index(memory_type(
                    &mem,
                    req.memory_type_bits,
                    &[vk::MemoryPropertyFlags::DEVICE_LOCAL],
                )),
                None,
            )
            .unwrap();
        device.bind_image_memory(image, image_mem, 0).unwrap();
        let range =
            vk::ImageSubresourceRange { aspect_mask: vk::ImageAspectFlags::COLOR, level_count: 1, layer_count: 1, ..Default::default() };
        let view = device
            .create_image_view(
                &vk::ImageViewCreateInfo::default()
                    .image(image)
                    .view_type(vk::ImageViewType::TYPE_2D)
                    .format(format)
                    .subresource_range(range),
                None,
            )
            .unwrap();

        let size = width as u64 * height as u64 * 4;
        let buffer =
            device.create_buffer(&vk::BufferCreateInfo::default().size(size).usage(vk::BufferUsageFlags::TRANSFER_DST), None).unwrap();
        let req = device.get_buffer_memory_requirements(buffer);
        let host = vk::MemoryPropertyFlags::HOST_VISIBLE | vk::MemoryPropertyFlags::HOST_COHERENT;
        let buffer_mem = device
            .allocate_memory(
                &vk::MemoryAllocateInfo::default().allocation_size(req.size).memory_type_index(memory_type(
                    &mem,
                    req.memory_type_bits,
                    &[host | vk::MemoryPropertyFlags::HOST_CACHED, host],
                )),
                None,
            )
            .unwrap();
        device.bind_buffer_memory(buffer, buffer_mem, 0).unwrap();
        let mapped = device.map_memory(buffer_mem, 0, vk::WHOLE_SIZE, vk::MemoryMapFlags::empty()).unwrap() as *const u8;

        let module = |code: &[u8]| {
            let words = ash::util::read_spv(&mut std::io::Cursor::new(code)).unwrap();
            device.create_shader_module(&vk::ShaderModuleCreateInfo::default().code(&words), None).unwrap()
        };
        let (vs, fs) = (module(vert), module(frag));
        let layout = device.create_pipeline_layout(&vk::PipelineLayoutCreateInfo::default(), None).unwrap();
        let stages = [
            vk::PipelineShaderStageCreateInfo::default().stage(vk::ShaderStageFlags::VERTEX).module(vs).name(c"main"),
            vk::PipelineShaderStageCreateInfo::default().stage(vk::ShaderStageFlags::FRAGMENT).module(fs).name(c"main"),
        ];
        let formats = [format];
        let mut rendering = vk::PipelineRenderingCreateInfo::default().color_attachment_formats(&formats);
        let vi = vk::PipelineVertexInputStateCreateInfo::default();
        let ia = vk::PipelineInputAssemblyStateCreateInfo::default().topology(vk::PrimitiveTopology::TRIANGLE_LIST);
        let vp = vk::PipelineViewportStateCreateInfo::default().viewport_count(1).scissor_count(1);
        let rs = vk::PipelineRasterizationStateCreateInfo::default().line_width(1.0);
        let ms = vk::PipelineMultisampleStateCreateInfo::default().rasterization_samples(vk::SampleCountFlags::TYPE_1);
        let ds = vk::PipelineDepthStencilStateCreateInfo::default();
        let att = [vk::PipelineColorBlendAttachmentState::default().color_write_mask(vk::ColorComponentFlags::RGBA)];
        let cb = vk::PipelineColorBlendStateCreateInfo::default().attachments(&att);
        let dyns = [vk::DynamicState::VIEWPORT, vk::DynamicState::SCISSOR];
        let dy = vk::PipelineDynamicStateCreateInfo::default().dynamic_states(&dyns);
        let info = vk::GraphicsPipelineCreateInfo::default()
            .stages(&stages)
            .vertex_input_state(&vi)
            .input_assembly_state(&ia)
            .viewport_state(&vp)
            .rasterization_state(&rs)
            .multisample_state(&ms)
            .depth_stencil_state(&ds)
            .color_blend_state(&cb)
            .dynamic_state(&dy)
            .layout(layout)
            .push_next(&mut rendering);
        let pipeline = device.create_graphics_pipelines(vk::PipelineCache::null(), &[info], None).unwrap()[0];
        device.destroy_shader_module(vs, None);
        device.destroy_shader_module(fs, None);

        let pool = device
            .create_command_pool(
                &vk::CommandPoolCreateInfo::default().queue_family_index(family).flags(vk::CommandPoolCreateFlags::RESET_COMMAND_BUFFER),
                None,
            )
            .unwrap();
        let cmd = device
            .allocate_command_buffers(&vk::CommandBufferAllocateInfo::default().command_pool(pool).command_buffer_count(1))
            .unwrap()[0];
        let fence = device.create_fence(&vk::FenceCreateInfo::default(), None).unwrap();
        Baseline {
            _entry: entry,
            instance,
            device,
            queue,
            pool,
            cmd,
            fence,
            pipeline,
            layout,
            image,
            view,
            buffer,
            memory: [image_mem, buffer_mem],
            mapped,
            width,
            height,
            setup: t0.elapsed(),
        }
    }

    /// One frame: record, submit, wait, copy the pixels out of the mapping into `out`.
    ///
    /// # Safety
    /// `out` must be `width * height * 4` bytes.
    pub unsafe fn frame(&mut self, out: &mut [u8]) {
        let d = &self.device;
        let range =
            vk::ImageSubresourceRange { aspect_mask: vk::ImageAspectFlags::COLOR, level_count: 1, layer_count: 1, ..Default::default() };
        d.reset_command_buffer(self.cmd, vk::CommandBufferResetFlags::empty()).unwrap();
        d.begin_command_buffer(self.cmd, &vk::CommandBufferBeginInfo::default().flags(vk::CommandBufferUsageFlags::ONE_TIME_SUBMIT))
            .unwrap();
        let to_attachment = [vk::ImageMemoryBarrier2::default()
            .src_stage_mask(vk::PipelineStageFlags2::COLOR_ATTACHMENT_OUTPUT)
            .src_access_mask(vk::AccessFlags2::COLOR_ATTACHMENT_WRITE)
            .dst_stage_mask(vk::PipelineStageFlags2::COLOR_ATTACHMENT_OUTPUT)
            .dst_access_mask(vk::AccessFlags2::COLOR_ATTACHMENT_WRITE)
            .old_layout(vk::ImageLayout::UNDEFINED)
            .new_layout(vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL)
            .image(self.image)
            .subresource_range(range)];
        d.cmd_pipeline_barrier2(self.cmd, &vk::DependencyInfo::default().image_memory_barriers(&to_attachment));
        let color = [vk::RenderingAttachmentInfo::default()
            .image_view(self.view)
            .image_layout(vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL)
            .load_op(vk::AttachmentLoadOp::CLEAR)
            .store_op(vk::AttachmentStoreOp::STORE)
            .clear_value(vk::ClearValue { color: vk::ClearColorValue { float32: [0.0, 0.0, 0.0, 1.0] } })];
        let extent = vk::Extent2D { width: self.width, height: self.height };
        let area = vk::Rect2D { offset: vk::Offset2D::default(), extent };
        d.cmd_begin_rendering(self.cmd, &vk::RenderingInfo::default().render_area(area).layer_count(1).color_attachments(&color));
        d.cmd_set_viewport(
            self.cmd,
            0,
            &[vk::Viewport { width: extent.width as f32, height: extent.height as f32, max_depth: 1.0, ..Default::default() }],
        );
        d.cmd_set_scissor(self.cmd, 0, &[area]);
        d.cmd_bind_pipeline(self.cmd, vk::PipelineBindPoint::GRAPHICS, self.pipeline);
        d.cmd_draw(self.cmd, 3, 1, 0, 0);
        d.cmd_end_rendering(self.cmd);
        let to_src = [vk::ImageMemoryBarrier2::default()
            .src_stage_mask(vk::PipelineStageFlags2::COLOR_ATTACHMENT_OUTPUT)
            .src_access_mask(vk::AccessFlags2::COLOR_ATTACHMENT_WRITE)
            .dst_stage_mask(vk::PipelineStageFlags2::ALL_TRANSFER)
            .dst_access_mask(vk::AccessFlags2::TRANSFER_READ)
            .old_layout(vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL)
            .new_layout(vk::ImageLayout::TRANSFER_SRC_OPTIMAL)
            .image(self.image)
            .subresource_range(range)];
        d.cmd_pipeline_barrier2(self.cmd, &vk::DependencyInfo::default().image_memory_barriers(&to_src));
        let region = [vk::BufferImageCopy::default()
            .image_subresource(vk::ImageSubresourceLayers {
                aspect_mask: vk::ImageAspectFlags::COLOR,
                layer_count: 1,
                ..Default::default()
            })
            .image_extent(vk::Extent3D { width: self.width, height: self.height, depth: 1 })];
        d.cmd_copy_image_to_buffer(self.cmd, self.image, vk::ImageLayout::TRANSFER_SRC_OPTIMAL, self.buffer, &region);
        let to_host = [vk::BufferMemoryBarrier2::default()
            .src_stage_mask(vk::PipelineStageFlags2::ALL_TRANSFER)
            .src_access_mask(vk::AccessFlags2::TRANSFER_WRITE)
            .dst_stage_mask(vk::PipelineStageFlags2::HOST)
            .dst_access_mask(vk::AccessFlags2::HOST_READ)
            .buffer(self.buffer)
            .size(vk::WHOLE_SIZE)];
        d.cmd_pipeline_barrier2(self.cmd, &vk::DependencyInfo::default().buffer_memory_barriers(&to_host));
        d.end_command_buffer(self.cmd).unwrap();
        let cmds = [vk::CommandBufferSubmitInfo::default().command_buffer(self.cmd)];
        d.queue_submit2(self.queue, &[vk::SubmitInfo2::default().command_buffer_infos(&cmds)], self.fence).unwrap();
        d.wait_for_fences(&[self.fence], true, u64::MAX).unwrap();
        d.reset_fences(&[self.fence]).unwrap();
        out.copy_from_slice(std::slice::from_raw_parts(self.mapped, out.len()));
    }
}

impl Drop for Baseline {
    fn drop(&mut self) {
        unsafe {
            let d = &self.device;
            d.device_wait_idle().unwrap();
            d.destroy_fence(self.fence, None);
            d.destroy_command_pool(self.pool, None);
            d.destroy_pipeline(self.pipeline, None);
            d.destroy_pipeline_layout(self.layout, None);
            d.destroy_image_view(self.view, None);
            d.destroy_image(self.image, None);
            d.destroy_buffer(self.buffer, None);
            for m in self.memory {
                d.free_memory(m, None);
            }
            d.destroy_device(None);
            self.instance.destroy_instance(None);
        }
    }
}
