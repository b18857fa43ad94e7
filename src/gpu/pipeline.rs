//! Graphics pipelines for dynamic rendering and compute pipelines, with layouts derived from
//! shader reflection.

use std::sync::Arc;

use ash::vk;

use super::conv::{self, CullMode};
use super::descriptor::{DescriptorSetLayout, DescriptorSets};
use super::device::Device;
use super::shader::{self, Binding, Shader, ShaderModule};
use crate::error::{Error, Result, VkContext};

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct VertexAttribute {
    pub location: u32,
    pub format: vk::Format,
    pub offset: u32,
}

/// Vertex buffer 0 (stride and attributes), then any further buffers, bound at 1, 2, ...,
/// and a buffer read once per instance at a binding of its own.
#[derive(Debug, Clone, PartialEq, Eq, Hash, Default)]
pub struct VertexLayout {
    pub stride: u32,
    pub attributes: Vec<VertexAttribute>,
    pub extra_buffers: Vec<(u32, Vec<VertexAttribute>)>,
    /// (binding, stride, attributes) of per-instance data.
    pub instance_buffer: Option<(u32, u32, Vec<VertexAttribute>)>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum DepthTest {
    #[default]
    Off,
    /// Reverse-Z: nearer is larger, cleared to 0.
    ReverseZ { write: bool },
    /// Nearer is smaller, cleared to 1.
    Conventional { write: bool },
    /// Passes only where nothing was drawn (depth still at the far plane): the skybox.
    Far { reverse: bool },
}

/// How fragments combine with the colour already in the target.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum Blend {
    #[default]
    Off,
    /// Straight alpha, `src * a + dst * (1 - a)`: draw back to front.
    Alpha,
    /// `src * a + dst`: order-independent glow (fire, sparks).
    Additive,
}

/// Tessellation control and evaluation shaders; the vertex stream is patches of
/// `control_points` vertices.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Tessellation {
    pub control: Shader,
    pub evaluation: Shader,
    pub control_points: u32,
}

#[derive(Debug, Clone)]
pub struct GraphicsDesc<'a> {
    pub name: &'a str,
    pub vertex: Shader,
    /// `None` for depth-only pipelines.
    pub fragment: Option<Shader>,
    pub vertex_layout: VertexLayout,
    /// `None` for pipelines without a colour attachment.
    pub color_format: Option<vk::Format>,
    pub depth_format: Option<vk::Format>,
    pub samples: u32,
    pub cull: CullMode,
    pub depth: DepthTest,
    pub blend: Blend,
    /// What the Rust side binds; checked against the shaders' reflected interface.
    pub bindings: &'a [Binding],
    pub push_constant_size: u32,
    /// Specialization constants (constant_id, value), the same for every stage.
    pub specialization: &'a [(u32, u32)],
    /// Rasterizer depth bias (constant factor, slope factor), for shadow maps.
    pub depth_bias: Option<(f32, f32)>,
    /// Between the vertex and fragment stages; the device must have the feature.
    pub tessellation: Option<Tessellation>,
    /// Triangle strips instead of lists (a quad in four vertices).
    pub strip: bool,
    /// Line lists instead of triangles, with a dynamic width and this rasterization mode
    /// (`None`: the device's default; else VK_EXT_line_rasterization's).
    pub lines: Option<Option<vk::LineRasterizationModeEXT>>,
    /// Triangles drawn as their edges (polygon mode LINE; the device needs fillModeNonSolid).
    pub wireframe: bool,
}

/// A compute pipeline: one shader, its layout from reflection.
#[derive(Debug, Clone)]
pub struct ComputeDesc<'a> {
    pub name: &'a str,
    pub shader: Shader,
    pub bindings: &'a [Binding],
    pub push_constant_size: u32,
    pub specialization: &'a [(u32, u32)],
}

impl<'a> GraphicsDesc<'a> {
    /// A pipeline of one vertex shader and nothing else set: no fragment shader, no
    /// attachments, one sample, back faces culled (`CullMode`'s default), no depth test or
    /// blending. The base of a struct update.
    pub fn new(name: &'a str, vertex: Shader) -> Self {
        GraphicsDesc {
            name,
            vertex,
            fragment: None,
            vertex_layout: VertexLayout::default(),
            color_format: None,
            depth_format: None,
            samples: 1,
            cull: CullMode::default(),
            depth: DepthTest::default(),
            blend: Blend::default(),
            bindings: &[],
            push_constant_size: 0,
            specialization: &[],
            depth_bias: None,
            tessellation: None,
            strip: false,
            lines: None,
            wireframe: false,
        }
    }

    /// The shader names joined for messages: `mesh.vert + color.frag`.
    pub fn shader_names(&self) -> String {
        self.stages().iter().map(|s| s.name()).collect::<Vec<_>>().join(" + ")
    }

    fn stages(&self) -> Vec<Shader> {
        let mut stages = vec![self.vertex];
        if let Some(t) = &self.tessellation {
            stages.extend([t.control, t.evaluation]);
        }
        stages.extend(self.fragment);
        stages
    }
}

pub struct Pipeline {
    pub(crate) raw: vk::Pipeline,
    pub(crate) layout: vk::PipelineLayout,
    pub set_layouts: Vec<DescriptorSetLayout>,
    bind_point: vk::PipelineBindPoint,
    device: Arc<Device>,
}

/// Specialization map entries and data: each constant 4 bytes, in the order given.
fn specialization(constants: &[(u32, u32)]) -> (Vec<vk::SpecializationMapEntry>, Vec<u8>) {
    let entries = constants
        .iter()
        .enumerate()
        .map(|(i, (id, _))| vk::SpecializationMapEntry { constant_id: *id, offset: 4 * i as u32, size: 4 })
        .collect();
    (entries, constants.iter().flat_map(|(_, v)| v.to_ne_bytes()).collect())
}

impl Pipeline {
    /// The pipeline layout for `shaders`, after checking their joined interface against what
    /// Rust binds; `raw` is filled in by the caller.
    fn with_layout(device: &Arc<Device>, name: &str, shaders: &[Shader], bindings: &[Binding], push_size: u32) -> Result<Pipeline> {
        let stages_iface = shaders.iter().map(|s| Ok((s.name(), shader::reflect(*s)?))).collect::<Result<Vec<_>>>()?;
        let iface = shader::merge(&stages_iface)?;
        let names: Vec<&str> = shaders.iter().map(|s| s.name()).collect();
        shader::check(&names.join(" + "), &iface, bindings, push_size)?;
        if push_size > device.info.max_push_constants_size {
            return Err(Error::invalid(
                format!("pipeline {name}"),
                format!("{push_size} bytes of push constants exceed maxPushConstantsSize = {}", device.info.max_push_constants_size),
            ));
        }
        // One set layout per set index up to the highest used, empty where a set is unused.
        let max_set = iface.bindings.keys().map(|(s, _)| *s + 1).max().unwrap_or(0);
        let mut set_layouts = Vec::new();
        for set in 0..max_set {
            let in_set: Vec<_> = iface.bindings.values().filter(|(b, _)| b.set == set).copied().collect();
            set_layouts.push(DescriptorSetLayout::new(device, &in_set, &format!("{name} set {set}"))?);
        }
        let raw_sets: Vec<_> = set_layouts.iter().map(|l| l.raw).collect();
        let ranges = [vk::PushConstantRange { stage_flags: iface.push_stages, offset: 0, size: iface.push_constant_size }];
        let mut layout_info = vk::PipelineLayoutCreateInfo::default().set_layouts(&raw_sets);
        if iface.push_constant_size > 0 {
            layout_info = layout_info.push_constant_ranges(&ranges);
        }
        // SAFETY: a valid create info on a live device.
        let layout = unsafe { device.raw.create_pipeline_layout(&layout_info, None) }.vk("vkCreatePipelineLayout")?;
        device.set_name(layout, &format!("{name} layout"));
        Ok(Pipeline { raw: vk::Pipeline::null(), layout, set_layouts, bind_point: vk::PipelineBindPoint::GRAPHICS, device: device.clone() })
    }

    pub fn compute(device: &Arc<Device>, d: &ComputeDesc<'_>) -> Result<Pipeline> {
        let mut pipeline = Self::with_layout(device, d.name, &[d.shader], d.bindings, d.push_constant_size)?;
        pipeline.bind_point = vk::PipelineBindPoint::COMPUTE;
        let module = ShaderModule::new(device, d.shader)?;
        let (entries, data) = specialization(d.specialization);
        let spec = vk::SpecializationInfo::default().map_entries(&entries).data(&data);
        let stage = vk::PipelineShaderStageCreateInfo::default()
            .stage(vk::ShaderStageFlags::COMPUTE)
            .module(module.raw)
            .name(c"main")
            .specialization_info(&spec);
        let info = vk::ComputePipelineCreateInfo::default().stage(stage).layout(pipeline.layout);
        // SAFETY: every pointer in `info` refers to locals alive for the call.
        let created = unsafe { device.raw.create_compute_pipelines(device.pipeline_cache(), &[info], None) };
        pipeline.raw = created.map_err(|(_, result)| Error::Vulkan { what: "vkCreateComputePipelines", result })?[0];
        device.set_name(pipeline.raw, d.name);
        Ok(pipeline)
    }

    /// One descriptor set of this pipeline's set-0 layout.
    pub fn set0(&self, name: &str) -> Result<DescriptorSets> {
        let layout = self.set_layouts.first().ok_or_else(|| Error::LayoutMismatch(format!("pipeline {name} has no descriptor set 0")))?;
        DescriptorSets::new(&self.device, layout, 1, name)
    }

    /// Binds the pipeline and its set 0.
    pub fn bind(&self, dev: &ash::Device, cmd: vk::CommandBuffer, set0: vk::DescriptorSet) {
        // SAFETY: `cmd` is recording (inside a rendering scope for graphics pipelines).
        unsafe {
            dev.cmd_bind_pipeline(cmd, self.bind_point, self.raw);
            dev.cmd_bind_descriptor_sets(cmd, self.bind_point, self.layout, 0, &[set0], &[]);
        }
    }

    pub fn graphics(device: &Arc<Device>, d: &GraphicsDesc<'_>) -> Result<Pipeline> {
        if d.tessellation.is_some() && !device.info.tessellation {
            return Err(Error::invalid(format!("pipeline {}", d.name), "the device has no tessellation shaders"));
        }
        if d.wireframe && !device.info.fill_mode_non_solid {
            return Err(Error::invalid(format!("pipeline {}", d.name), "the device has no fillModeNonSolid (wireframe)"));
        }
        let samples = conv::sample_count_flag(d.samples)
            .ok_or_else(|| Error::invalid(format!("pipeline {}", d.name), format!("{} samples", d.samples)))?;
        let mut pipeline = Self::with_layout(device, d.name, &d.stages(), d.bindings, d.push_constant_size)?;
        let layout = pipeline.layout;

        let modules = d.stages().iter().map(|s| Ok((s.stage(), ShaderModule::new(device, *s)?))).collect::<Result<Vec<_>>>()?;
        let (entries, data) = specialization(d.specialization);
        let spec = vk::SpecializationInfo::default().map_entries(&entries).data(&data);
        let stages: Vec<_> = modules
            .iter()
            .map(|(stage, m)| {
                vk::PipelineShaderStageCreateInfo::default().stage(*stage).module(m.raw).name(c"main").specialization_info(&spec)
            })
            .collect();
        let vl = &d.vertex_layout;
        let per_vertex = std::iter::once((vl.stride, &vl.attributes)).chain(vl.extra_buffers.iter().map(|(s, a)| (*s, a)));
        let per_vertex = per_vertex.enumerate().map(|(b, (s, a))| (b as u32, s, a, vk::VertexInputRate::VERTEX));
        let per_instance = vl.instance_buffer.iter().map(|(b, s, a)| (*b, *s, a, vk::VertexInputRate::INSTANCE));
        let (mut vb, mut attrs) = (Vec::new(), Vec::new());
        for (binding, stride, attributes, input_rate) in per_vertex.chain(per_instance) {
            vb.push(vk::VertexInputBindingDescription { binding, stride, input_rate });
            attrs.extend(attributes.iter().map(|a| vk::VertexInputAttributeDescription {
                location: a.location,
                binding,
                format: a.format,
                offset: a.offset,
            }));
        }
        let mut vertex_input = vk::PipelineVertexInputStateCreateInfo::default();
        if !attrs.is_empty() {
            vertex_input = vertex_input.vertex_binding_descriptions(&vb).vertex_attribute_descriptions(&attrs);
        }
        let topology = match (d.tessellation.is_some(), d.strip, d.lines.is_some()) {
            (true, ..) => vk::PrimitiveTopology::PATCH_LIST,
            (false, _, true) => vk::PrimitiveTopology::LINE_LIST,
            (false, true, false) => vk::PrimitiveTopology::TRIANGLE_STRIP,
            (false, false, false) => vk::PrimitiveTopology::TRIANGLE_LIST,
        };
        let input_assembly = vk::PipelineInputAssemblyStateCreateInfo::default().topology(topology);
        let tess_state =
            vk::PipelineTessellationStateCreateInfo::default().patch_control_points(d.tessellation.map_or(1, |t| t.control_points));
        let viewport = vk::PipelineViewportStateCreateInfo::default().viewport_count(1).scissor_count(1);
        let mut raster = vk::PipelineRasterizationStateCreateInfo::default()
            .polygon_mode(if d.wireframe { vk::PolygonMode::LINE } else { vk::PolygonMode::FILL })
            .cull_mode(d.cull.vk())
            .front_face(vk::FrontFace::COUNTER_CLOCKWISE)
            .line_width(1.0);
        if let Some((constant, slope)) = d.depth_bias {
            raster = raster.depth_bias_enable(true).depth_bias_constant_factor(constant).depth_bias_slope_factor(slope);
        }
        let mut line_state = vk::PipelineRasterizationLineStateCreateInfoEXT::default();
        if let Some(Some(mode)) = d.lines {
            line_state = line_state.line_rasterization_mode(mode);
            raster = raster.push_next(&mut line_state);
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
        let on = vk::PipelineColorBlendAttachmentState::default()
            .blend_enable(true)
            .color_blend_op(vk::BlendOp::ADD)
            .alpha_blend_op(vk::BlendOp::ADD)
            .src_color_blend_factor(vk::BlendFactor::SRC_ALPHA)
            .color_write_mask(vk::ColorComponentFlags::RGBA);
        let blend_attachment = [match d.blend {
            Blend::Off => vk::PipelineColorBlendAttachmentState::default().color_write_mask(vk::ColorComponentFlags::RGBA),
            Blend::Alpha => on
                .dst_color_blend_factor(vk::BlendFactor::ONE_MINUS_SRC_ALPHA)
                .src_alpha_blend_factor(vk::BlendFactor::ONE)
                .dst_alpha_blend_factor(vk::BlendFactor::ONE_MINUS_SRC_ALPHA),
            // Alpha is left as it was: glow adds light, not coverage.
            Blend::Additive => on
                .dst_color_blend_factor(vk::BlendFactor::ONE)
                .src_alpha_blend_factor(vk::BlendFactor::ZERO)
                .dst_alpha_blend_factor(vk::BlendFactor::ONE),
        }];
        let blend_attachments: &[_] = if d.color_format.is_some() { &blend_attachment } else { &[] };
        let blend = vk::PipelineColorBlendStateCreateInfo::default().attachments(blend_attachments);
        // The front face is dynamic (core in Vulkan 1.3): a draw of mirrored instances (a
        // transform with a negative determinant) flips it, so culling and gl_FrontFacing stay
        // right. Every rendering scope sets it (`set_front_face`) before its first draw.
        let dynamic_states =
            [vk::DynamicState::VIEWPORT, vk::DynamicState::SCISSOR, vk::DynamicState::FRONT_FACE, vk::DynamicState::LINE_WIDTH];
        let lines_dynamic = if d.lines.is_some() { 4 } else { 3 };
        let dynamic = vk::PipelineDynamicStateCreateInfo::default().dynamic_states(&dynamic_states[..lines_dynamic]);
        let color_formats: Vec<vk::Format> = d.color_format.into_iter().collect();
        let mut rendering = vk::PipelineRenderingCreateInfo::default()
            .color_attachment_formats(&color_formats)
            .depth_attachment_format(d.depth_format.unwrap_or(vk::Format::UNDEFINED));
        let mut info = vk::GraphicsPipelineCreateInfo::default()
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
        if d.tessellation.is_some() {
            info = info.tessellation_state(&tess_state);
        }
        // SAFETY: every pointer in `info` refers to locals alive for the call.
        let created = unsafe { device.raw.create_graphics_pipelines(device.pipeline_cache(), &[info], None) };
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

/// Sets which winding is front-facing for the draws that follow: counter-clockwise, or
/// clockwise for instances whose transform mirrors (negative determinant), which reverses
/// the winding of every triangle on screen.
pub fn set_front_face(dev: &ash::Device, cmd: vk::CommandBuffer, mirrored: bool) {
    let face = if mirrored { vk::FrontFace::CLOCKWISE } else { vk::FrontFace::COUNTER_CLOCKWISE };
    // SAFETY: `cmd` is recording; every graphics pipeline has FRONT_FACE as dynamic state.
    unsafe { dev.cmd_set_front_face(cmd, face) };
}
