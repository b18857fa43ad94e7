//! The rasterizer's side of `SceneRenderer`: uploads a scene once (`GpuScene`), builds only
//! the passes its plan names, each with only the pipelines it needs, and renders it as often
//! as asked (camera, lights and transforms may change in between): here what it is made of
//! and its frames in flight; `prepare` a frame's CPU work and recording through the frame
//! graph; `particles` the particle systems as a user drives and reads them.

use std::time::Instant;

use ash::vk;

use super::frame;
use super::frame_graph::{find, FrameGraph, FramePass, Over};
use super::frame_slot::FrameSlot;
use super::gpu_scene::GpuScene;
use super::integrator::Integrator;
use super::made_for::MadeFor;
use super::passes::billboards::Billboards;
use super::passes::particles::ParticleSystems;
use super::passes::shadow::ShadowPass;
use super::passes::{Bindings, Build, DrawTarget, Inputs, Raster, RASTER_PASSES};
use super::plan::{FramePlan, PipelineKey};
use super::stats::RenderStats;
use super::Target;
use crate::error::{Error, Result};
use crate::gpu::{Commands, Context};
use crate::output::Pixels;
use crate::scene::Scene;

mod particles;
mod prepare;

use prepare::FrameInputs;

/// Where displacement maps and bicubic patches are tessellated.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum DisplacementPath {
    /// Tessellation shaders where the device has them, else the CPU's meshes.
    #[default]
    Auto,
    /// Always the CPU's: displaced meshes subdivided at load, patches as tessellated at load.
    Cpu,
}

/// Choices a renderer makes once, when it is made.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct RenderOptions {
    pub displacement: DisplacementPath,
    /// Draw every opaque triangle's edges over the picture (rasterized scenes).
    pub wireframe: Option<super::passes::wireframe::Wireframe>,
}

/// Field order is drop order: the command buffer and the passes (pipelines, sets) first,
/// then what they bind (the uploaded scene, the target), the context last.
pub(crate) struct Rasterizer {
    /// Frames in flight: one slot unless `set_frames_in_flight` asked for more. Slot 0's
    /// command buffer also carries the uploads and the particle readbacks.
    slots: Vec<FrameSlot>,
    /// The frame's passes (each only where the scene needs it: shadows, skybox, billboards,
    /// particles, lines, the wireframe), and the graph of what they use: the order and
    /// every barrier.
    frame: FrameGraph<Raster>,
    gpu: GpuScene,
    target: Target,
    /// Displacement runs in tessellation shaders (else displaced meshes were made on the CPU).
    tessellate: bool,
    pipeline_of: Vec<usize>,
    /// What the renderer was made for, to refuse a scene that changed.
    made: MadeFor,
    reverse_z: bool,
    plan: FramePlan,
    stats: RenderStats,
    /// Float pixels on their way to 8 bits, for outputs tone mapped on the CPU.
    encode_scratch: Option<image::Rgba32FImage>,
    /// The last frame's inputs and CPU work, and which generation of it the bound buffers
    /// hold (each new `Prepared` is a new generation).
    last_frame: Option<(FrameInputs, frame::Prepared, u64)>,
    bound_generation: Option<u64>,
    ctx: Context,
}

impl Rasterizer {
    pub fn with_options(ctx: &Context, scene: &Scene, options: &RenderOptions) -> Result<Rasterizer> {
        let tessellate = options.displacement == DisplacementPath::Auto && ctx.info().tessellation;
        let plan = if tessellate { FramePlan::new(scene) } else { FramePlan::new(scene).without_gpu_patches() };
        let plan = if options.wireframe.is_some() { plan.with_wireframe() } else { plan };
        let mut stats = RenderStats::for_scene(scene);
        let t_upload = Instant::now();
        super::target::check_scene_output(ctx, &plan.target, &scene.source)?;
        // Memory can still run out: say which input asked for it.
        let too_big = |e| match e {
            Error::Alloc { .. } | Error::TooLarge { .. } => Error::Scene {
                file: scene.source.clone(),
                key: "output".into(),
                problem: format!("the render target or the frame graph's other transients do not fit in memory: {e}"),
            },
            e => e,
        };
        // Its images are the frame graph's, made with it.
        let target = Target::for_graph(ctx, plan.target).map_err(too_big)?;
        stats.resources.extend(target.resources());
        let mut commands = Commands::new(ctx.device(), "scene frame")?;
        let reverse_z = scene.camera.reverse_z();
        let target_formats =
            DrawTarget { color: plan.target.format.vk(), depth: plan.depth_format(), samples: plan.target.samples, reverse_z };
        let mut build = Build { ctx, scene, plan: &plan, tessellate, target: target_formats, commands: &mut commands, stats: &mut stats };
        let gpu = GpuScene::upload(&mut build)?;
        build.stats.upload = t_upload.elapsed();

        let t_pipelines = Instant::now();
        let mut passes: Vec<Box<dyn FramePass<Raster>>> = Vec::new();
        let inputs = Inputs { gpu: &gpu, wireframe: options.wireframe.as_ref() };
        for make in RASTER_PASSES {
            passes.extend(make(&mut build, &inputs)?);
        }
        stats.pipeline_creation = t_pipelines.elapsed();
        // Bind what each pass reads.
        passes.iter().try_for_each(|p| p.connect(&Bindings { gpu: &gpu, passes: &passes }))?;
        stats.passes = plan.passes.iter().map(|p| p.name()).collect();

        let pipeline_of: Vec<usize> = scene
            .objects
            .iter()
            .map(|o| plan.pipelines.iter().position(|k| *k == PipelineKey::of_object(scene, o, tessellate)).unwrap_or(0))
            .collect();
        let (shadows, billboards) = (find::<ShadowPass, Raster>(&passes), find::<Billboards, Raster>(&passes));
        let slots = vec![FrameSlot::new(ctx, commands, &gpu, shadows, billboards, 0)?];
        let frame = FrameGraph::build(&over(ctx, &plan, &target, &slots), passes).map_err(too_big)?;
        frame.report(&mut stats);
        Ok(Rasterizer {
            frame,
            slots,
            gpu,
            target,
            tessellate,
            pipeline_of,
            made: MadeFor::raster(scene),
            reverse_z,
            plan,
            stats,
            encode_scratch: None,
            last_frame: None,
            bound_generation: None,
            ctx: ctx.clone(),
        })
    }

    fn check_same_scene(&self, scene: &Scene) -> Result<()> {
        let sizes_changed = match self.frame.get::<Billboards>() {
            Some(b) => !b.matches(scene),
            None => !scene.billboards.is_empty(),
        };
        let particles_changed = match self.frame.get::<ParticleSystems>() {
            Some(p) => !p.matches(scene),
            None => !scene.particles.is_empty(),
        };
        let problem = if let Some(p) = self.made.difference(scene) {
            Some(p)
        } else if scene.meshes.len() != self.gpu.geometry.scene_meshes || sizes_changed {
            Some("its meshes or billboard sizes differ from the scene this renderer was made for")
        } else if particles_changed {
            Some("its particle emitters differ from the scene this renderer was made for")
        } else if scene.instance_count() * if self.plan.shadows() { 2 } else { 1 } > self.gpu.instance_capacity {
            Some("it has more instances than when the renderer was made")
        } else if scene.camera.reverse_z() != self.reverse_z {
            Some("the camera's depth mapping is fixed when the renderer is made")
        } else {
            None
        };
        problem.map_or(Ok(()), |p| Err(super::made_for::refused(scene, p)))
    }
}

/// What the rasterizer's graph is built over: the target, and each slot's host copies of
/// the frame data with the buffers they fill.
fn over<'a>(ctx: &'a Context, plan: &'a FramePlan, target: &'a Target, slots: &[FrameSlot]) -> Over<'a> {
    let first: Vec<(&str, vk::Buffer, vk::Buffer)> = slots.first().map(|s| s.staging().collect()).unwrap_or_default();
    let staged = (first.iter().enumerate())
        .map(|(k, (name, _, bound))| {
            let versions = slots.iter().filter_map(|s| s.staging().nth(k).map(|(_, host, _)| host)).collect();
            (name.to_string(), versions, *bound)
        })
        .collect();
    Over { ctx, plan, slots: slots.len(), target: Some(target), staged, pixels: Vec::new() }
}

impl Integrator for Rasterizer {
    /// How long a frame may take on the GPU before `render` reports a timeout (default
    /// 300 s). After a timeout the renderer refuses work until `wait_idle` returns.
    fn set_frame_timeout(&mut self, timeout: std::time::Duration) {
        self.slots.iter_mut().for_each(|s| s.commands.set_timeout(timeout));
    }

    /// Waits, without a time limit, for a frame that timed out; then the renderer works again.
    fn wait_idle(&mut self) -> Result<()> {
        self.slots.iter_mut().try_for_each(|s| s.commands.wait_idle())
    }

    fn stats(&self) -> &RenderStats {
        &self.stats
    }

    fn plan(&self) -> &FramePlan {
        &self.plan
    }

    fn context(&self) -> &Context {
        &self.ctx
    }

    /// Frames that may be in flight at once (at least 1): `render_sequence` prepares and
    /// submits a frame while earlier ones are still on the GPU. Each slot adds a command
    /// buffer, host copies of the per-frame data and a readback buffer.
    fn set_frames_in_flight(&mut self, frames: usize) -> Result<()> {
        self.finish_all()?;
        let frames = frames.max(1);
        self.target.set_slots(&self.ctx, frames)?;
        while self.slots.len() < frames {
            let i = self.slots.len();
            let mut commands = Commands::new(self.ctx.device(), &format!("scene frame {i}"))?;
            if let Some(t) = self.slots.first().map(|s| s.commands.timeout()) {
                commands.set_timeout(t);
            }
            let (shadows, billboards) = (self.frame.get::<ShadowPass>(), self.frame.get::<Billboards>());
            self.slots.push(FrameSlot::new(&self.ctx, commands, &self.gpu, shadows, billboards, i)?);
        }
        // The graph again, over every slot's versions, from the states the frames so far left.
        self.frame.rebuild(&over(&self.ctx, &self.plan, &self.target, &self.slots))?;
        self.frame.describe_into(&mut self.stats);
        Ok(())
    }

    fn frames_in_flight(&self) -> usize {
        self.slots.len()
    }

    /// Whether frame slot `slot` holds a submitted frame not yet finished.
    fn slot_pending(&self, slot: usize) -> bool {
        self.slots.get(slot).is_some_and(|s| s.commands.pending())
    }

    /// Waits for every frame in flight (their pixels are dropped).
    fn finish_all(&mut self) -> Result<()> {
        self.slots.iter_mut().try_for_each(|s| s.commands.finish())
    }

    /// Prepares `scene`'s next frame into slot `slot` and submits it without waiting.
    fn submit_frame(&mut self, scene: &Scene, slot: usize) -> Result<()> {
        self.check_same_scene(scene)?;
        if slot >= self.slots.len() {
            return Err(Error::invalid(format!("frame slot {slot}"), format!("the renderer has {} frames in flight", self.slots.len())));
        }
        let t = Instant::now();
        if self.slots[slot].commands.pending() {
            return Err(Error::GpuBusy { what: format!("frame slot {slot}") });
        }
        let (inputs, p, generation) = match self.last_frame.take() {
            Some((inputs, p, generation)) if inputs.same_as(scene) => {
                self.stats.frame_data_reused = true;
                (inputs, p, generation)
            }
            Some((mut inputs, _, generation)) => {
                self.stats.frame_data_reused = false;
                inputs.refresh(scene);
                (inputs, self.prepare(scene), generation + 1)
            }
            None => {
                self.stats.frame_data_reused = false;
                (FrameInputs::of(scene), self.prepare(scene), 0)
            }
        };
        self.slots[slot].write(&p, generation)?;
        let copy = self.bound_generation != Some(generation);
        self.stats.prepare = t.elapsed();
        let result = self.record_and_submit(scene, slot, &p, copy);
        if result.is_ok() {
            self.bound_generation = Some(generation);
        }
        self.last_frame = Some((inputs, p, generation));
        result
    }

    /// Waits for the frame in slot `slot` and reads its pixels into `out` (reusing its
    /// memory where it has the output's size and kind).
    fn finish_frame(&mut self, slot: usize, out: &mut Pixels) -> Result<()> {
        let t = Instant::now();
        let Some(s) = self.slots.get_mut(slot) else {
            return Err(Error::invalid(format!("frame slot {slot}"), "no such slot"));
        };
        s.commands.finish()?;
        self.stats.render += t.elapsed();
        let t = Instant::now();
        let (w, h) = (self.plan.target.width, self.plan.target.height);
        let src = super::post::Source::Readback(self.target.readback(slot));
        let post = self.frame.post(slot, self.plan.post, &mut self.stats)?;
        super::post::deliver(post, (w, h), src, &mut self.encode_scratch, out)?;
        self.stats.readback = t.elapsed();
        Ok(())
    }

    /// Moves every particle system `frames` fixed steps on; the next render shows the result.
    fn advance(&mut self, frames: u64) {
        if let Some(p) = self.frame.get_mut::<ParticleSystems>() {
            p.wanted += frames;
        }
    }

    /// The simulation step the next frame shows (0 without particles).
    fn frame_number(&self) -> u64 {
        self.frame.get::<ParticleSystems>().map_or(0, |p| p.wanted)
    }

    /// Emitter `index`'s particles at the step the next frame shows (running the steps
    /// still due), read back from the GPU: for tests and tools.
    fn read_particles(&mut self, index: usize) -> Result<Vec<crate::scene::particles::Particle>> {
        Ok(bytemuck::pod_collect_to_vec(&self.read_particle_buffer(index, false)?))
    }

    /// The draw order of alpha emitter `index` as the last frame's eye sorted it: particle
    /// indices, far to near, dead ones last, then padding past the capacity.
    fn read_particle_order(&mut self, index: usize) -> Result<Vec<u32>> {
        let pairs: Vec<[u32; 2]> = bytemuck::pod_collect_to_vec(&self.read_particle_buffer(index, true)?);
        Ok(pairs.iter().map(|p| p[1]).collect())
    }
}
