use ash::vk;

use crate::error::Result;
use crate::gpu::shader;
use crate::gpu::{Context, CullMode, GraphicsDesc, Pipeline};
use crate::render::{Pass, TargetDesc};

/// One triangle whose vertices come from the vertex shader: the benchmark's frame.
pub struct Triangle {
    pipeline: Pipeline,
}

impl Triangle {
    pub fn new(ctx: &Context, target: &TargetDesc) -> Result<Triangle> {
        let pipeline = Pipeline::graphics(
            ctx.device(),
            &GraphicsDesc {
                fragment: Some(shader::TRIANGLE_FRAG),
                color_format: Some(target.format.vk()),
                depth_format: target.depth_format(),
                samples: target.samples,
                cull: CullMode::None,
                ..GraphicsDesc::new("triangle", shader::TRIANGLE_VERT)
            },
        )?;
        Ok(Triangle { pipeline })
    }
}

impl Pass for Triangle {
    fn name(&self) -> &str {
        "triangle"
    }
    fn record(&self, dev: &ash::Device, cmd: vk::CommandBuffer) -> Result<()> {
        // SAFETY: `cmd` is inside a rendering scope whose formats match the pipeline.
        unsafe {
            dev.cmd_bind_pipeline(cmd, vk::PipelineBindPoint::GRAPHICS, self.pipeline.raw);
            dev.cmd_draw(cmd, 3, 1, 0, 0);
        }
        Ok(())
    }
}
