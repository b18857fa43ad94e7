//! Shadow maps: one depth-only pass per shadow-casting light, each into its layer of a
//! depth array that the forward shaders then sample with a compare sampler.

use ash::vk;

use super::draws::{self, Geometry};
use super::draws::{Raster, RasterFrame};
use super::{Bindings, Build, Inputs};
use crate::error::Error;
use crate::error::Result;
use crate::gpu::barrier::ImageAccess;
use crate::gpu::descriptor::{DescriptorSets, Resource};
use crate::gpu::sampler::Wrap;
use crate::gpu::shader;
use crate::gpu::{Buffer, BufferDesc, BufferMemory, CullMode, DepthTest, GraphicsDesc, Image, ImageDesc, Pipeline, Sampler, SamplerDesc};
use crate::render::bindings;
use crate::render::frame::Draw;
use crate::render::frame_graph::{Declare, FramePass, Rec};
use crate::render::graph::Split;
use crate::render::plan::PassKind;

/// Field order is drop order: the sets before the pipelines' layouts.
pub struct ShadowPass {
    sets: DescriptorSets,
    pipeline: Pipeline,
    /// Bicubic patches cut as the camera's pass cuts them, when the GPU tessellates some.
    patches: Option<(DescriptorSets, Pipeline)>,
    pub map: Image,
    pub sampler: Sampler,
    /// Each layer's clip-from-world matrix, for the forward shaders.
    pub matrices: Buffer,
}

impl ShadowPass {
    /// `None` when the plan has no shadow-casting light.
    pub fn new(b: &mut Build<'_>) -> Result<Option<ShadowPass>> {
        let (ctx, plan, stats) = (b.ctx, b.plan, &mut *b.stats);
        if !plan.shadows() {
            return Ok(None);
        }
        let dev = ctx.device();
        let n = plan.shadow_lights.len() as u32;
        let res = plan.shadow_resolution;
        let usage = vk::ImageUsageFlags::DEPTH_STENCIL_ATTACHMENT | vk::ImageUsageFlags::SAMPLED;
        let map = Image::new(dev, ImageDesc::depth(res, res).usage(usage).array(n), "shadow maps")?;
        stats.resources.push((format!("shadow maps {res}x{res} x{n} D32"), map.memory_size()));
        let sampler = Sampler::new(
            dev,
            SamplerDesc { wrap: Wrap::ClampToEdge, compare: Some(vk::CompareOp::GREATER_OR_EQUAL), ..Default::default() },
            "shadow sampler",
        )?;
        // Filled each frame by a copy from the frame slot's host copy (`FrameSlot`).
        let usage = vk::BufferUsageFlags::STORAGE_BUFFER | vk::BufferUsageFlags::TRANSFER_DST;
        let desc = BufferDesc { size: 64 * n as u64, usage, memory: BufferMemory::Upload };
        let matrices = Buffer::new(dev, desc, "shadow matrices")?;
        stats.resources.push(("shadow matrices".into(), matrices.memory_size()));
        // Both faces: open and double-sided meshes cast shadows too. Reverse-Z: a negative
        // bias pushes stored depth away from the light, more on slopes, so lit surfaces do
        // not shadow themselves.
        let depth_only = GraphicsDesc {
            fragment: None,
            vertex_layout: crate::render::gpu_types::MeshVertex::position_layout(),
            color_format: None,
            depth_format: Some(plan.depth_format()),
            samples: 1,
            cull: CullMode::None,
            depth: DepthTest::ReverseZ { write: true },
            bindings: &[bindings::INSTANCES],
            push_constant_size: 64,
            depth_bias: Some((-2.0, -2.5)),
            ..GraphicsDesc::new("shadow depth", shader::SHADOW_VERT)
        };
        let pipeline = Pipeline::graphics(dev, &depth_only)?;
        stats.pipelines.push(format!("shadow depth ({})", shader::SHADOW_VERT));
        let sets = pipeline.set0("shadow depth")?;
        let patches = if b.tessellate && plan.pipelines.iter().any(|k| k.patches && !k.blend) {
            let tessellation =
                crate::gpu::Tessellation { control: shader::PATCH_TESC, evaluation: shader::PATCH_SHADOW_TESE, control_points: 16 };
            let p = Pipeline::graphics(
                dev,
                &GraphicsDesc {
                    name: "shadow depth, patches",
                    vertex: shader::PATCH_VERT,
                    bindings: &[bindings::FRAME, bindings::INSTANCES],
                    // No culling by the camera's view: a patch out of it may cast into it.
                    specialization: &[(7, 0)],
                    tessellation: Some(tessellation),
                    ..depth_only.clone()
                },
            )?;
            stats.pipelines.push(format!(
                "shadow depth, patches ({} + {} + {})",
                shader::PATCH_VERT,
                shader::PATCH_TESC,
                shader::PATCH_SHADOW_TESE
            ));
            Some((p.set0("shadow depth, patches")?, p))
        } else {
            None
        };
        Ok(Some(ShadowPass { sets, pipeline, patches, map, sampler, matrices }))
    }

    /// Points the pass's sets at the instance buffer (and the frame, which sets the patches'
    /// levels).
    pub fn write_sets(&self, instances: &Buffer, frame: &Buffer) -> Result<()> {
        self.sets.write(0, &[(bindings::INSTANCES.binding, Resource::Storage(instances))])?;
        if let Some((sets, _)) = &self.patches {
            sets.write(
                0,
                &[(bindings::FRAME.binding, Resource::Uniform(frame)), (bindings::INSTANCES.binding, Resource::Storage(instances))],
            )?;
        }
        Ok(())
    }

    /// Layer `layer`'s depth pass: every caster from the light's view.
    pub fn record_layer(
        &self,
        dev: &ash::Device,
        cmd: vk::CommandBuffer,
        geo: &Geometry<'_>,
        layer: usize,
        m: &glam::Mat4,
        casters: &[Draw],
    ) {
        let map = &self.map;
        let extent = vk::Extent2D { width: map.desc.width, height: map.desc.height };
        let area = vk::Rect2D { offset: vk::Offset2D::default(), extent };
        let depth = vk::RenderingAttachmentInfo::default()
            .image_view(map.layer_views[layer])
            .image_layout(vk::ImageLayout::DEPTH_ATTACHMENT_OPTIMAL)
            .load_op(vk::AttachmentLoadOp::CLEAR)
            .store_op(vk::AttachmentStoreOp::STORE)
            .clear_value(vk::ClearValue { depth_stencil: vk::ClearDepthStencilValue { depth: 0.0, stencil: 0 } });
        let info = vk::RenderingInfo::default().render_area(area).layer_count(1).depth_attachment(&depth);
        let viewport = vk::Viewport { width: extent.width as f32, height: extent.height as f32, max_depth: 1.0, ..Default::default() };
        // SAFETY: the layer view is in DEPTH_ATTACHMENT layout; `cmd` is recording.
        unsafe {
            dev.cmd_begin_rendering(cmd, &info);
            dev.cmd_set_viewport(cmd, 0, &[viewport]);
            dev.cmd_set_scissor(cmd, 0, &[area]);
        }
        // Casters draw both faces, so winding does not matter here; the state must be set.
        crate::gpu::pipeline::set_front_face(dev, cmd, false);
        geo.bind(dev, cmd);
        draws::bind(dev, cmd, &self.pipeline, &self.sets);
        // SAFETY: the pipeline's layout has a 64-byte vertex push-constant range.
        unsafe {
            dev.cmd_push_constants(cmd, self.pipeline.layout, vk::ShaderStageFlags::VERTEX, 0, bytemuck::bytes_of(&m.to_cols_array()));
        }
        // Patch casters (drawn from their control points) after the rest.
        for d in casters.iter().filter(|d| d.patch_triangles == 0) {
            geo.draw(dev, cmd, d);
        }
        if let Some((sets, p)) = &self.patches {
            draws::bind(dev, cmd, p, sets);
            // SAFETY: the layout has a 64-byte push-constant range for the evaluation stage.
            unsafe {
                dev.cmd_push_constants(
                    cmd,
                    p.layout,
                    vk::ShaderStageFlags::TESSELLATION_EVALUATION,
                    0,
                    bytemuck::bytes_of(&m.to_cols_array()),
                );
            }
            for d in casters.iter().filter(|d| d.patch_triangles > 0) {
                geo.draw(dev, cmd, d);
            }
        }
        // SAFETY: matches the begin above.
        unsafe { dev.cmd_end_rendering(cmd) };
    }
}

/// The shadow pass where the plan has a shadow-casting light.
pub(crate) fn make(b: &mut Build<'_>, _i: &Inputs<'_>) -> Result<Option<Box<dyn FramePass<Raster>>>> {
    Ok(super::boxed(ShadowPass::new(b)?))
}

/// Layer `n` of the map is step `n`: each draws every caster from its light.
impl FramePass<Raster> for ShadowPass {
    fn draws(&self, kind: PassKind) -> bool {
        matches!(kind, PassKind::ShadowMap(_))
    }

    /// On the instances (and the frame, which sets the patches' levels).
    fn connect(&self, s: &Bindings<'_>) -> Result<()> {
        self.write_sets(&s.gpu.instances, &s.gpu.frame)
    }

    fn import(&mut self, d: &mut Declare<'_>) {
        d.shared.shadow_map = Some(d.import_image("shadow map", self.map.raw, self.map.full_range()));
    }

    fn declare(&mut self, kind: PassKind, d: &mut Declare<'_>) -> Result<()> {
        let PassKind::ShadowMap(layer) = kind else { return Ok(()) };
        let map = d.shared.shadow_map;
        d.draw(layer as u32, kind.name(), |u| {
            // Layer 0 starts the map afresh: each layer clears itself.
            match (map, layer) {
                (Some(m), 0) => u.image_discarding(m, ImageAccess::Depth),
                (Some(m), _) => u.image(m, ImageAccess::Depth),
                (None, _) => u,
            };
        });
        Ok(())
    }

    fn record(&mut self, step: u32, r: &Rec<'_>, f: &mut RasterFrame<'_>) -> Result<Split> {
        let layer = step as usize;
        let m = f
            .prepared
            .shadow_matrices
            .get(layer)
            .ok_or_else(|| Error::invalid(format!("shadow map {layer}"), "the frame has no matrix for it"))?;
        self.record_layer(r.dev, r.cmd, &f.geo, layer, m, &f.prepared.shadow_casters);
        Ok(Split::Done)
    }
}
