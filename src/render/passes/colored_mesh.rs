//! An indexed mesh of coloured vertices drawn with `mesh.vert` and one transform uniform:
//! the demos' cube and quad, and radiosity's display (vertex radiances, Gouraud-interpolated).

use ash::vk;
use glam::Mat4;

use crate::error::Result;
use crate::gpu::descriptor::{DescriptorSets, Resource};
use crate::gpu::shader::{self, Binding, Shader};
use crate::gpu::{
    upload, Buffer, BufferDesc, BufferMemory, Commands, Context, CullMode, DepthTest, GraphicsDesc, Image, Pipeline, Sampler,
};
use crate::gpu::{VertexAttribute, VertexLayout};
use crate::render::TargetDesc;
use bytemuck::{Pod, Zeroable};

pub struct MeshDraw {
    pipeline: Pipeline,
    sets: DescriptorSets,
    vertices: Buffer,
    indices: Buffer,
    index_count: u32,
    uniform: Buffer,
    lines: bool,
}

pub struct MeshDrawDesc<'a> {
    pub name: &'a str,
    pub fragment: Shader,
    pub cull: CullMode,
    pub depth: DepthTest,
    pub vertices: &'a [Vertex],
    pub indices: &'a [u32],
    pub texture: Option<(&'a Image, &'a Sampler)>,
    /// Line lists (1 px wide) in this rasterization mode instead of triangles (`None`: the
    /// device's default mode; the mode's line feature must be there).
    pub lines: Option<Option<vk::LineRasterizationModeEXT>>,
}

/// The vertex format of `mesh.vert`.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
pub struct Vertex {
    pub position: [f32; 3],
    pub color: [f32; 3],
    pub uv: [f32; 2],
}

impl Vertex {
    pub fn layout() -> VertexLayout {
        let f = |location, format, offset| VertexAttribute { location, format, offset };
        VertexLayout {
            stride: std::mem::size_of::<Vertex>() as u32,
            attributes: vec![
                f(0, vk::Format::R32G32B32_SFLOAT, 0),
                f(1, vk::Format::R32G32B32_SFLOAT, 12),
                f(2, vk::Format::R32G32_SFLOAT, 24),
            ],
            extra_buffers: Vec::new(),
            instance_buffer: None,
        }
    }
}

/// `shaders/include/transform.glsl`, std140.
#[repr(C)]
#[derive(Debug, Clone, Copy, Pod, Zeroable)]
pub struct Transform {
    pub clip_from_object: [f32; 16],
}

const UNIFORM_ONLY: &[Binding] = &[Binding::uniform(0, 0)];
const UNIFORM_AND_TEXTURE: &[Binding] = &[Binding::uniform(0, 0), Binding::texture(0, 1)];

impl MeshDraw {
    pub fn new(ctx: &Context, target: &TargetDesc, d: MeshDrawDesc<'_>) -> Result<MeshDraw> {
        let dev = ctx.device();
        let pipeline = Pipeline::graphics(
            dev,
            &GraphicsDesc {
                name: d.name,
                vertex: shader::MESH_VERT,
                fragment: Some(d.fragment),
                vertex_layout: Vertex::layout(),
                color_format: Some(target.format.vk()),
                depth_format: target.depth_format(),
                samples: target.samples,
                cull: d.cull,
                depth: if target.depth { d.depth } else { DepthTest::Off },
                blend: Default::default(),
                bindings: if d.texture.is_some() { UNIFORM_AND_TEXTURE } else { UNIFORM_ONLY },
                push_constant_size: 0,
                specialization: &[],
                depth_bias: None,
                tessellation: None,
                strip: false,
                wireframe: false,
                lines: d.lines,
            },
        )?;
        let mut cmds = Commands::new(dev, "mesh upload")?;
        let vertices = upload::buffer(
            dev,
            &mut cmds,
            vk::BufferUsageFlags::VERTEX_BUFFER,
            bytemuck::cast_slice(d.vertices),
            &format!("{} vertices", d.name),
        )?;
        let indices = upload::buffer(
            dev,
            &mut cmds,
            vk::BufferUsageFlags::INDEX_BUFFER,
            bytemuck::cast_slice(d.indices),
            &format!("{} indices", d.name),
        )?;
        let uniform_desc = BufferDesc {
            size: std::mem::size_of::<Transform>() as u64,
            usage: vk::BufferUsageFlags::UNIFORM_BUFFER,
            memory: BufferMemory::Upload,
        };
        let uniform = Buffer::new(dev, uniform_desc, &format!("{} transform", d.name))?;
        let layout = pipeline
            .set_layouts
            .first()
            .ok_or_else(|| crate::error::Error::LayoutMismatch(format!("{} + {} declare no set 0", shader::MESH_VERT, d.fragment)))?;
        let sets = DescriptorSets::new(dev, layout, 1, d.name)?;
        let mut writes = vec![(0, Resource::Uniform(&uniform))];
        if let Some((image, sampler)) = d.texture {
            writes.push((1, Resource::Texture(image, sampler)));
        }
        sets.write(0, &writes)?;
        Ok(MeshDraw { pipeline, sets, vertices, indices, index_count: d.indices.len() as u32, uniform, lines: d.lines.is_some() })
    }

    /// Sets the clip-from-object matrix used by the next render.
    pub fn set_transform(&mut self, clip_from_object: Mat4) -> Result<()> {
        let t = Transform { clip_from_object: clip_from_object.to_cols_array() };
        self.uniform.write(bytemuck::bytes_of(&t))
    }

    pub fn record(&self, dev: &ash::Device, cmd: vk::CommandBuffer) {
        // SAFETY: `cmd` is inside a rendering scope whose formats match the pipeline, and
        // every bound resource lives as long as `self`.
        unsafe {
            dev.cmd_bind_pipeline(cmd, vk::PipelineBindPoint::GRAPHICS, self.pipeline.raw);
            dev.cmd_bind_descriptor_sets(cmd, vk::PipelineBindPoint::GRAPHICS, self.pipeline.layout, 0, &[self.sets.raw(0)], &[]);
            dev.cmd_bind_vertex_buffers(cmd, 0, &[self.vertices.raw], &[0]);
            dev.cmd_bind_index_buffer(cmd, self.indices.raw, 0, vk::IndexType::UINT32);
            if self.lines {
                dev.cmd_set_line_width(cmd, 1.0);
            }
            dev.cmd_draw_indexed(cmd, self.index_count, 1, 0, 0, 0);
        }
    }
}
