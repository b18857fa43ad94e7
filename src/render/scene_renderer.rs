//! Renders a `Scene` with the integrator its `render` settings name: the rasterizer
//! (`raster`), rays traced in compute shaders (`tracer`) or a radiosity solution drawn by
//! the rasterizer (`radiosity`). Made once per scene, it renders
//! as often as asked (camera, lights and transforms may change in between).

use super::plan::FramePlan;
use super::radiosity::RadiosityRenderer;
use super::raster::Rasterizer;
pub use super::raster::{DisplacementPath, RenderOptions};
use super::stats::RenderStats;
use super::tracer::{Progress, Tracer};
use crate::error::{Error, Result};
use crate::gpu::Context;
use crate::output::Pixels;
use crate::scene::Scene;

enum Inner {
    Raster(Box<Rasterizer>),
    Trace(Box<Tracer>),
    Radiosity(Box<RadiosityRenderer>),
}

pub struct SceneRenderer {
    inner: Inner,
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
        let inner = if scene.render.ray_traced() {
            Inner::Trace(Box::new(Tracer::new(ctx, scene)?))
        } else if scene.render.integrator == crate::scene::Integrator::Radiosity {
            Inner::Radiosity(Box::new(RadiosityRenderer::new(ctx, scene)?))
        } else {
            Inner::Raster(Box::new(Rasterizer::with_options(ctx, scene, options)?))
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
        Ok(SceneRenderer { inner: Inner::Trace(Box::new(Tracer::build(ctx, scene, true)?)) })
    }

    /// The scene-order instance of a hit's instance slot (ray-traced scenes).
    pub fn instance_of_slot(&self, slot: u32) -> Option<u32> {
        match &self.inner {
            Inner::Trace(t) => t.instance_of_slot(slot),
            Inner::Raster(_) | Inner::Radiosity(_) => None,
        }
    }

    /// Called after each tile of a ray-traced frame with (done, all); rasterized frames have one step.
    pub fn set_progress(&mut self, progress: Option<Progress>) {
        if let Inner::Trace(t) = &mut self.inner {
            t.set_progress(progress);
        }
    }

    /// How long a frame may take on the GPU before `render` reports a timeout (default
    /// 300 s; a ray-traced frame: each tile). After a timeout the renderer refuses work
    /// until `wait_idle` returns.
    pub fn set_frame_timeout(&mut self, timeout: std::time::Duration) {
        match &mut self.inner {
            Inner::Raster(r) => r.set_frame_timeout(timeout),
            Inner::Trace(t) => t.commands().set_timeout(timeout),
            Inner::Radiosity(_) => {}
        }
    }

    /// Waits, without a time limit, for a frame that timed out; then the renderer works again.
    pub fn wait_idle(&mut self) -> Result<()> {
        match &mut self.inner {
            Inner::Raster(r) => r.wait_idle(),
            Inner::Trace(t) => t.commands().wait_idle(),
            Inner::Radiosity(_) => Ok(()),
        }
    }

    pub fn stats(&self) -> &RenderStats {
        match &self.inner {
            Inner::Raster(r) => r.stats(),
            Inner::Trace(t) => t.stats(),
            Inner::Radiosity(r) => r.stats(),
        }
    }

    pub fn plan(&self) -> &FramePlan {
        match &self.inner {
            Inner::Raster(r) => r.plan(),
            Inner::Trace(t) => t.plan(),
            Inner::Radiosity(r) => r.plan(),
        }
    }

    pub fn context(&self) -> &Context {
        match &self.inner {
            Inner::Raster(r) => r.context(),
            Inner::Trace(t) => t.context(),
            Inner::Radiosity(r) => r.context(),
        }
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
        match &mut self.inner {
            Inner::Raster(r) => r.render_into(scene, out),
            Inner::Trace(t) => t.render_into(scene, out),
            Inner::Radiosity(r) => r.render_into(scene, out),
        }
    }

    /// Progressive rendering: adds `extra` samples to every pixel of the frame rendered last
    /// (same camera and objects) and returns the better picture; its statistics (`stats()`:
    /// the estimated error, samples per pixel) go on accumulating. Ray-traced scenes only.
    pub fn render_more(&mut self, scene: &Scene, extra: u32) -> Result<Pixels> {
        match &mut self.inner {
            Inner::Raster(_) | Inner::Radiosity(_) => Err(Error::Scene {
                file: scene.source.clone(),
                key: "render.integrator".into(),
                problem: format!(
                    "adding samples to a frame needs a ray-traced integrator (whitted or path), not {:?}",
                    scene.render.integrator
                )
                .to_lowercase(),
            }),
            Inner::Trace(t) => {
                t.trace_more(scene, extra)?;
                let mut out = Pixels::Hdr(image::Rgba32FImage::new(0, 0));
                t.read_frame(&mut out)?;
                Ok(out)
            }
        }
    }

    /// Frames that may be in flight at once (at least 1): `render_sequence` prepares and
    /// submits a frame while earlier ones are still on the GPU. A ray-traced scene keeps one:
    /// its frames are already split into submissions per tile.
    pub fn set_frames_in_flight(&mut self, frames: usize) -> Result<()> {
        match &mut self.inner {
            Inner::Raster(r) => r.set_frames_in_flight(frames),
            Inner::Trace(_) | Inner::Radiosity(_) => Ok(()),
        }
    }

    pub fn frames_in_flight(&self) -> usize {
        match &self.inner {
            Inner::Raster(r) => r.frames_in_flight(),
            Inner::Trace(_) | Inner::Radiosity(_) => 1,
        }
    }

    pub(crate) fn slot_pending(&self, slot: usize) -> bool {
        match &self.inner {
            Inner::Raster(r) => r.slot_pending(slot),
            Inner::Trace(t) => slot == 0 && t.pending,
            Inner::Radiosity(r) => slot == 0 && r.pending.is_some(),
        }
    }

    pub(crate) fn finish_all(&mut self) -> Result<()> {
        match &mut self.inner {
            Inner::Raster(r) => r.finish_all(),
            Inner::Trace(t) => {
                t.pending = false;
                Ok(())
            }
            Inner::Radiosity(r) => {
                r.pending = None;
                Ok(())
            }
        }
    }

    /// Raster: prepares and submits without waiting. Ray traced: renders the whole frame
    /// (tile by tile), which `finish_frame` then reads.
    pub(crate) fn submit_frame(&mut self, scene: &Scene, slot: usize) -> Result<()> {
        match &mut self.inner {
            Inner::Raster(r) => r.submit_frame(scene, slot),
            Inner::Trace(t) => t.trace_frame_only(scene),
            Inner::Radiosity(r) => {
                let mut px = Pixels::Hdr(image::Rgba32FImage::new(0, 0));
                r.render_into(scene, &mut px)?;
                r.pending = Some(px);
                Ok(())
            }
        }
    }

    pub(crate) fn finish_frame(&mut self, slot: usize, out: &mut Pixels) -> Result<()> {
        match &mut self.inner {
            Inner::Raster(r) => r.finish_frame(slot, out),
            Inner::Trace(t) => t.read_frame(out),
            Inner::Radiosity(r) => {
                *out = r.pending.take().ok_or_else(|| Error::invalid("radiosity frame", "no frame was submitted"))?;
                Ok(())
            }
        }
    }

    /// Moves every particle system `frames` fixed steps on; the next render shows the result.
    pub fn advance(&mut self, frames: u64) {
        if let Inner::Raster(r) = &mut self.inner {
            r.advance(frames);
        }
    }

    /// The simulation step the next frame shows (0 without particles).
    pub fn frame_number(&self) -> u64 {
        match &self.inner {
            Inner::Raster(r) => r.frame_number(),
            Inner::Trace(_) | Inner::Radiosity(_) => 0,
        }
    }

    /// Emitter `index`'s particles at the step the next frame shows (running the steps
    /// still due), read back from the GPU: for tests and tools.
    pub fn read_particles(&mut self, index: usize) -> Result<Vec<crate::scene::particles::Particle>> {
        match &mut self.inner {
            Inner::Raster(r) => r.read_particles(index),
            Inner::Trace(_) | Inner::Radiosity(_) => {
                Err(Error::invalid("particles", "a ray-traced or radiosity scene has no particle emitters"))
            }
        }
    }

    /// The draw order of alpha emitter `index` as the last frame's eye sorted it.
    pub fn read_particle_order(&mut self, index: usize) -> Result<Vec<u32>> {
        match &mut self.inner {
            Inner::Raster(r) => r.read_particle_order(index),
            Inner::Trace(_) | Inner::Radiosity(_) => {
                Err(Error::invalid("particles", "a ray-traced or radiosity scene has no particle emitters"))
            }
        }
    }
}
