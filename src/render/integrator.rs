//! The seam between `SceneRenderer` and the renderer of each integrator: the rasterizer
//! (`raster`), the ray tracers (`tracer`) and radiosity's display (`radiosity`). Each submits
//! frames into frame slots and finishes them; what only some can do has a default here (one
//! frame in flight, no progress, no samples to add, no particles), so `SceneRenderer` asks
//! its one renderer and never matches on which it is.

use std::time::Duration;

use super::plan::FramePlan;
use super::radiosity::RadiosityRenderer;
use super::raster::Rasterizer;
use super::stats::RenderStats;
use super::tracer::{Progress, Tracer};
use crate::error::{Error, Result};
use crate::gpu::Context;
use crate::output::Pixels;
use crate::scene::particles::Particle;
use crate::scene::Scene;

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

impl Integrator for Rasterizer {
    fn stats(&self) -> &RenderStats {
        Rasterizer::stats(self)
    }
    fn plan(&self) -> &FramePlan {
        Rasterizer::plan(self)
    }
    fn context(&self) -> &Context {
        Rasterizer::context(self)
    }
    fn submit_frame(&mut self, scene: &Scene, slot: usize) -> Result<()> {
        Rasterizer::submit_frame(self, scene, slot)
    }
    fn finish_frame(&mut self, slot: usize, out: &mut Pixels) -> Result<()> {
        Rasterizer::finish_frame(self, slot, out)
    }
    fn slot_pending(&self, slot: usize) -> bool {
        Rasterizer::slot_pending(self, slot)
    }
    fn finish_all(&mut self) -> Result<()> {
        Rasterizer::finish_all(self)
    }
    fn render_into(&mut self, scene: &Scene, out: &mut Pixels) -> Result<()> {
        Rasterizer::render_into(self, scene, out)
    }
    fn set_frame_timeout(&mut self, timeout: Duration) {
        Rasterizer::set_frame_timeout(self, timeout)
    }
    fn wait_idle(&mut self) -> Result<()> {
        Rasterizer::wait_idle(self)
    }
    fn set_frames_in_flight(&mut self, frames: usize) -> Result<()> {
        Rasterizer::set_frames_in_flight(self, frames)
    }
    fn frames_in_flight(&self) -> usize {
        Rasterizer::frames_in_flight(self)
    }
    fn advance(&mut self, frames: u64) {
        Rasterizer::advance(self, frames)
    }
    fn frame_number(&self) -> u64 {
        Rasterizer::frame_number(self)
    }
    fn read_particles(&mut self, index: usize) -> Result<Vec<Particle>> {
        Rasterizer::read_particles(self, index)
    }
    fn read_particle_order(&mut self, index: usize) -> Result<Vec<u32>> {
        Rasterizer::read_particle_order(self, index)
    }
}

/// A traced frame is traced whole by `submit_frame` (its graph submits tile by tile) and
/// waits in the readback buffer for `finish_frame`.
impl Integrator for Tracer {
    fn stats(&self) -> &RenderStats {
        Tracer::stats(self)
    }
    fn plan(&self) -> &FramePlan {
        Tracer::plan(self)
    }
    fn context(&self) -> &Context {
        Tracer::context(self)
    }
    fn submit_frame(&mut self, scene: &Scene, _slot: usize) -> Result<()> {
        self.trace_frame_only(scene)
    }
    fn finish_frame(&mut self, _slot: usize, out: &mut Pixels) -> Result<()> {
        self.read_frame(out)
    }
    fn slot_pending(&self, slot: usize) -> bool {
        slot == 0 && self.pending
    }
    fn finish_all(&mut self) -> Result<()> {
        self.pending = false;
        Ok(())
    }
    fn render_into(&mut self, scene: &Scene, out: &mut Pixels) -> Result<()> {
        Tracer::render_into(self, scene, out)
    }
    fn set_frame_timeout(&mut self, timeout: Duration) {
        self.commands().set_timeout(timeout)
    }
    fn wait_idle(&mut self) -> Result<()> {
        self.commands().wait_idle()
    }
    fn set_progress(&mut self, progress: Option<Progress>) {
        Tracer::set_progress(self, progress)
    }
    fn instance_of_slot(&self, slot: u32) -> Option<u32> {
        Tracer::instance_of_slot(self, slot)
    }
    fn render_more(&mut self, scene: &Scene, extra: u32) -> Option<Result<Pixels>> {
        let mut out = Pixels::Hdr(image::Rgba32FImage::new(0, 0));
        Some(self.trace_more(scene, extra).and_then(|_| self.read_frame(&mut out)).map(|_| out))
    }
}

/// Radiosity draws the solution whole in `submit_frame`; the pixels wait for `finish_frame`.
impl Integrator for RadiosityRenderer {
    fn stats(&self) -> &RenderStats {
        RadiosityRenderer::stats(self)
    }
    fn plan(&self) -> &FramePlan {
        RadiosityRenderer::plan(self)
    }
    fn context(&self) -> &Context {
        RadiosityRenderer::context(self)
    }
    fn submit_frame(&mut self, scene: &Scene, _slot: usize) -> Result<()> {
        let mut px = Pixels::Hdr(image::Rgba32FImage::new(0, 0));
        RadiosityRenderer::render_into(self, scene, &mut px)?;
        self.pending = Some(px);
        Ok(())
    }
    fn finish_frame(&mut self, _slot: usize, out: &mut Pixels) -> Result<()> {
        *out = self.pending.take().ok_or_else(|| Error::invalid("radiosity frame", "no frame was submitted"))?;
        Ok(())
    }
    fn slot_pending(&self, slot: usize) -> bool {
        slot == 0 && self.pending.is_some()
    }
    fn finish_all(&mut self) -> Result<()> {
        self.pending = None;
        Ok(())
    }
    fn render_into(&mut self, scene: &Scene, out: &mut Pixels) -> Result<()> {
        RadiosityRenderer::render_into(self, scene, out)
    }
}
