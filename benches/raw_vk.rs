//! What the benchmarks' raw-ash programs share: an instance on the system's first device
//! with a graphics queue, one command buffer and fence, memory-type choice, a pipeline with
//! the usual fixed state, and the end of a frame (copy to a host buffer, submit, wait). No
//! allocator, no wrappers, no validation, no checks: these are the floors Ashlar is measured
//! against.

use ash::vk;

pub struct RawVk {
    _entry: ash::Entry,
    pub instance: ash::Instance,
    pub device: ash::Device,
    pub queue: vk::Queue,
    pub mem: vk::PhysicalDeviceMemoryProperties,
    pool: vk::CommandPool,
    pub cmd: vk::CommandBuffer,
    fence: vk::Fence,
}

/// A graphics pipeline's variable parts; everything else is one colour attachment, fill,
/// dynamic viewport and scissor, no blending.
pub struct PipelineDesc<'a> {
    pub vert: &'a [u8],
    pub frag: &'a [u8],
    pub layout: vk::PipelineLayout,
    pub color: vk::Format,
    /// The depth format and compare op, when there is a depth attachment.
    pub depth: Option<(vk::Format, vk::CompareOp)>,
    pub samples: vk::SampleCountFlags,
    pub cull: vk::CullModeFlags,
    pub vertex_bindings: &'a [vk::VertexInputBindingDescription],
    pub vertex_attributes: &'a [vk::VertexInputAttributeDescription],
}

impl RawVk {
    /// # Safety
    /// Plain raw Vulkan on the system's first device, with no checks: for the benchmarks only.
    pub unsafe fn new() -> RawVk {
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
        RawVk { _entry: entry, instance, device, queue, mem, pool, cmd, fence }
    }

    /// The first memory type allowed by `bits` with the first of `want`'s property sets.
    pub fn memory_type(&self, bits: u32, want: &[vk::MemoryPropertyFlags]) -> u32 {
        for flags in want {
            for i in 0..self.mem.memory_type_count {
                if bits & (1 << i) != 0 && self.mem.memory_types[i as usize].property_flags.contains(*flags) {
                    return i;
                }
            }
        }
        panic!("no memory type");
    }

    /// Device memory for `req`, host-visible (and mapped) when `host`.
    pub unsafe fn allocate(&self, req: vk::MemoryRequirements, host: bool) -> (vk::DeviceMemory, *mut u8) {
        let coherent = vk::MemoryPropertyFlags::HOST_VISIBLE | vk::MemoryPropertyFlags::HOST_COHERENT;
        let want: &[_] =
            if host { &[coherent | vk::MemoryPropertyFlags::HOST_CACHED, coherent] } else { &[vk::MemoryPropertyFlags::DEVICE_LOCAL] };
        let info =
            vk::MemoryAllocateInfo::default().allocation_size(req.size).memory_type_index(self.memory_type(req.memory_type_bits, want));
        let m = self.device.allocate_memory(&info, None).unwrap();
        let mapped = if host {
            self.device.map_memory(m, 0, vk::WHOLE_SIZE, vk::MemoryMapFlags::empty()).unwrap() as *mut u8
        } else {
            std::ptr::null_mut()
        };
        (m, mapped)
    }

    /// A 2D image with one level and its memory (device-local) and view; depth formats get
    /// a depth view.
    pub unsafe fn image(
        &self,
        format: vk::Format,
        samples: vk::SampleCountFlags,
        usage: vk::ImageUsageFlags,
        w: u32,
        h: u32,
    ) -> (vk::Image, vk::ImageView, vk::DeviceMemory) {
        let d = &self.device;
        let info = vk::ImageCreateInfo::default()
            .image_type(vk::ImageType::TYPE_2D)
            .format(format)
            .extent(vk::Extent3D { width: w, height: h, depth: 1 })
            .mip_levels(1)
            .array_layers(1)
            .samples(samples)
            .usage(usage);
        let image = d.create_image(&info, None).unwrap();
        let (memory, _) = self.allocate(d.get_image_memory_requirements(image), false);
        d.bind_image_memory(image, memory, 0).unwrap();
        let aspect = if format == vk::Format::D32_SFLOAT { vk::ImageAspectFlags::DEPTH } else { vk::ImageAspectFlags::COLOR };
        let range = vk::ImageSubresourceRange { aspect_mask: aspect, level_count: 1, layer_count: 1, ..Default::default() };
        let view_info =
            vk::ImageViewCreateInfo::default().image(image).view_type(vk::ImageViewType::TYPE_2D).format(format).subresource_range(range);
        (image, d.create_image_view(&view_info, None).unwrap(), memory)
    }

    pub unsafe fn pipeline(&self, d: &PipelineDesc<'_>) -> vk::Pipeline {
        let device = &self.device;
        let module = |code: &[u8]| {
            let words = ash::util::read_spv(&mut std::io::Cursor::new(code)).unwrap();
            device.create_shader_module(&vk::ShaderModuleCreateInfo::default().code(&words), None).unwrap()
        };
        let (vs, fs) = (module(d.vert), module(d.frag));
        let stages = [
            vk::PipelineShaderStageCreateInfo::default().stage(vk::ShaderStageFlags::VERTEX).module(vs).name(c"main"),
            vk::PipelineShaderStageCreateInfo::default().stage(vk::ShaderStageFlags::FRAGMENT).module(fs).name(c"main"),
        ];
        let formats = [d.color];
        let mut rendering = vk::PipelineRenderingCreateInfo::default().color_attachment_formats(&formats);
        let mut ds = vk::PipelineDepthStencilStateCreateInfo::default();
        if let Some((format, compare)) = d.depth {
            rendering = rendering.depth_attachment_format(format);
            ds = ds.depth_test_enable(true).depth_write_enable(true).depth_compare_op(compare);
        }
        let vi = vk::PipelineVertexInputStateCreateInfo::default()
            .vertex_binding_descriptions(d.vertex_bindings)
            .vertex_attribute_descriptions(d.vertex_attributes);
        let ia = vk::PipelineInputAssemblyStateCreateInfo::default().topology(vk::PrimitiveTopology::TRIANGLE_LIST);
        let vp = vk::PipelineViewportStateCreateInfo::default().viewport_count(1).scissor_count(1);
        let rs = vk::PipelineRasterizationStateCreateInfo::default()
            .line_width(1.0)
            .cull_mode(d.cull)
            .front_face(vk::FrontFace::COUNTER_CLOCKWISE);
        let ms = vk::PipelineMultisampleStateCreateInfo::default().rasterization_samples(d.samples);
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
            .layout(d.layout)
            .push_next(&mut rendering);
        let pipeline = device.create_graphics_pipelines(vk::PipelineCache::null(), &[info], None).unwrap()[0];
        device.destroy_shader_module(vs, None);
        device.destroy_shader_module(fs, None);
        pipeline
    }

    /// Resets and begins the command buffer.
    pub unsafe fn begin(&self) {
        let d = &self.device;
        d.reset_command_buffer(self.cmd, vk::CommandBufferResetFlags::empty()).unwrap();
        d.begin_command_buffer(self.cmd, &vk::CommandBufferBeginInfo::default().flags(vk::CommandBufferUsageFlags::ONE_TIME_SUBMIT))
            .unwrap();
    }

    /// Ends the frame: `image` (a colour attachment just rendered) to a transfer source,
    /// copied into `buffer`, made visible to the host; submits, waits for the fence.
    pub unsafe fn copy_out_and_wait(&self, image: vk::Image, buffer: vk::Buffer, width: u32, height: u32) {
        let (d, cmd) = (&self.device, self.cmd);
        let range =
            vk::ImageSubresourceRange { aspect_mask: vk::ImageAspectFlags::COLOR, level_count: 1, layer_count: 1, ..Default::default() };
        let to_src = [vk::ImageMemoryBarrier2::default()
            .src_stage_mask(vk::PipelineStageFlags2::COLOR_ATTACHMENT_OUTPUT)
            .src_access_mask(vk::AccessFlags2::COLOR_ATTACHMENT_WRITE)
            .dst_stage_mask(vk::PipelineStageFlags2::ALL_TRANSFER)
            .dst_access_mask(vk::AccessFlags2::TRANSFER_READ)
            .old_layout(vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL)
            .new_layout(vk::ImageLayout::TRANSFER_SRC_OPTIMAL)
            .image(image)
            .subresource_range(range)];
        d.cmd_pipeline_barrier2(cmd, &vk::DependencyInfo::default().image_memory_barriers(&to_src));
        let region = [vk::BufferImageCopy::default()
            .image_subresource(vk::ImageSubresourceLayers {
                aspect_mask: vk::ImageAspectFlags::COLOR,
                layer_count: 1,
                ..Default::default()
            })
            .image_extent(vk::Extent3D { width, height, depth: 1 })];
        d.cmd_copy_image_to_buffer(cmd, image, vk::ImageLayout::TRANSFER_SRC_OPTIMAL, buffer, &region);
        let to_host = [vk::BufferMemoryBarrier2::default()
            .src_stage_mask(vk::PipelineStageFlags2::ALL_TRANSFER)
            .src_access_mask(vk::AccessFlags2::TRANSFER_WRITE)
            .dst_stage_mask(vk::PipelineStageFlags2::HOST)
            .dst_access_mask(vk::AccessFlags2::HOST_READ)
            .buffer(buffer)
            .size(vk::WHOLE_SIZE)];
        d.cmd_pipeline_barrier2(cmd, &vk::DependencyInfo::default().buffer_memory_barriers(&to_host));
        d.end_command_buffer(cmd).unwrap();
        let cmds = [vk::CommandBufferSubmitInfo::default().command_buffer(cmd)];
        d.queue_submit2(self.queue, &[vk::SubmitInfo2::default().command_buffer_infos(&cmds)], self.fence).unwrap();
        d.wait_for_fences(&[self.fence], true, u64::MAX).unwrap();
        d.reset_fences(&[self.fence]).unwrap();
    }
}

impl RawVk {
    /// Destroys what an owner made from the device, after waiting for it to go idle.
    pub unsafe fn destroy(
        &self,
        pipeline: vk::Pipeline,
        layout: vk::PipelineLayout,
        images: &[(vk::Image, vk::ImageView)],
        buffers: &[vk::Buffer],
        memory: &[vk::DeviceMemory],
    ) {
        let d = &self.device;
        d.device_wait_idle().unwrap();
        d.destroy_pipeline(pipeline, None);
        d.destroy_pipeline_layout(layout, None);
        for (image, view) in images {
            d.destroy_image_view(*view, None);
            d.destroy_image(*image, None);
        }
        for b in buffers {
            d.destroy_buffer(*b, None);
        }
        for m in memory {
            d.free_memory(*m, None);
        }
    }
}

impl Drop for RawVk {
    /// After the owner's own `Drop` has destroyed what it made from the device.
    fn drop(&mut self) {
        unsafe {
            let d = &self.device;
            d.device_wait_idle().unwrap();
            d.destroy_fence(self.fence, None);
            d.destroy_command_pool(self.pool, None);
            d.destroy_device(None);
            self.instance.destroy_instance(None);
        }
    }
}
