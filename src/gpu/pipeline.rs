//! Graphics pipelines for dynamic rendering, with layouts derived from shader reflection.

use std::sync::Arc;

use ash::vk;

use super::conv::{self, CullMode};
use super::descriptor::DescriptorSetLayout;
use super::device::Device;
use super::shader::{self, Binding, ShaderModule};
use crate::error::{Error, Result, VkContext};

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct VertexAttribute {
    pub location: u32,
    pub format: vk::Format,
    pub offset: u32,
}

/// Vertex buffer 0 (stride and attributes), then any further buffers, bound at 1, 2, ...
#[derive(Debug, Clone, PartialEq, Eq, Hash, Default)]
pub struct VertexLayout {
    pub stride: u32,
    pub attributes: Vec<VertexAttribute>,
    pub extra_buffers: Vec<(u32, Vec<VertexAttribute>)>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum DepthTest {
    Off,
    /// Reverse-Z: nearer is larger, cleared to 0.
    ReverseZ {
        write: bool,
    },
    /// Nearer is smaller, cleared to 1.
    Conventional {
        write: bool,
    },
    /// Passes only where nothing was drawn (depth still at the far plane): the skybox.
    Far {
        reverse: bool,
    },
}

#[derive(Debug, Clone)]
pub struct GraphicsDesc<'a> {
    pub name: &'a str,
    pub vertex: &'a str,
    /// `None` for depth-only pipelines.
    pub fragment: Option<&'a str>,
    pub vertex_layout: VertexLayout,
    /// `None` for pipelines without a colour attachment.
    pub color_format: Option<vk::Format>,
    pub depth_format: Option<vk::Format>,
    pub samples: u32,
    pub cull: CullMode,
    pub depth: DepthTest,
    pub alpha_blend: bool,
    /// What the Rust side binds; checked against the shaders' reflected interface.
    pub bindings: &'a [Binding],
    pub push_constant_size: u32,
    /// Specialization constants (constant_id, value), the same for every stage.
    pub specialization: &'a [(u32, u32)],
    /// Rasterizer depth bias (constant factor, slope factor), for shadow maps.
    pub depth_bias: Option<(f32, f32)>,
}

impl GraphicsDesc<'_> {
    /// The shader names joined for messages: `mesh.vert + color.frag`.
    pub fn shader_names(&self) -> String {
        match self.fragment {
            Some(f) => format!("{} + {f}", self.vertex),
            None => self.vertex.to_string(),
        }
    }
}

pub struct Pipeline {
    pub(crate) raw: vk::Pipeline,
    pub(crate) layout: vk::PipelineLayout,
    pub set_layouts: Vec<DescriptorSetLayout>,
    device: Arc<Device>,
}

impl Pipeline {
    pub fn graphics(device: &Arc<Device>, d: &GraphicsDesc<'_>) -> Result<Pipeline> {
        let names = d.shader_names();
        let mut stages_iface = vec![(d.vertex, shader::reflect(d.vertex)?)];
        if let Some(f) = d.fragment {
            stages_iface.push((f, shader::reflect(f)?));
        }
        let iface = shader::merge(&stages_iface)?;
        shader::check(&names, &iface, d.bindings, d.push_constant_size)?;
        if d.push_constant_size > device.info.max_push_constants_size {
            return Err(Error::invalid(
                format!("pipeline {}", d.name),
                format!(
                    "{} bytes of push constants exceed maxPushConstantsSize = {}",
                    d.push_constant_size, device.info.max_push_constants_size
                ),
            ));
        }
        let samples = conv::sample_count_flag(d.samples)
            .ok_or_else(|| Error::invalid(format!("pipeline {}", d.name), format!("{} samples", d.samples)))?;

        // One set layout per set index up to the highest used, empty where a set is unused.
        let max_set = iface.bindings.keys().map(|(s, _)| *s + 1).max().unwrap_or(0);
        let mut set_layouts = Vec::new();
        for set in 0..max_set {
            let in_set: Vec<_> = iface.bindings.values().filter(|(b, _)| b.set == set).copied().collect();
            set_layouts.push(DescriptorSetLayout::new(device, &in_set, &format!("{} set {set}", d.name))?);
        }
        let raw_sets: Vec<_> = set_layouts.iter().map(|l| l.raw).collect();
        let ranges = [vk::PushConstantRange { stage_flags: iface.push_stages, offset: 0, size: iface.push_constant_size }];
        let mut layout_info = vk::PipelineLayoutCreateInfo::default().set_layouts(&raw_sets);
        if iface.push_constant_size > 0 {
            layout_info = layout_info.push_constant_ranges(&ranges);
        }
        // SAFETY: a valid create info on a live device.
        let layout = unsafe { device.raw.create_pipeline_layout(&layout_info, None) }.vk("vkCreatePipelineLayout")?;
        let mut pipeline = Pipeline { raw: vk::Pipeline::null(), layout, set_layouts, device: device.clone() };
        device.set_name(layout, &format!("{} layout", d.name));

        let vs = ShaderModule::new(device, d.vertex)?;
        let fs = d.fragment.map(|f| ShaderModule::new(device, f)).transpose()?;
        let entries: Vec<_> = d
            .specialization
            .iter()
            .enumerate()
            .map(|(i, (id, _))| vk::SpecializationMapEntry { constant_id: *id, offset: 4 * i as u32, size: 4 })
            .collect();
        let data: Vec<u8> = d.specialization.iter().flat_map(|(_, v)| v.to_ne_bytes()).collect();
        let spec = vk::SpecializationInfo::default().map_entries(&entries).data(&data);
        let mut stages = vec![vk::PipelineShaderStageCreateInfo::default()
            .stage(vk::ShaderStageFlags::VERTEX)
            .module(vs.raw)
            .name(c"main")
            .specialization_info(&spec)];
        if let Some(fs) = &fs {
            stages.push(
                vk::PipelineShaderStageCreateInfo::default()
                    .stage(vk::ShaderStageFlags::FRAGMENT)
                    .module(fs.raw)
                    .name(c"main")
                    .specialization_info(&spec),
            );
        }
        let layouts = std::iter::once((d.vertex_layout.stride, &d.vertex_layout.attributes))
            .chain(d.vertex_layout.extra_buffers.iter().map(|(s, a)| (*s, a)));
        let (mut vb, mut attrs) = (Vec::new(), Vec::new());
        for (binding, (stride, attributes)) in layouts.enumerate() {
            vb.push(vk::VertexInputBindingDescription { binding: binding as u32, stride, input_rate: vk::VertexInputRate::VERTEX });
            attrs.extend(attributes.iter().map(|a| vk::VertexInputAttributeDescription {
                location: a.location,
                binding: binding as u32,
                format: a.format,
                offset: a.offset,
            }));
        }
        let mut vertex_input = vk::PipelineVertexInputStateCreateInfo::default();
        if !attrs.is_empty() {
            vertex_input = vertex_input.vertex_binding_descriptions(&vb).vertex_attribute_descriptions(&attrs);
        }
        let input_assembly = vk::PipelineInputAssemblyStateCreateInfo::default().topology(vk::PrimitiveTopology::TRIANGLE_LIST);
        let viewport = vk::PipelineViewportStateCreateInfo::default().viewport_count(1).scissor_count(1);
        let mut raster = vk::PipelineRasterizationStateCreateInfo::default()
            .polygon_mode(vk::PolygonMode::FILL)
            .cull_mode(d.cull.vk())
            .front_face(vk::FrontFace::COUNTER_CLOCKWISE)
            .line_width(1.0);
        if let Some((constant, slope)) = d.depth_bias {
            raster = raster.depth_bias_enable(true).depth_bias_constant_factor(constant).depth_bias_slope_factor(slope);
        }
        let multisample = vk::PipelineMultisampleStateCreateInfo::default().rasterization_samples(samples);
        let depth = match d.depth {
            DepthTest::Off => vk::PipelineDepthStencilStateCreateInfo::default(),
            DepthTest::ReverseZ { write } => vk::PipelineDepthStencilStateCreateInfo::default()
                .depth_test_enable(true)
                .depth_write_enable(write)
                .depth_compare_op(vk::CompareOp::GREATER),
            DepthTest::Conventional { write } => vk::PipelineDepthStencilStateCreateInfo::default()
                .depth_test_enable(true)
                .depth_write_enable(write)
                .depth_compare_op(vk::CompareOp::LESS),
            DepthTest::Far { reverse } => vk::PipelineDepthStencilStateCreateInfo::default()
                .depth_test_enable(true)
                .depth_write_enable(false)
                .depth_compare_op(if reverse { vk::CompareOp::GREATER_OR_EQUAL } else { vk::CompareOp::LESS_OR_EQUAL }),
        };
        let blend_attachment = [if d.alpha_blend {
            vk::PipelineColorBlendAttachmentState::default()
                .blend_enable(true)
                .src_color_blend_factor(vk::BlendFactor::SRC_ALPHA)
                .dst_color_blend_factor(vk::BlendFactor::ONE_MINUS_SRC_ALPHA)
                .color_blend_op(vk::BlendOp::ADD)
                .src_alpha_blend_factor(vk::BlendFactor::ONE)
                .dst_alpha_blend_factor(vk::BlendFactor::ONE_MINUS_SRC_ALPHA)
                .alpha_blend_op(vk::BlendOp::ADD)
                .color_write_mask(vk::ColorComponentFlags::RGBA)
        } else {
            vk::PipelineColorBlendAttachmentState::default().color_write_mask(vk::ColorComponentFlags::RGBA)
        }];
        let blend_attachments: &[_] = if d.color_format.is_some() { &blend_attachment } else { &[] };
        let blend = vk::PipelineColorBlendStateCreateInfo::default().attachments(blend_attachments);
        let dynamic_states = [vk::DynamicState::VIEWPORT, vk::DynamicState::SCISSOR];
        let dynamic = vk::PipelineDynamicStateCreateInfo::default().dynamic_states(&dynamic_states);
        let color_formats: Vec<vk::Format> = d.color_format.into_iter().collect();
        let mut rendering = vk::PipelineRenderingCreateInfo::default()
            .color_attachment_formats(&color_formats)
            .depth_attachment_format(d.depth_format.unwrap_or(vk::Format::UNDEFINED));
        let info = vk::GraphicsPipelineCreateInfo::default()
            .stages(&stages)
            .vertex_input_state(&vertex_input)
            .input_assembly_state(&input_assembly)
            .viewport_state(&viewport)
            .rasterization_state(&raster)
            .multisample_state(&multisample)
            .depth_stencil_state(&depth)
            .color_blend_state(&blend)
            .dynamic_state(&dynamic)
            .layout(layout)
            .push_next(&mut rendering);
        // SAFETY: every pointer in `info` refers to locals alive for the call.
        let created = unsafe { device.raw.create_graphics_pipelines(vk::PipelineCache::null(), &[info], None) };
        pipeline.raw = created.map_err(|(_, result)| Error::Vulkan { what: "vkCreateGraphicsPipelines", result })?[0];
        device.set_name(pipeline.raw, d.name);
        Ok(pipeline)
    }
}

impl Drop for Pipeline {
    fn drop(&mut self) {
        // SAFETY: no pending GPU work uses the pipeline (frames wait on their fences).
        unsafe {
            if self.raw != vk::Pipeline::null() {
                self.device.raw.destroy_pipeline(self.raw, None);
            }
            self.device.raw.destroy_pipeline_layout(self.layout, None);
        }
    }
}
