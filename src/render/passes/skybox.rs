//! The skybox, after opaque geometry: one screen-covering triangle that passes the depth
//! test only where nothing was drawn, sampling the environment cube by view direction.

use ash::vk;

use super::draws::{self};
use super::draws::{Raster, RasterFrame};
use super::{Bindings, Build, Inputs};
use crate::error::{Error, Result};
use crate::gpu::descriptor::{DescriptorSets, Resource};
use crate::gpu::shader;
use crate::gpu::{Buffer, CullMode, DepthTest, GraphicsDesc, Image, Pipeline, Sampler};
use crate::render::bindings;
use crate::render::frame_graph::{Declare, FramePass, Rec};
use crate::render::graph::Split;
use crate::render::plan::PassKind;

/// Field order is drop order: the set before the pipeline's layout.
pub struct SkyboxPass {
    sets: DescriptorSets,
    pipeline: Pipeline,
}

impl SkyboxPass {
    pub fn new(b: &mut Build<'_>) -> Result<SkyboxPass> {
        let (ctx, target, stats) = (b.ctx, &b.target, &mut *b.stats);
        let pipeline = Pipeline::graphics(
            ctx.device(),
            &GraphicsDesc {
                fragment: Some(shader::SKYBOX_FRAG),
                color_format: Some(target.color),
                depth_format: Some(target.depth),
                samples: target.samples,
                cull: CullMode::None,
                depth: DepthTest::Far { reverse: target.reverse_z },
                bindings: &[bindings::FRAME, bindings::ENVIRONMENT],
                specialization: &[(0, target.reverse_z as u32)],
                ..GraphicsDesc::new("skybox", shader::SKYBOX_VERT)
            },
        )?;
        stats.pipelines.push(format!("skybox ({} + {})", shader::SKYBOX_VERT, shader::SKYBOX_FRAG));
        let sets = pipeline.set0("skybox")?;
        Ok(SkyboxPass { sets, pipeline })
    }

    pub fn write_sets(&self, frame: &Buffer, cube: &Image, sampler: &Sampler) -> Result<()> {
        self.sets.write(
            0,
            &[(bindings::FRAME.binding, Resource::Uniform(frame)), (bindings::ENVIRONMENT.binding, Resource::Texture(cube, sampler))],
        )
    }

    pub fn record(&self, dev: &ash::Device, cmd: vk::CommandBuffer) {
        draws::bind(dev, cmd, &self.pipeline, &self.sets);
        // SAFETY: inside the target's rendering scope; the pipeline has no vertex input.
        unsafe { dev.cmd_draw(cmd, 3, 1, 0, 0) };
    }
}

/// The skybox where the plan draws one.
pub(crate) fn make(b: &mut Build<'_>, _i: &Inputs<'_>) -> Result<Option<Box<dyn FramePass<Raster>>>> {
    if !b.plan.has(PassKind::Skybox) {
        return Ok(None);
    }
    Ok(super::boxed(Some(SkyboxPass::new(b)?)))
}

impl FramePass<Raster> for SkyboxPass {
    fn draws(&self, kind: PassKind) -> bool {
        kind == PassKind::Skybox
    }

    /// On the environment cube.
    fn connect(&self, s: &Bindings<'_>) -> Result<()> {
        let (cube, sampler) = s.gpu.environment.as_ref().ok_or_else(|| Error::invalid("skybox", "the scene has no environment map"))?;
        self.write_sets(&s.gpu.frame, cube, sampler)
    }

    fn declare(&mut self, kind: PassKind, d: &mut Declare<'_>) -> Result<()> {
        d.draw_in_target(0, kind.name(), |_| {});
        Ok(())
    }

    fn record(&mut self, _step: u32, r: &Rec<'_>, _f: &mut RasterFrame<'_>) -> Result<Split> {
        SkyboxPass::record(self, r.dev, r.cmd);
        Ok(Split::Done)
    }
}
