//! Rendering offscreen: a target, passes recorded into one command buffer, readback.

pub mod bindings;
pub mod frame;
pub(crate) mod frame_graph;
mod frame_slot;
pub mod frustum;
pub mod geometry;
pub mod gpu_scene;
pub mod gpu_types;
pub mod graph;
pub(crate) mod integrator;
pub(crate) mod made_for;
pub mod material_record;
mod materials;
pub mod passes;
pub mod patch_levels;
pub mod plan;
pub mod portals;
pub(crate) mod post;
mod radiosity;
mod raster;
mod scene_renderer;
pub mod sequence;
pub mod shadow_fit;
pub mod stats;
pub mod target;

use ash::vk;
use image::{Rgba32FImage, RgbaImage};

use crate::error::Result;
use crate::gpu::{Commands, Context};
use crate::output::Pixels;
pub use integrator::Progress;
pub use scene_renderer::{DisplacementPath, RenderOptions, SceneRenderer};
pub use sequence::{render_sequence, SequenceOptions, SequenceStats};
pub use stats::{RadiosityStats, RenderStats, TraceStats};
pub use target::{Target, TargetDesc};

/// Something that records draws inside the target's rendering scope.
pub trait Pass {
    /// A short name for statistics.
    fn name(&self) -> &str;
    fn record(&self, dev: &ash::Device, cmd: vk::CommandBuffer) -> Result<()>;
}

/// Renders passes into an offscreen target and reads the pixels back; reusable frame after
/// frame without re-creating anything.
pub struct Renderer {
    // Field order is drop order: the command buffer and target go before the context.
    commands: Commands,
    target: Target,
    pub clear: [f32; 4],
    ctx: Context,
}

impl Renderer {
    pub fn new(ctx: &Context, desc: TargetDesc) -> Result<Renderer> {
        let target = Target::new(ctx, desc)?;
        let commands = Commands::new(&ctx.device, "frame")?;
        Ok(Renderer { commands, target, clear: [0.0, 0.0, 0.0, 1.0], ctx: ctx.clone() })
    }

    pub fn desc(&self) -> TargetDesc {
        self.target.desc
    }

    pub fn context(&self) -> &Context {
        &self.ctx
    }

    /// Records every pass in order into one command buffer, submits it and waits; the
    /// pixels are then in the readback buffer.
    pub fn render(&mut self, passes: &[&dyn Pass]) -> Result<()> {
        let target = &self.target;
        let clear = self.clear;
        self.commands.run(|dev, cmd| {
            // Reverse-Z: depth clears to 0, infinitely far.
            target.begin(dev, cmd, clear, 0.0)?;
            let recorded = passes.iter().try_for_each(|p| p.record(dev, cmd));
            target.end(dev, cmd)?;
            recorded
        })
    }

    pub fn rgba8(&self) -> Result<RgbaImage> {
        self.target.readback(0).rgba8()
    }

    pub fn rgba8_into(&self, out: &mut RgbaImage) -> Result<()> {
        self.target.readback(0).rgba8_into(out)
    }

    pub fn rgba32f(&self) -> Result<Rgba32FImage> {
        self.target.readback(0).rgba32f()
    }

    /// The last frame's pixels in the target's own precision.
    pub fn pixels(&self) -> Result<Pixels> {
        if self.target.desc.format.is_float() {
            Ok(Pixels::Hdr(self.rgba32f()?))
        } else {
            Ok(Pixels::Ldr(self.rgba8()?))
        }
    }
}
