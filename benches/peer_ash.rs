//! A raw-ash program that draws a scene's meshes the way a small hand-written renderer
//! would: 24-byte vertices (position, normal), one draw per object with its model matrix
//! and colour pushed, one directional light, Lambert or Blinn-Phong written for that
//! scene, MSAA with a resolve, a copy to a host buffer, a fence wait, the host copy out.
//! No allocator, no checks, no validation: the floor Ashlar's frame is measured against.

use std::time::{Duration, Instant};

use ash::vk;
use glam::{DMat4, Mat4, Vec3};

use ashlar::scene::{LightKind, Scene, ShadingModel};

use crate::raw_vk::{PipelineDesc, RawVk};

const PEER_VERT: &[u8] = include_bytes!(concat!(env!("OUT_DIR"), "/peer/peer.vert.spv"));
const PEER_LAMBERT: &[u8] = include_bytes!(concat!(env!("OUT_DIR"), "/peer/peer_lambert.frag.spv"));
const PEER_BLINN: &[u8] = include_bytes!(concat!(env!("OUT_DIR"), "/peer/peer_blinn.frag.spv"));

#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct FrameUniform {
    view_proj: [f32; 16],
    light_dir: [f32; 4],
    light_color: [f32; 4],
    ambient: [f32; 4],
    eye: [f32; 4],
}

#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct Push {
    model: [f32; 16],
    color: [f32; 4],
    specular: [f32; 4],
}

#[derive(Clone, Copy)]
struct Draw {
    first_index: u32,
    index_count: u32,
    vertex_offset: i32,
    push: Push,
}

/// Field order is drop order: `Drop` destroys what was made from the device, then `vk` goes.
pub struct PeerAsh {
    pipeline: vk::Pipeline,
    layout: vk::PipelineLayout,
    set_layout: vk::DescriptorSetLayout,
    descriptor_pool: vk::DescriptorPool,
    set: vk::DescriptorSet,
    images: Vec<(vk::Image, vk::ImageView)>,
    buffers: Vec<vk::Buffer>,
    memory: Vec<vk::DeviceMemory>,
    mapped: *const u8,
    draws: Vec<Draw>,
    samples: vk::SampleCountFlags,
    reverse_z: bool,
    width: u32,
    height: u32,
    pub setup: Duration,
    vk: RawVk,
}

struct Maker<'a> {
    vk: &'a RawVk,
    images: Vec<(vk::Image, vk::ImageView)>,
    memory: Vec<vk::DeviceMemory>,
}

impl Maker<'_> {
    unsafe fn image(&mut self, format: vk::Format, samples: vk::SampleCountFlags, usage: vk::ImageUsageFlags, w: u32, h: u32) -> usize {
        let (image, view, memory) = self.vk.image(format, samples, usage, w, h);
        self.memory.push(memory);
        self.images.push((image, view));
        self.images.len() - 1
    }

    /// A host-visible buffer holding `data` (or `size` bytes); returns it and its mapping.
    unsafe fn buffer(&mut self, usage: vk::BufferUsageFlags, size: u64, data: Option<&[u8]>) -> (vk::Buffer, *mut u8) {
        let d = &self.vk.device;
        let buffer = d.create_buffer(&vk::BufferCreateInfo::default().size(size.max(16)).usage(usage), None).unwrap();
        let (m, mapped) = self.vk.allocate(d.get_buffer_memory_requirements(buffer), true);
        d.bind_buffer_memory(buffer, m, 0).unwrap();
        if let Some(bytes) = data {
            std::ptr::copy_nonoverlapping(bytes.as_ptr(), mapped, bytes.len());
        }
        self.memory.push(m);
        (buffer, mapped)
    }
}

/// What the peers draw, taken from an Ashlar scene: the same meshes, placements, camera,
/// light and material, in the peers' own simpler formats.
pub struct PeerScene {
    vertices: Vec<[f32; 6]>,
    indices: Vec<u32>,
    draws: Vec<Draw>,
    frame: FrameUniform,
    samples: u32,
    reverse_z: bool,
    blinn: bool,
    double_sided: bool,
    width: u32,
    height: u32,
    pub background: [f32; 4],
}

impl PeerScene {
    /// Everything is taken from `scene`: its meshes, each object's placement (made
    /// camera-relative in f64, as Ashlar does), its one material and its lights.
    pub fn new(scene: &Scene) -> PeerScene {
        let (width, height) = (scene.output.width, scene.output.height);

        // Geometry: every mesh in one vertex and one index buffer.
        let (mut vertices, mut indices, mut ranges) = (Vec::<[f32; 6]>::new(), Vec::<u32>::new(), Vec::new());
        for m in &scene.meshes {
            ranges.push((indices.len() as u32, m.indices.len() as u32, vertices.len() as i32));
            indices.extend_from_slice(&m.indices);
            vertices.extend(m.positions.iter().zip(&m.normals).map(|(p, n)| [p[0], p[1], p[2], n[0], n[1], n[2]]));
        }
        let cam = &scene.camera;
        let to_rel = DMat4::from_translation(-cam.eye);
        let proj = cam.projection_matrix(width as f64 / height as f64);
        let view_proj = proj * cam.view_relative().as_mat4();
        let material = &scene.materials[0];
        let (mut ambient, mut light_dir, mut light_color) = (Vec3::ZERO, Vec3::Y, Vec3::ZERO);
        for l in &scene.lights {
            match l.kind {
                LightKind::Ambient => ambient += Vec3::from(l.radiance),
                LightKind::Directional => {
                    light_dir = -l.direction.as_vec3().normalize();
                    light_color = Vec3::from(l.radiance);
                }
                _ => panic!("the peer draws one directional light"),
            }
        }
        let d = &material.desc;
        let mut draws = Vec::new();
        for o in &scene.objects {
            let (first_index, index_count, vertex_offset) = ranges[o.mesh];
            for t in &o.transforms {
                let model: Mat4 = (to_rel * *t).as_mat4();
                let push = Push {
                    model: model.to_cols_array(),
                    color: [d.diffuse[0], d.diffuse[1], d.diffuse[2], d.shininess],
                    specular: [d.specular[0], d.specular[1], d.specular[2], 0.0],
                };
                draws.push(Draw { first_index, index_count, vertex_offset, push });
            }
        }
        let frame = FrameUniform {
            view_proj: view_proj.to_cols_array(),
            light_dir: light_dir.extend(0.0).to_array(),
            light_color: light_color.extend(0.0).to_array(),
            ambient: (ambient * Vec3::from(material.ambient)).extend(0.0).to_array(),
            eye: [0.0; 4],
        };
        let bg = &scene.output.background;
        PeerScene {
            vertices,
            indices,
            draws,
            frame,
            samples: scene.output.msaa,
            reverse_z: cam.reverse_z(),
            blinn: d.model != ShadingModel::Lambert,
            double_sided: d.double_sided,
            width,
            height,
            background: [bg[0], bg[1], bg[2], bg.get(3).copied().unwrap_or(1.0)],
        }
    }

    /// Writes DIR/NAME.json, NAME.vertices and NAME.indices for the wgpu peer
    /// (peers/wgpu), which draws the same frame.
    ///
    /// `objs`: the OBJ file each draw's mesh came from, when every mesh came from one (the
    /// wgpu peer then loads them itself, so that its start-up can be compared with Ashlar's).
    pub fn export(&self, dir: &std::path::Path, name: &str, objs: Option<Vec<String>>) -> std::io::Result<()> {
        std::fs::create_dir_all(dir)?;
        std::fs::write(dir.join(format!("{name}.vertices")), bytemuck::cast_slice(&self.vertices))?;
        std::fs::write(dir.join(format!("{name}.indices")), bytemuck::cast_slice(&self.indices))?;
        let draws: Vec<serde_json::Value> = self
            .draws
            .iter()
            .map(|d| {
                let object: Vec<f32> = [&d.push.model[..], &d.push.color[..], &d.push.specular[..]].concat();
                serde_json::json!({
                    "first_index": d.first_index, "index_count": d.index_count, "vertex_offset": d.vertex_offset, "object": object
                })
            })
            .collect();
        let f = &self.frame;
        let frame: Vec<f32> = [&f.view_proj[..], &f.light_dir[..], &f.light_color[..], &f.ambient[..], &f.eye[..]].concat();
        let json = serde_json::json!({
            "width": self.width, "height": self.height, "samples": self.samples, "reverse_z": self.reverse_z,
            "background": self.background, "blinn": self.blinn, "double_sided": self.double_sided,
            "frame": frame, "draws": draws, "objs": objs,
        });
        std::fs::write(dir.join(format!("{name}.json")), json.to_string())
    }
}

impl PeerAsh {
    /// Draws `peer` (see `PeerScene::new`).
    ///
    /// # Safety
    /// Plain raw Vulkan on the system's first device, with no checks: for the benchmark only.
    pub unsafe fn new(peer: &PeerScene) -> PeerAsh {
        let t0 = Instant::now();
        let PeerScene { vertices, indices, samples, reverse_z, blinn, double_sided, width, height, .. } = peer;
        let (width, height, reverse_z) = (*width, *height, *reverse_z);
        let frame = peer.frame;
        let vk = RawVk::new();
        let device = &vk.device;
        let mut mk = Maker { vk: &vk, images: vec![], memory: vec![] };

        let vb = bytemuck::cast_slice(vertices);
        let (vertex_buffer, _) = mk.buffer(vk::BufferUsageFlags::VERTEX_BUFFER, vb.len() as u64, Some(vb));
        let ib = bytemuck::cast_slice(indices);
        let (index_buffer, _) = mk.buffer(vk::BufferUsageFlags::INDEX_BUFFER, ib.len() as u64, Some(ib));

        let (uniform, _) =
            mk.buffer(vk::BufferUsageFlags::UNIFORM_BUFFER, std::mem::size_of::<FrameUniform>() as u64, Some(bytemuck::bytes_of(&frame)));

        // Target: MSAA colour (or the single-sampled colour), resolve, depth, readback.
        let samples = vk::SampleCountFlags::from_raw(*samples);
        let format = vk::Format::R8G8B8A8_SRGB;
        let color_usage = vk::ImageUsageFlags::COLOR_ATTACHMENT | vk::ImageUsageFlags::TRANSFER_SRC;
        mk.image(format, samples, color_usage, width, height);
        if samples != vk::SampleCountFlags::TYPE_1 {
            mk.image(format, vk::SampleCountFlags::TYPE_1, color_usage, width, height);
        }
        mk.image(vk::Format::D32_SFLOAT, samples, vk::ImageUsageFlags::DEPTH_STENCIL_ATTACHMENT, width, height);
        let (readback, mapped) = mk.buffer(vk::BufferUsageFlags::TRANSFER_DST, width as u64 * height as u64 * 4, None);

        // Pipeline: set 0 binding 0 the frame uniform, a 96-byte push range for both stages.
        let binding = [vk::DescriptorSetLayoutBinding::default()
            .binding(0)
            .descriptor_type(vk::DescriptorType::UNIFORM_BUFFER)
            .descriptor_count(1)
            .stage_flags(vk::ShaderStageFlags::VERTEX | vk::ShaderStageFlags::FRAGMENT)];
        let set_layout =
            device.create_descriptor_set_layout(&vk::DescriptorSetLayoutCreateInfo::default().bindings(&binding), None).unwrap();
        let sizes = [vk::DescriptorPoolSize { ty: vk::DescriptorType::UNIFORM_BUFFER, descriptor_count: 1 }];
        let descriptor_pool =
            device.create_descriptor_pool(&vk::DescriptorPoolCreateInfo::default().max_sets(1).pool_sizes(&sizes), None).unwrap();
        let layouts = [set_layout];
        let set = device
            .allocate_descriptor_sets(&vk::DescriptorSetAllocateInfo::default().descriptor_pool(descriptor_pool).set_layouts(&layouts))
            .unwrap()[0];
        let info = [vk::DescriptorBufferInfo { buffer: uniform, offset: 0, range: vk::WHOLE_SIZE }];
        let write = vk::WriteDescriptorSet::default()
            .dst_set(set)
            .dst_binding(0)
            .descriptor_type(vk::DescriptorType::UNIFORM_BUFFER)
            .buffer_info(&info);
        device.update_descriptor_sets(&[write], &[]);
        let push_range = [vk::PushConstantRange {
            stage_flags: vk::ShaderStageFlags::VERTEX | vk::ShaderStageFlags::FRAGMENT,
            offset: 0,
            size: std::mem::size_of::<Push>() as u32,
        }];
        let layout = device
            .create_pipeline_layout(&vk::PipelineLayoutCreateInfo::default().set_layouts(&layouts).push_constant_ranges(&push_range), None)
            .unwrap();
        let vbind = [vk::VertexInputBindingDescription { binding: 0, stride: 24, input_rate: vk::VertexInputRate::VERTEX }];
        let vattr = [
            vk::VertexInputAttributeDescription { location: 0, binding: 0, format: vk::Format::R32G32B32_SFLOAT, offset: 0 },
            vk::VertexInputAttributeDescription { location: 1, binding: 0, format: vk::Format::R32G32B32_SFLOAT, offset: 12 },
        ];
        let pipeline = vk.pipeline(&PipelineDesc {
            vert: PEER_VERT,
            frag: if *blinn { PEER_BLINN } else { PEER_LAMBERT },
            layout,
            color: format,
            depth: Some((vk::Format::D32_SFLOAT, if reverse_z { vk::CompareOp::GREATER } else { vk::CompareOp::LESS })),
            samples,
            cull: if *double_sided { vk::CullModeFlags::NONE } else { vk::CullModeFlags::BACK },
            vertex_bindings: &vbind,
            vertex_attributes: &vattr,
        });

        let Maker { images, memory, .. } = mk;
        PeerAsh {
            pipeline,
            layout,
            set_layout,
            descriptor_pool,
            set,
            images,
            // The frame reads them by position: vertices, indices, readback (the uniform last).
            buffers: vec![vertex_buffer, index_buffer, readback, uniform],
            memory,
            mapped,
            draws: peer.draws.clone(),
            samples,
            reverse_z,
            width,
            height,
            setup: t0.elapsed(),
            vk,
        }
    }

    /// One frame: record every draw, submit, wait, copy the pixels out into `out`.
    ///
    /// # Safety
    /// `out` must be `width * height * 4` bytes.
    pub unsafe fn frame(&mut self, out: &mut [u8], background: [f32; 4]) {
        let (d, cmd) = (&self.vk.device, self.vk.cmd);
        let msaa = self.samples != vk::SampleCountFlags::TYPE_1;
        let (color, resolve, depth) =
            if msaa { (self.images[0], Some(self.images[1]), self.images[2]) } else { (self.images[0], None, self.images[1]) };
        let range = |aspect| vk::ImageSubresourceRange { aspect_mask: aspect, level_count: 1, layer_count: 1, ..Default::default() };
        let color_range = range(vk::ImageAspectFlags::COLOR);
        self.vk.begin();
        let to_color = |image| {
            vk::ImageMemoryBarrier2::default()
                .src_stage_mask(vk::PipelineStageFlags2::COLOR_ATTACHMENT_OUTPUT)
                .src_access_mask(vk::AccessFlags2::COLOR_ATTACHMENT_WRITE)
                .dst_stage_mask(vk::PipelineStageFlags2::COLOR_ATTACHMENT_OUTPUT)
                .dst_access_mask(vk::AccessFlags2::COLOR_ATTACHMENT_WRITE | vk::AccessFlags2::COLOR_ATTACHMENT_READ)
                .old_layout(vk::ImageLayout::UNDEFINED)
                .new_layout(vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL)
                .image(image)
                .subresource_range(color_range)
        };
        let mut barriers = vec![to_color(color.0)];
        barriers.extend(resolve.map(|r| to_color(r.0)));
        let depth_stages = vk::PipelineStageFlags2::EARLY_FRAGMENT_TESTS | vk::PipelineStageFlags2::LATE_FRAGMENT_TESTS;
        barriers.push(
            vk::ImageMemoryBarrier2::default()
                .src_stage_mask(depth_stages)
                .src_access_mask(vk::AccessFlags2::DEPTH_STENCIL_ATTACHMENT_WRITE)
                .dst_stage_mask(depth_stages)
                .dst_access_mask(vk::AccessFlags2::DEPTH_STENCIL_ATTACHMENT_WRITE | vk::AccessFlags2::DEPTH_STENCIL_ATTACHMENT_READ)
                .old_layout(vk::ImageLayout::UNDEFINED)
                .new_layout(vk::ImageLayout::DEPTH_ATTACHMENT_OPTIMAL)
                .image(depth.0)
                .subresource_range(range(vk::ImageAspectFlags::DEPTH)),
        );
        d.cmd_pipeline_barrier2(cmd, &vk::DependencyInfo::default().image_memory_barriers(&barriers));
        let mut color_att = vk::RenderingAttachmentInfo::default()
            .image_view(color.1)
            .image_layout(vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL)
            .load_op(vk::AttachmentLoadOp::CLEAR)
            .store_op(vk::AttachmentStoreOp::STORE)
            .clear_value(vk::ClearValue { color: vk::ClearColorValue { float32: background } });
        if let Some(r) = resolve {
            color_att = color_att
                .store_op(vk::AttachmentStoreOp::DONT_CARE)
                .resolve_mode(vk::ResolveModeFlags::AVERAGE)
                .resolve_image_view(r.1)
                .resolve_image_layout(vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL);
        }
        let colors = [color_att];
        let depth_att = vk::RenderingAttachmentInfo::default()
            .image_view(depth.1)
            .image_layout(vk::ImageLayout::DEPTH_ATTACHMENT_OPTIMAL)
            .load_op(vk::AttachmentLoadOp::CLEAR)
            .store_op(vk::AttachmentStoreOp::DONT_CARE)
            .clear_value(vk::ClearValue {
                depth_stencil: vk::ClearDepthStencilValue { depth: if self.reverse_z { 0.0 } else { 1.0 }, stencil: 0 },
            });
        let extent = vk::Extent2D { width: self.width, height: self.height };
        let area = vk::Rect2D { offset: vk::Offset2D::default(), extent };
        d.cmd_begin_rendering(
            cmd,
            &vk::RenderingInfo::default().render_area(area).layer_count(1).color_attachments(&colors).depth_attachment(&depth_att),
        );
        d.cmd_set_viewport(
            cmd,
            0,
            &[vk::Viewport { width: extent.width as f32, height: extent.height as f32, max_depth: 1.0, ..Default::default() }],
        );
        d.cmd_set_scissor(cmd, 0, &[area]);
        d.cmd_bind_pipeline(cmd, vk::PipelineBindPoint::GRAPHICS, self.pipeline);
        d.cmd_bind_descriptor_sets(cmd, vk::PipelineBindPoint::GRAPHICS, self.layout, 0, &[self.set], &[]);
        d.cmd_bind_vertex_buffers(cmd, 0, &[self.buffers[0]], &[0]);
        d.cmd_bind_index_buffer(cmd, self.buffers[1], 0, vk::IndexType::UINT32);
        let stages = vk::ShaderStageFlags::VERTEX | vk::ShaderStageFlags::FRAGMENT;
        for draw in &self.draws {
            d.cmd_push_constants(cmd, self.layout, stages, 0, bytemuck::bytes_of(&draw.push));
            d.cmd_draw_indexed(cmd, draw.index_count, 1, draw.first_index, draw.vertex_offset, 0);
        }
        d.cmd_end_rendering(cmd);
        self.vk.copy_out_and_wait(resolve.unwrap_or(color).0, self.buffers[2], self.width, self.height);
        out.copy_from_slice(std::slice::from_raw_parts(self.mapped, out.len()));
    }
}

impl Drop for PeerAsh {
    fn drop(&mut self) {
        // SAFETY: nothing of the peer's is in use once the device is idle.
        unsafe {
            self.vk.destroy(self.pipeline, self.layout, &self.images, &self.buffers, &self.memory);
            self.vk.device.destroy_descriptor_pool(self.descriptor_pool, None);
            self.vk.device.destroy_descriptor_set_layout(self.set_layout, None);
        }
    }
}
