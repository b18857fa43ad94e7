//! The seam between `SceneRenderer` and the renderer of each integrator: the rasterizer
//! (`raster`), the ray tracers (`trace::renderer`) and radiosity's display (`radiosity`). Each submits
//! frames into frame slots and finishes them; what only some can do has a default here (one
//! frame in flight, no progress, no samples to add, no particles), so `SceneRenderer` asks
//! its one renderer and never matches on which it is. Each renderer implements it in its
//! own module.

use std::time::Duration;

use super::plan::FramePlan;
use super::stats::RenderStats;
use crate::error::{Error, Result};
use crate::gpu::Context;
use crate::output::Pixels;
use crate::scene::particles::Particle;
use crate::scene::Scene;

/// Called after each tile with (pixel samples traced, pixel samples planned) for the
/// current sampling pass.
pub type Progress = Box<dyn FnMut(u64, u64) + Send>;

pub(crate) trait Integrator: Send {
    fn stats(&self) -> &RenderStats;
    fn plan(&self) -> &FramePlan;
    fn context(&self) -> &Context;
    /// Prepares and submits a frame of `scene` in frame slot `slot` (the rasterizer without
    /// waiting; the others render it whole), for `finish_frame` to read.
    fn submit_frame(&mut self, scene: &Scene, slot: usize) -> Result<()>;
    fn finish_frame(&mut self, slot: usize, out: &mut Pixels) -> Result<()>;
    /// A frame was submitted in `slot` and not yet finished.
    fn slot_pending(&self, slot: usize) -> bool;
    /// Forgets (after waiting for) every frame not finished.
    fn finish_all(&mut self) -> Result<()>;

    fn render_into(&mut self, scene: &Scene, out: &mut Pixels) -> Result<()> {
        self.submit_frame(scene, 0)?;
        self.finish_frame(0, out)
    }
    fn set_frame_timeout(&mut self, _timeout: Duration) {}
    fn wait_idle(&mut self) -> Result<()> {
        Ok(())
    }
    fn set_frames_in_flight(&mut self, _frames: usize) -> Result<()> {
        Ok(())
    }
    fn frames_in_flight(&self) -> usize {
        1
    }
    fn set_progress(&mut self, _progress: Option<Progress>) {}
    fn instance_of_slot(&self, _slot: u32) -> Option<u32> {
        None
    }
    /// Adds `extra` samples to every pixel of the last frame; `None`: this integrator cannot.
    fn render_more(&mut self, _scene: &Scene, _extra: u32) -> Option<Result<Pixels>> {
        None
    }
    fn advance(&mut self, _frames: u64) {}
    fn frame_number(&self) -> u64 {
        0
    }
    fn read_particles(&mut self, _index: usize) -> Result<Vec<Particle>> {
        Err(no_particles())
    }
    fn read_particle_order(&mut self, _index: usize) -> Result<Vec<u32>> {
        Err(no_particles())
    }
}

fn no_particles() -> Error {
    Error::invalid("particles", "a ray-traced or radiosity scene has no particle emitters")
}
