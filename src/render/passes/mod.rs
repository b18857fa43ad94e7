//! The passes of a scene frame, one module each, each owning its GPU resources and
//! recording itself (`frame_graph::FramePass`). `plan::PassKind` lists them in order; the
//! frame graph asks the pass that draws each to declare it.

pub mod billboards;
pub mod colored_mesh;
pub mod draws;
pub mod exposure;
pub mod forward;
pub mod lines;
pub mod particles;
pub mod shadow;
pub mod skybox;
mod sprite;
pub mod wireframe;

pub(crate) use draws::Raster;
pub use draws::{DrawTarget, Geometry, MeshRange};

use crate::error::Result;
use crate::gpu::{Commands, Context};
use crate::render::frame_graph::{FrameKind, FramePass, Over};
use crate::render::gpu_scene::GpuScene;
use crate::render::plan::{FramePlan, PassKind};
use crate::render::stats::RenderStats;
use crate::scene::Scene;

/// What building the uploaded scene and each pass needs: the context, the scene and its
/// plan, where displacement runs, the target's formats, a command buffer for uploads, and
/// the statistics each adds to (pipelines built, resources and their sizes).
pub struct Build<'a> {
    pub ctx: &'a Context,
    pub scene: &'a Scene,
    pub plan: &'a FramePlan,
    /// Displacement runs in tessellation shaders (else displaced meshes come from the CPU).
    pub tessellate: bool,
    pub target: DrawTarget,
    pub commands: &'a mut Commands,
    pub stats: &'a mut RenderStats,
}

/// What a rasterizer pass is made from beyond `Build`: the uploaded scene, the wireframe
/// asked for.
pub(crate) struct Inputs<'a> {
    pub gpu: &'a GpuScene,
    pub wireframe: Option<&'a wireframe::Wireframe>,
}

/// What a rasterizer pass binds once every pass is made (`FramePass::connect`): the uploaded
/// scene, and the other passes (the shading passes sample the shadow pass's map).
pub(crate) struct Bindings<'a> {
    pub gpu: &'a GpuScene,
    pub passes: &'a [Box<dyn FramePass<Raster>>],
}

/// Makes a rasterizer pass where the plan names what it draws.
pub(crate) type Make = fn(&mut Build<'_>, &Inputs<'_>) -> Result<Option<Box<dyn FramePass<Raster>>>>;

/// The rasterizer's passes, each made only where the scene needs it.
pub(crate) const RASTER_PASSES: [Make; 7] =
    [forward::make, shadow::make, skybox::make, billboards::make, particles::make, lines::make, wireframe::make];

/// `pass`, boxed as a rasterizer pass.
fn boxed<P: FramePass<Raster> + 'static>(pass: Option<P>) -> Option<Box<dyn FramePass<Raster>>> {
    pass.map(|p| Box::new(p) as Box<dyn FramePass<Raster>>)
}

/// The pass every integrator runs for `kind`, made for the graph `over` describes; `None`
/// for kinds an integrator draws itself.
pub(crate) fn shared_pass<K: FrameKind>(kind: PassKind, over: &Over<'_>) -> Result<Option<Box<dyn FramePass<K>>>> {
    let pixels = over.plan.target.width as u64 * over.plan.target.height as u64;
    Ok(match kind {
        PassKind::AutoExposure => Some(Box::new(exposure::ExposurePass::new(over.ctx, pixels, over.slots)?)),
        _ => None,
    })
}
