//! Billboard groups on the GPU: camera-relative positions rewritten each frame, a sprite per
//! group, and an alpha-tested and a blended pipeline, each only if some group needs it.

use ash::vk;

use super::draws::{self};
use super::draws::{Raster, RasterFrame};
use super::sprite;
use super::{Build, Inputs};
use crate::error::{Error, Result};
use crate::gpu::descriptor::{DescriptorSets, Resource};
use crate::gpu::shader;
use crate::gpu::{Blend, Buffer, BufferDesc, BufferMemory, CullMode, GraphicsDesc, Image, Pipeline, Sampler};
use crate::render::bindings;
use crate::render::frame_graph::{unknown_step, Declare, FramePass, Rec};
use crate::render::graph::Split;
use crate::render::plan::PassKind;
use crate::scene::{AlphaMode, BillboardFacing, Scene};

struct Group {
    positions: Buffer,
    _sprite: Image,
    _sampler: Sampler,
    sets: DescriptorSets,
    blend: bool,
    /// Size, facing and colour, pushed per group.
    push: [f32; 8],
    count: u32,
}

/// Field order is drop order: the groups' sets before the pipelines' layouts.
pub struct Billboards {
    groups: Vec<Group>,
    /// Alpha-tested, then blended.
    pipelines: [Option<Pipeline>; 2],
}

impl Billboards {
    pub fn new(b: &mut Build<'_>, frame: &Buffer) -> Result<Option<Billboards>> {
        let (ctx, scene, target) = (b.ctx, b.scene, &b.target);
        let (commands, stats) = (&mut *b.commands, &mut *b.stats);
        if scene.billboards.is_empty() {
            return Ok(None);
        }
        let dev = ctx.device();
        let mut pipelines: [Option<Pipeline>; 2] = [None, None];
        for blend in [false, true] {
            if !scene.billboards.iter().any(|b| (b.alpha == AlphaMode::Blend) == blend) {
                continue;
            }
            let name = if blend { "billboards+blend" } else { "billboards+alpha_test" };
            let pipeline = Pipeline::graphics(
                dev,
                &GraphicsDesc {
                    fragment: Some(shader::BILLBOARD_FRAG),
                    color_format: Some(target.color),
                    depth_format: Some(target.depth),
                    samples: target.samples,
                    cull: CullMode::None,
                    depth: target.depth_test(!blend),
                    blend: if blend { Blend::Alpha } else { Blend::Off },
                    bindings: &[bindings::FRAME, bindings::BILLBOARDS, bindings::SPRITE],
                    push_constant_size: 32,
                    specialization: &[(0, !blend as u32)],
                    strip: true,
                    ..GraphicsDesc::new(name, shader::BILLBOARD_VERT)
                },
            )?;
            stats.pipelines.push(format!("{name} ({} + {})", shader::BILLBOARD_VERT, shader::BILLBOARD_FRAG));
            pipelines[blend as usize] = Some(pipeline);
        }
        let mut groups = Vec::new();
        for (i, b) in scene.billboards.iter().enumerate() {
            let blend = b.alpha == AlphaMode::Blend;
            let pipeline = pipelines[blend as usize].as_ref().ok_or_else(|| Error::invalid("billboards", "no pipeline for a group"))?;
            let t = &b.texture;
            let name = format!("billboards[{i}]");
            let (sprite, sampler) = sprite::upload(ctx, commands, t, &name, stats)?;
            let size = (b.positions.len() * 16) as u64;
            // Filled each frame by a copy from the frame slot's host copy (`FrameSlot`).
            let usage = vk::BufferUsageFlags::STORAGE_BUFFER | vk::BufferUsageFlags::TRANSFER_DST;
            let desc = BufferDesc { size, usage, memory: BufferMemory::Upload };
            let positions = Buffer::new(dev, desc, &format!("{name} positions"))?;
            stats.resources.push((format!("{name} positions"), size));
            let sets = pipeline.set0(&name)?;
            sets.write(0, &[(0, Resource::Uniform(frame)), (7, Resource::Storage(&positions)), (8, Resource::Texture(&sprite, &sampler))])?;
            let facing = if b.facing == BillboardFacing::Axis { 1.0 } else { 0.0 };
            let push = [b.size[0], b.size[1], facing, 0.0, b.color[0], b.color[1], b.color[2], 1.0];
            groups.push(Group { positions, _sprite: sprite, _sampler: sampler, sets, blend, push, count: b.positions.len() as u32 });
        }
        Ok(Some(Billboards { groups, pipelines }))
    }

    /// Whether `scene` has the groups, of the sizes, these were built for.
    pub fn matches(&self, scene: &Scene) -> bool {
        scene.billboards.len() == self.groups.len()
            && scene.billboards.iter().zip(&self.groups).all(|(b, g)| b.positions.len() == g.count as usize)
    }

    pub fn has(&self, blend: bool) -> bool {
        self.groups.iter().any(|g| g.blend == blend)
    }

    /// Each group's position buffer, which frames fill by copies (`FrameSlot`).
    pub fn position_buffers(&self) -> impl Iterator<Item = &Buffer> {
        self.groups.iter().map(|g| &g.positions)
    }

    /// Draws the alpha-tested groups, or the blended ones: a four-vertex strip per
    /// instance, the group's size, facing and colour pushed.
    pub fn record(&self, dev: &ash::Device, cmd: vk::CommandBuffer, blend: bool) {
        for g in self.groups.iter().filter(|g| g.blend == blend) {
            let Some(pipeline) = &self.pipelines[g.blend as usize] else { continue };
            draws::bind(dev, cmd, pipeline, &g.sets);
            // SAFETY: the layout's push range covers 32 bytes for both stages; no vertex input.
            unsafe {
                let stages = vk::ShaderStageFlags::VERTEX | vk::ShaderStageFlags::FRAGMENT;
                dev.cmd_push_constants(cmd, pipeline.layout, stages, 0, bytemuck::cast_slice(&g.push));
                dev.cmd_draw(cmd, 4, g.count, 0, 0);
            }
        }
    }
}

/// The billboard groups, where the scene has some.
pub(crate) fn make(b: &mut Build<'_>, i: &Inputs<'_>) -> Result<Option<Box<dyn FramePass<Raster>>>> {
    Ok(super::boxed(Billboards::new(b, &i.gpu.frame)?))
}

/// The alpha-tested groups (step 0), after the opaque draws, and the blended ones (step 1)
/// among the transparent.
impl FramePass<Raster> for Billboards {
    fn draws(&self, kind: PassKind) -> bool {
        matches!(kind, PassKind::BillboardsAlphaTested | PassKind::BillboardsBlended)
    }

    fn declare(&mut self, kind: PassKind, d: &mut Declare<'_>) -> Result<()> {
        d.draw_in_target((kind == PassKind::BillboardsBlended) as u32, kind.name(), |_| {});
        Ok(())
    }

    fn record(&mut self, step: u32, r: &Rec<'_>, _f: &mut RasterFrame<'_>) -> Result<Split> {
        if step > 1 {
            return Err(unknown_step("billboards", step));
        }
        Billboards::record(self, r.dev, r.cmd, step == 1);
        Ok(Split::Done)
    }
}
