//! Renders a `Scene` with the integrator its `render` settings name: the rasterizer
//! (`raster`), rays traced in compute shaders (`tracer`) or a radiosity solution drawn by
//! the rasterizer (`radiosity`), each behind the `Integrator` trait. Made once per scene, it
//! renders as often as asked (camera, lights and transforms may change in between).

use super::integrator::Integrator;
use super::integrator::Progress;
use super::plan::FramePlan;
use super::radiosity::RadiosityRenderer;
use super::raster::Rasterizer;
pub use super::raster::{DisplacementPath, RenderOptions};
use super::stats::RenderStats;
use crate::error::{Error, Result};
use crate::gpu::Context;
use crate::output::Pixels;
use crate::scene::Scene;
use crate::trace::renderer::Tracer;

pub struct SceneRenderer {
    inner: Box<dyn Integrator>,
}

impl SceneRenderer {
    pub fn new(ctx: &Context, scene: &Scene) -> Result<SceneRenderer> {
        Self::with_options(ctx, scene, &RenderOptions::default())
    }

    pub fn with_options(ctx: &Context, scene: &Scene, options: &RenderOptions) -> Result<SceneRenderer> {
        if options.wireframe.is_some() && scene.render.integrator != crate::scene::Integrator::Raster {
            return Err(Error::invalid(
                "wireframe overlay",
                format!(
                    "{} draws with integrator = \"{}\", which rasterizes no scene triangles to outline: use \"raster\"",
                    scene.source,
                    format!("{:?}", scene.render.integrator).to_lowercase()
                ),
            ));
        }
        let inner: Box<dyn Integrator> = if scene.render.ray_traced() {
            Box::new(Tracer::new(ctx, scene)?)
        } else if scene.render.integrator == crate::scene::Integrator::Radiosity {
            Box::new(RadiosityRenderer::new(ctx, scene)?)
        } else {
            Box::new(Rasterizer::with_options(ctx, scene, options)?)
        };
        Ok(SceneRenderer { inner })
    }

    /// A ray tracer whose pixels hold each pixel's primary hit instead of a colour:
    /// (instance slot, triangle) as raw bits, t, 1; a miss is all ones, -1, 0. For tests of
    /// the compute-shader traversal against the CPU's; `instance_of_slot` maps slots back.
    pub fn hits(ctx: &Context, scene: &Scene) -> Result<SceneRenderer> {
        if !scene.render.ray_traced() {
            return Err(Error::invalid("render.integrator", "primary hits come from a ray-traced scene"));
        }
        Ok(SceneRenderer { inner: Box::new(Tracer::build(ctx, scene, true)?) })
    }

    /// The scene-order instance of a hit's instance slot (ray-traced scenes).
    pub fn instance_of_slot(&self, slot: u32) -> Option<u32> {
        self.inner.instance_of_slot(slot)
    }

    /// Called after each tile of a ray-traced frame with (done, all); rasterized frames have one step.
    pub fn set_progress(&mut self, progress: Option<Progress>) {
        self.inner.set_progress(progress)
    }

    /// How long a frame may take on the GPU before `render` reports a timeout (default
    /// 300 s; a ray-traced frame: each tile). After a timeout the renderer refuses work
    /// until `wait_idle` returns.
    pub fn set_frame_timeout(&mut self, timeout: std::time::Duration) {
        self.inner.set_frame_timeout(timeout)
    }

    /// Waits, without a time limit, for a frame that timed out; then the renderer works again.
    pub fn wait_idle(&mut self) -> Result<()> {
        self.inner.wait_idle()
    }

    pub fn stats(&self) -> &RenderStats {
        self.inner.stats()
    }

    pub fn plan(&self) -> &FramePlan {
        self.inner.plan()
    }

    pub fn context(&self) -> &Context {
        self.inner.context()
    }

    /// Renders a frame of `scene` (the one this renderer was made for, perhaps with another
    /// camera, lights or transforms) and returns its pixels.
    pub fn render(&mut self, scene: &Scene) -> Result<Pixels> {
        let (w, h) = (self.plan().target.width, self.plan().target.height);
        let mut out = match self.plan().post {
            super::plan::Post::Hdr => Pixels::Hdr(image::Rgba32FImage::new(w, h)),
            _ => Pixels::Ldr(image::RgbaImage::new(w, h)),
        };
        self.render_into(scene, &mut out)?;
        Ok(out)
    }

    /// `render` into `out`, reusing its memory where it already has the output's size and
    /// kind (8-bit or float), as it does from the second frame on: no allocation per frame.
    pub fn render_into(&mut self, scene: &Scene, out: &mut Pixels) -> Result<()> {
        self.inner.render_into(scene, out)
    }

    /// Progressive rendering: adds `extra` samples to every pixel of the frame rendered last
    /// (same camera and objects) and returns the better picture; its statistics (`stats()`:
    /// the estimated error, samples per pixel) go on accumulating. Ray-traced scenes only.
    pub fn render_more(&mut self, scene: &Scene, extra: u32) -> Result<Pixels> {
        self.inner.render_more(scene, extra).unwrap_or_else(|| {
            Err(Error::Scene {
                file: scene.source.clone(),
                key: "render.integrator".into(),
                problem: format!(
                    "adding samples to a frame needs a ray-traced integrator (whitted or path), not {:?}",
                    scene.render.integrator
                )
                .to_lowercase(),
            })
        })
    }

    /// Frames that may be in flight at once (at least 1): `render_sequence` prepares and
    /// submits a frame while earlier ones are still on the GPU. A ray-traced scene keeps one:
    /// its frames are already split into submissions per tile.
    pub fn set_frames_in_flight(&mut self, frames: usize) -> Result<()> {
        self.inner.set_frames_in_flight(frames)
    }

    pub fn frames_in_flight(&self) -> usize {
        self.inner.frames_in_flight()
    }

    pub(crate) fn slot_pending(&self, slot: usize) -> bool {
        self.inner.slot_pending(slot)
    }

    pub(crate) fn finish_all(&mut self) -> Result<()> {
        self.inner.finish_all()
    }

    /// Raster: prepares and submits without waiting. Ray traced: renders the whole frame
    /// (tile by tile), which `finish_frame` then reads.
    pub(crate) fn submit_frame(&mut self, scene: &Scene, slot: usize) -> Result<()> {
        self.inner.submit_frame(scene, slot)
    }

    pub(crate) fn finish_frame(&mut self, slot: usize, out: &mut Pixels) -> Result<()> {
        self.inner.finish_frame(slot, out)
    }

    /// Moves every particle system `frames` fixed steps on; the next render shows the result.
    pub fn advance(&mut self, frames: u64) {
        self.inner.advance(frames)
    }

    /// The simulation step the next frame shows (0 without particles).
    pub fn frame_number(&self) -> u64 {
        self.inner.frame_number()
    }

    /// Emitter `index`'s particles at the step the next frame shows (running the steps
    /// still due), read back from the GPU: for tests and tools.
    pub fn read_particles(&mut self, index: usize) -> Result<Vec<crate::scene::particles::Particle>> {
        self.inner.read_particles(index)
    }

    /// The draw order of alpha emitter `index` as the last frame's eye sorted it.
    pub fn read_particle_order(&mut self, index: usize) -> Result<Vec<u32>> {
        self.inner.read_particle_order(index)
    }
}
