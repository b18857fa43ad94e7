//! The ray tracer's side of `SceneRenderer`: the scene's acceleration structures built once
//! on the CPU and uploaded, and per frame the camera-relative instances and top level, the
//! frame and light buffers, then the frame's graph (`nodes::TraceNodes`): the sums reset,
//! the tiles in as many submissions as they need (`tile_run`: no single submission runs
//! long, GPUs have watchdogs) and the copies to the host, whose pixels are then delivered.

use std::time::{Duration, Instant};

use ash::vk;
use glam::DMat4;

use super::emitters::EmitterGpu;
use super::nodes::{self, Trace, TraceFrame, TraceNodes};
use super::pass::{SharedBuffers, TraceFrameData, TracePass, COUNTER_WORDS};
use super::tile_run::{TileJob, TileRun};
use super::{Emitters, TraceScene};
use crate::error::{Error, Result};
use crate::gi::estimate::{adaptive_targets, PictureError, PixelSums};
use crate::gpu::{Buffer, Commands, Context, Image, Sampler};
use crate::output::Pixels;
use crate::render::frame;
use crate::render::frame_graph::{FrameGraph, Over};
use crate::render::gpu_scene::{host_buffer, upload_environment, upload_materials};
use crate::render::gpu_types::{FrameData, LightData};
use crate::render::integrator::{Integrator, Progress};
use crate::render::made_for::{transforms, MadeFor};
use crate::render::passes::{Build, DrawTarget};
use crate::render::plan::FramePlan;
use crate::render::post;
use crate::render::stats::{RenderStats, TraceStats};
use crate::scene::{Projection, Scene};

/// Field order is drop order: the command buffer and the pass first, the context last.
pub(crate) struct Tracer {
    commands: Commands,
    /// The frame's passes (the trace pass's nodes, and auto exposure where the plan asks for
    /// it) and the states of the buffers they use, across frames.
    graph: FrameGraph<Trace>,
    pass: TracePass,
    /// The frame uniforms (the ambient light), for the Whitted shader only.
    frame: Option<Buffer>,
    lights: Option<Buffer>,
    /// Path tracing with area lights: the emitting triangles, rewritten when the eye moves.
    emitters: Option<Buffer>,
    emitter_data: Emitters,
    _materials: Buffer,
    _environment: Option<(Image, Sampler)>,
    traced: TraceScene,
    made: MadeFor,
    /// The camera eye and transforms the instances were last placed for.
    placed_for: Option<(glam::DVec3, Vec<DMat4>)>,
    plan: FramePlan,
    stats: RenderStats,
    progress: Option<Progress>,
    /// Samples per pixel per submission (smaller after a batch ran into the loop budget).
    batch: u32,
    /// Submissions traced again in smaller steps (this frame).
    redone: usize,
    /// Samples every pixel holds (the uniform part of the frame).
    samples: u32,
    /// Rounds of adaptive sampling in this frame.
    rounds: u32,
    /// Barriers the graph derived in this frame's runs (each adaptive round is one).
    barriers: usize,
    /// A traced frame waits in the readback buffer for `read_frame`.
    pub pending: bool,
    /// Float pixels on their way to 8 bits.
    encode_scratch: Option<image::Rgba32FImage>,
    ctx: Context,
}

impl Tracer {
    pub fn new(ctx: &Context, scene: &Scene) -> Result<Tracer> {
        Self::build(ctx, scene, false)
    }

    /// `outputs_hits`: each pixel holds its primary hit (instance slot and triangle as raw
    /// bits, t, 1; or all ones, -1, 0 for a miss) instead of a colour: for tests.
    pub fn build(ctx: &Context, scene: &Scene, outputs_hits: bool) -> Result<Tracer> {
        let plan = FramePlan::new(scene);
        let mut stats = RenderStats::for_scene(scene);
        let t = Instant::now();
        let traced = TraceScene::build(scene, scene.render.acceleration);
        let build_time = t.elapsed();
        let t_upload = Instant::now();
        let mut commands = Commands::new(ctx.device(), "ray-traced frame")?;
        let target =
            DrawTarget { color: plan.target.format.vk(), depth: plan.depth_format(), samples: 1, reverse_z: scene.camera.reverse_z() };
        let mut build = Build { ctx, scene, plan: &plan, tessellate: false, target, commands: &mut commands, stats: &mut stats };
        let environment = upload_environment(ctx, scene, build.commands, build.stats)?;
        let materials = upload_materials(ctx, scene, build.commands, build.stats)?;
        let env = environment.as_ref().map(|(c, s)| (c, s));
        let pass = TracePass::new(&mut build, &traced, env, outputs_hits)?;
        // Written by the host each frame, as the rasterizer's are.
        let frame = if pass.reads_frame_uniforms() {
            let size = std::mem::size_of::<FrameData>() as u64;
            Some(host_buffer(ctx, size, vk::BufferUsageFlags::UNIFORM_BUFFER, "frame uniforms", build.stats)?)
        } else {
            None
        };
        let lights = if plan.needs_lights {
            let n = plan.light_groups.total().max(1) as u64;
            Some(host_buffer(
                ctx,
                n * std::mem::size_of::<LightData>() as u64,
                vk::BufferUsageFlags::STORAGE_BUFFER,
                "lights",
                build.stats,
            )?)
        } else {
            None
        };
        let emitter_data = if pass.reads_emitters() { Emitters::of(scene) } else { Emitters::default() };
        let emitters = if pass.reads_emitters() {
            let bytes = (emitter_data.items.len().max(1) * std::mem::size_of::<EmitterGpu>()) as u64;
            Some(host_buffer(ctx, bytes, vk::BufferUsageFlags::STORAGE_BUFFER, "emitting triangles", build.stats)?)
        } else {
            None
        };
        let shared = SharedBuffers { frame: frame.as_ref(), materials: &materials, lights: lights.as_ref(), emitters: emitters.as_ref() };
        pass.write_sets(&shared, env)?;
        let over = Over { ctx, plan: &plan, slots: 1, target: None, staged: Vec::new(), pixels: vec![&pass.pixels] };
        let graph = FrameGraph::build(&over, vec![Box::new(TraceNodes::new(&pass, &shared))])?;
        graph.report(&mut stats);
        stats.upload = t_upload.elapsed();
        stats.passes = plan.passes.iter().map(|p| p.name()).collect();
        stats.trace = Some(TraceStats {
            acceleration: scene.render.acceleration,
            build: build_time,
            nodes: traced.node_count(),
            sah_cost: traced.sah_cost(),
            structure_bytes: traced.structure_bytes(),
            triangles: traced.triangle_count(),
            instances: scene.instance_count(),
            tiles: pass.tiles.len(),
            ..Default::default()
        });
        let budgeted = pass.loop_budget.is_some();
        Ok(Tracer {
            commands,
            graph,
            pass,
            frame,
            lights,
            emitters,
            emitter_data,
            _materials: materials,
            _environment: environment,
            traced,
            made: MadeFor::traced(scene),
            placed_for: None,
            plan,
            stats,
            progress: None,
            // Where loops are unlimited a dispatch is bounded by its pixel samples alone;
            // under a loop budget the first dispatch is short and the next ones sized from it.
            batch: if budgeted { scene.render.samples_per_pixel.min(64) } else { scene.render.samples_per_pixel },
            redone: 0,
            samples: 0,
            rounds: 0,
            barriers: 0,
            pending: false,
            encode_scratch: None,
            ctx: ctx.clone(),
        })
    }

    fn check_same_scene(&self, scene: &Scene) -> Result<()> {
        self.made.check(scene)
    }

    /// The camera ray's inverse view-projection and the flags `whitted.comp` reads.
    fn trace_frame(&self, scene: &Scene) -> TraceFrameData {
        let cam = &scene.camera;
        let aspect = self.plan.target.width as f64 / self.plan.target.height as f64;
        let proj = cam.projection_matrix(aspect).as_dmat4();
        let inv = (proj * cam.view_relative()).inverse();
        let bg = &scene.output.background;
        let ortho = cam.projection == Projection::Orthographic;
        let forward = cam.forward().as_vec3();
        TraceFrameData {
            inv_view_proj: inv.as_mat4().to_cols_array(),
            background: [bg[0], bg[1], bg[2], bg.get(3).copied().unwrap_or(1.0)],
            flags: [
                (scene.skybox && scene.environment.is_some()) as u32 as f32,
                scene.environment.is_some() as u32 as f32,
                if cam.reverse_z() { 1.0 } else { 0.0 },
                ortho as u32 as f32,
            ],
            forward: forward.extend(0.0).to_array(),
            emitters: [self.emitter_data.items.len() as f32, self.emitter_data.total_power, 0.0, 0.0],
        }
    }

    /// Traces a frame of `scene`, every tile, into the readback buffer: `samples_per_pixel`
    /// for every pixel, then (with `target_error`) rounds of adaptive sampling.
    pub fn trace_frame_only(&mut self, scene: &Scene) -> Result<()> {
        self.check_same_scene(scene)?;
        let t = Instant::now();
        let (moved, rebuilt) = self.prepare(scene)?;
        self.stats.prepare = t.elapsed();
        let t = Instant::now();
        let spp = scene.render.samples_per_pixel;
        self.samples = 0;
        self.rounds = 0;
        self.redone = 0;
        self.barriers = 0;
        self.trace_to(scene, spp, None, true)?;
        if let Some(goal) = scene.render.target_error {
            // Each round at most quadruples a pixel's samples: the variance estimates of few
            // samples are rough, and the next round corrects them.
            while let Some(targets) =
                adaptive_targets(&self.read_sums(), self.plan.target.width as usize, goal, 4, scene.render.max_samples_per_pixel)
            {
                self.trace_to(scene, 0, Some(&targets), false)?;
            }
        }
        self.finish_frame(t.elapsed(), rebuilt, moved);
        Ok(())
    }

    /// Adds `extra` samples to every pixel of the frame traced last, without starting over:
    /// the picture converges further, with the same statistics running (progressive rendering).
    pub fn trace_more(&mut self, scene: &Scene, extra: u32) -> Result<()> {
        self.check_same_scene(scene)?;
        if self.samples == 0 && self.rounds == 0 {
            return self.trace_frame_only(scene);
        }
        let total = self.read_sums().iter().map(|p| p.samples() as u64).max().unwrap_or(0) + extra as u64;
        if extra == 0 || total > crate::scene::render_settings::MAX_SAMPLES_PER_PIXEL as u64 {
            return Err(Error::Scene {
                file: scene.source.clone(),
                key: "render.samples_per_pixel".into(),
                problem: format!(
                    "cannot add {extra} samples: a pixel may hold 1..={} samples in all",
                    crate::scene::render_settings::MAX_SAMPLES_PER_PIXEL
                ),
            });
        }
        self.barriers = 0;
        let t = Instant::now();
        let (moved, rebuilt) = self.prepare(scene)?;
        if moved {
            return Err(Error::Scene {
                file: scene.source.clone(),
                key: "camera".into(),
                problem: "the camera or an object moved since the frame began: render afresh instead of adding samples".into(),
            });
        }
        if self.pass.targets.is_some() {
            let targets: Vec<u32> = self.read_sums().iter().map(|p| p.samples() + extra).collect();
            self.trace_to(scene, 0, Some(&targets), false)?;
        } else {
            self.trace_to(scene, self.samples + extra, None, false)?;
        }
        self.finish_frame(t.elapsed(), rebuilt, moved);
        Ok(())
    }

    /// The camera-relative instances, top level and emitters (when the eye or a transform
    /// moved), and the frame, light and trace uniforms. Returns (moved, rebuild time).
    fn prepare(&mut self, scene: &Scene) -> Result<(bool, Duration)> {
        // Instances and the top level again only when the eye or a transform moved.
        let moved = match &self.placed_for {
            Some((eye, ts)) => *eye != scene.camera.eye || !ts.iter().eq(transforms(scene)),
            None => true,
        };
        let mut rebuilt = Duration::ZERO;
        if moved {
            let tb = Instant::now();
            self.traced.place(scene);
            rebuilt = tb.elapsed();
            self.pass.structures.place(&self.traced)?;
            if let Some(buf) = &mut self.emitters {
                self.emitter_data = Emitters::of(scene);
                buf.write(bytemuck::cast_slice(&self.emitter_data.items))?;
            }
            self.placed_for = Some((scene.camera.eye, transforms(scene).copied().collect()));
        }
        self.stats.frame_data_reused = !moved;
        let (frame_data, lights) = frame::frame_and_lights(scene, &self.plan);
        if let Some(f) = &mut self.frame {
            f.write(bytemuck::bytes_of(&frame_data))?;
        }
        if let Some(l) = &mut self.lights {
            l.write(bytemuck::cast_slice(&lights))?;
        }
        let tf = self.trace_frame(scene);
        self.pass.trace_frame.write(bytemuck::bytes_of(&tf))?;
        self.pass.counters.fill_zero()?;
        Ok((moved, rebuilt))
    }

    /// Every pixel's running statistics, as the last submission left them.
    /// In place where the mapping is aligned for them (it is: mappings are page-aligned), so
    /// the per-frame error estimate copies nothing.
    fn read_sums(&self) -> std::borrow::Cow<'_, [PixelSums]> {
        let bytes = self.pass.sums_readback.mapped().unwrap_or(&[]);
        match bytemuck::try_cast_slice(bytes) {
            Ok(sums) => std::borrow::Cow::Borrowed(sums),
            Err(_) => std::borrow::Cow::Owned(bytemuck::pod_collect_to_vec(bytes)),
        }
    }

    /// Runs the frame's graph: (with `reset`) the sums zeroed, every tile traced until each
    /// pixel holds `uniform` samples, or (adaptive) its entry of `targets`, and the pixels and
    /// sums copied to the host.
    fn trace_to(&mut self, scene: &Scene, uniform: u32, targets: Option<&[u32]>, reset: bool) -> Result<()> {
        let (w, h) = (self.plan.target.width, self.plan.target.height);
        let n = self.pass.tiles.len();
        // Samples per pixel each tile still needs: the most any of its pixels needs.
        let need: Vec<u32> = match targets {
            Some(t) => {
                self.pass.targets.as_mut().map(|b| b.write(bytemuck::cast_slice(t))).transpose()?;
                let sums = self.read_sums();
                self.pass
                    .tiles
                    .iter()
                    .map(|r| {
                        (r[1]..r[1] + r[3])
                            .flat_map(|y| (r[0]..r[0] + r[2]).map(move |x| (y * w + x) as usize))
                            .map(|i| t[i].saturating_sub(sums.get(i).map_or(0, PixelSums::samples)))
                            .max()
                            .unwrap_or(0)
                    })
                    .collect()
            }
            None => {
                // The adaptive variant reads every pixel's count from the buffer, the first pass too.
                if let Some(b) = &mut self.pass.targets {
                    b.write(bytemuck::cast_slice(&vec![uniform; (w * h) as usize]))?;
                }
                vec![uniform.saturating_sub(self.samples); n]
            }
        };
        // An adaptive pixel's target sits in the buffer; the push constant's must not cap it.
        let target = if targets.is_some() { u32::MAX } else { uniform };
        let Tracer { commands, graph, pass, batch, redone, progress, ctx, .. } = self;
        let strata = scene.render.samples_per_pixel;
        let device = ctx.info().name.clone();
        let job = TileJob { pass, need, image: [w, h], strata, target, batch, redone, progress, source: &scene.source, device: &device };
        let mut lent = TraceFrame { pass, tiles: TileRun::new(job) };
        let skipped = nodes::reset_node(graph).filter(|_| !reset);
        graph.run(commands, 0, |node| Some(*node) == skipped, &mut lent)?;
        self.barriers += self.graph.graph.barriers_last();
        if targets.is_none() {
            self.samples = uniform.max(self.samples);
        } else {
            self.rounds += 1;
        }
        Ok(())
    }

    fn finish_frame(&mut self, render: Duration, rebuilt: Duration, moved: bool) {
        self.stats.render = render;
        self.stats.barriers_per_frame = self.barriers;
        self.pending = true;
        let counters: Vec<u32> = bytemuck::pod_collect_to_vec(self.pass.counters.mapped().unwrap_or(&[]));
        let error = PictureError::of(&self.read_sums());
        if let Some(ts) = &mut self.stats.trace {
            ts.add_frame(&counters, COUNTER_WORDS, render, rebuilt, moved);
            ts.batch = self.batch;
            ts.batches_redone = self.redone;
            ts.error = error;
            ts.adaptive_rounds = self.rounds;
        }
    }

    /// The last traced frame's pixels into `out` (reusing its memory where it fits).
    pub fn read_frame(&mut self, out: &mut Pixels) -> Result<()> {
        self.pending = false;
        let (w, h) = (self.plan.target.width, self.plan.target.height);
        let t = Instant::now();
        let bytes = self.pass.readback.mapped().ok_or_else(|| Error::invalid("trace readback", "the buffer is not host-visible"))?;
        let floats: &[f32] = bytemuck::cast_slice(bytes);
        let post = self.graph.post(0, self.plan.post, &mut self.stats)?;
        post::deliver(post, (w, h), post::Source::Floats(floats), &mut self.encode_scratch, out)?;
        self.stats.readback = t.elapsed();
        Ok(())
    }
}

/// A traced frame is traced whole by `submit_frame` (its graph submits tile by tile) and
/// waits in the readback buffer for `finish_frame`.
impl Integrator for Tracer {
    fn stats(&self) -> &RenderStats {
        &self.stats
    }

    fn plan(&self) -> &FramePlan {
        &self.plan
    }

    fn context(&self) -> &Context {
        &self.ctx
    }

    fn set_progress(&mut self, progress: Option<Progress>) {
        self.progress = progress;
    }

    /// The scene-order instance index of the shader's instance slot `slot` (for hit tests).
    fn instance_of_slot(&self, slot: u32) -> Option<u32> {
        self.traced.instance_of_slot(slot)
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

    fn set_frame_timeout(&mut self, timeout: Duration) {
        self.commands.set_timeout(timeout)
    }

    fn wait_idle(&mut self) -> Result<()> {
        self.commands.wait_idle()
    }

    fn render_more(&mut self, scene: &Scene, extra: u32) -> Option<Result<Pixels>> {
        let mut out = Pixels::Hdr(image::Rgba32FImage::new(0, 0));
        Some(self.trace_more(scene, extra).and_then(|_| self.read_frame(&mut out)).map(|_| out))
    }
}
