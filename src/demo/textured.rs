use ash::vk;
use glam::Mat4;

use super::Vertex;
use crate::error::Result;
use crate::gpu::shader;
use crate::gpu::{upload, ColorFormat, Commands, Context, CullMode, DepthTest, Image, Sampler, SamplerDesc};
use crate::render::passes::colored_mesh::{MeshDraw, MeshDrawDesc};
use crate::render::{Pass, TargetDesc};

/// Texels of the quad's 4x4 texture, row by row from the top: a test reads them back.
pub fn texels() -> Vec<[u8; 4]> {
    (0..16u32)
        .map(|i| {
            let (x, y) = (i % 4, i / 4);
            [(x * 85) as u8, (y * 85) as u8, if (x + y) % 2 == 0 { 255 } else { 40 }, 255]
        })
        .collect()
}

/// A screen-filling quad sampling a 4x4 sRGB texture with nearest filtering: exercises
/// texture upload, samplers and combined-image-sampler descriptors.
pub struct TexturedQuad {
    draw: MeshDraw,
    // Referenced by the descriptor set: dropped after `draw`.
    _texture: Image,
    _sampler: Sampler,
}

impl TexturedQuad {
    pub fn new(ctx: &Context, target: &TargetDesc) -> Result<TexturedQuad> {
        let dev = ctx.device();
        let mut cmds = Commands::new(dev, "texture upload")?;
        let pixels: Vec<u8> = texels().concat();
        let texture = upload::texture(dev, &mut cmds, 4, 4, ColorFormat::Rgba8Srgb, &pixels, "quad texture")?;
        let sampler = Sampler::new(dev, SamplerDesc::nearest(), "quad sampler")?;
        let white = [1.0, 1.0, 1.0];
        // Clip space directly (the transform is identity): uv (0,0) at the top left.
        let vertices = [
            Vertex { position: [-1.0, -1.0, 0.5], color: white, uv: [0.0, 0.0] },
            Vertex { position: [1.0, -1.0, 0.5], color: white, uv: [1.0, 0.0] },
            Vertex { position: [1.0, 1.0, 0.5], color: white, uv: [1.0, 1.0] },
            Vertex { position: [-1.0, 1.0, 0.5], color: white, uv: [0.0, 1.0] },
        ];
        let mut draw = MeshDraw::new(
            ctx,
            target,
            MeshDrawDesc {
                name: "textured quad",
                fragment: shader::TEXTURED_FRAG,
                cull: CullMode::None,
                depth: DepthTest::Off,
                vertices: &vertices,
                indices: &[0, 1, 2, 0, 2, 3],
                texture: Some((&texture, &sampler)),
                lines: None,
            },
        )?;
        draw.set_transform(Mat4::IDENTITY)?;
        Ok(TexturedQuad { draw, _texture: texture, _sampler: sampler })
    }
}

impl Pass for TexturedQuad {
    fn name(&self) -> &str {
        "textured quad"
    }
    fn record(&self, dev: &ash::Device, cmd: vk::CommandBuffer) -> Result<()> {
        self.draw.record(dev, cmd);
        Ok(())
    }
}
