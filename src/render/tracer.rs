//! The ray tracer's side of `SceneRenderer`: the scene's acceleration structures built once
//! on the CPU and uploaded, and per frame the camera-relative instances and top level, the
//! frame and light buffers, then one submission per tile (no single submission runs long:
//! GPUs have watchdogs) and the pixels read back.

use std::time::{Duration, Instant};

use ash::vk;
use glam::DMat4;

use super::frame;
use super::gpu_scene::{host_buffer, upload_environment, upload_materials};
use super::gpu_types::{FrameData, LightData};
use super::passes::trace::{TraceFrameData, TracePass, COUNTER_WORDS};
use super::passes::{Build, DrawTarget};
use super::plan::{FramePlan, Post};
use super::stats::{RenderStats, TraceStats};
use crate::error::{Error, Result};
use crate::gpu::{Buffer, Commands, Context, Image, Sampler};
use crate::output::{self, Pixels};
use crate::scene::{Projection, Scene};
use crate::trace::emitters::EmitterGpu;
use crate::trace::{Emitters, TraceScene};

/// Called after each tile with (tiles done, tiles in all).
pub type Progress = Box<dyn FnMut(usize, usize) + Send>;

/// What the tracer was made for; a scene that differs here needs another renderer.
#[derive(Debug, Clone, PartialEq)]
struct Made {
    parts: Vec<(usize, usize, usize)>,
    materials: Vec<crate::scene::MaterialDesc>,
    lights: Vec<crate::scene::LightKind>,
    output: crate::scene::OutputDesc,
    render: crate::scene::RenderDesc,
    environment: bool,
}

impl Made {
    fn parts(scene: &Scene) -> impl Iterator<Item = (usize, usize, usize)> + '_ {
        scene.objects.iter().map(|o| (o.mesh, o.material, o.transforms.len()))
    }

    fn of(scene: &Scene) -> Made {
        Made {
            parts: Self::parts(scene).collect(),
            materials: scene.materials.iter().map(|m| m.desc.clone()).collect(),
            lights: scene.lights.iter().map(|l| l.kind).collect(),
            output: scene.output.clone(),
            render: scene.render.clone(),
            environment: scene.environment.is_some(),
        }
    }

    /// Whether `scene` is what this was made from, compared in place (this runs every frame).
    fn matches(&self, scene: &Scene) -> bool {
        self.parts.iter().copied().eq(Self::parts(scene))
            && self.materials.iter().eq(scene.materials.iter().map(|m| &m.desc))
            && self.lights.iter().copied().eq(scene.lights.iter().map(|l| l.kind))
            && self.output == scene.output
            && self.render == scene.render
            && self.environment == scene.environment.is_some()
    }
}

/// Field order is drop order: the command buffer and the pass first, the context last.
pub(crate) struct Tracer {
    commands: Commands,
    pass: TracePass,
    frame: Buffer,
    lights: Option<Buffer>,
    /// Path tracing with area lights: the emitting triangles, rewritten when the eye moves.
    emitters: Option<Buffer>,
    emitter_data: Emitters,
    _materials: Buffer,
    _environment: Option<(Image, Sampler)>,
    traced: TraceScene,
    made: Made,
    /// The camera eye and transforms the instances were last placed for.
    placed_for: Option<(glam::DVec3, Vec<DMat4>)>,
    plan: FramePlan,
    stats: RenderStats,
    progress: Option<Progress>,
    /// Samples per pixel per submission (smaller after a batch ran into the loop budget).
    batch: u32,
    /// A traced frame waits in the readback buffer for `read_frame`.
    pub pending: bool,
    /// Float pixels on their way to 8 bits.
    encode_scratch: Option<image::Rgba32FImage>,
    ctx: Context,
}

fn transforms(scene: &Scene) -> impl Iterator<Item = &DMat4> {
    scene.objects.iter().flat_map(|o| o.transforms.iter())
}

impl Tracer {
    pub fn new(ctx: &Context, scene: &Scene) -> Result<Tracer> {
        Self::build(ctx, scene, false)
    }

    /// `outputs_hits`: each pixel holds its primary hit (instance slot and triangle as raw
    /// bits, t, 1; or all ones, -1, 0 for a miss) instead of a colour: for tests.
    pub fn build(ctx: &Context, scene: &Scene, outputs_hits: bool) -> Result<Tracer> {
        let plan = FramePlan::new(scene);
        let mut stats = RenderStats { load: scene.load_time, ..Default::default() };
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
        // A scene too large for the device's buffers is an error naming the limit and the scene.
        let pass = TracePass::new(&mut build, &traced, env, outputs_hits).map_err(|e| {
            // The per-pixel buffers grow with the output, the others with the geometry.
            let what = match &e {
                Error::TooLarge { what, .. } => what.clone(),
                Error::Alloc { name, .. } => name.clone(),
                _ => return e,
            };
            let (key, problem) = if what.contains("pixels") || what.contains("sums") {
                ("output", "the frame is too large to trace on this device (lower output.width or output.height)")
            } else {
                ("objects", "the scene is too large to trace on this device")
            };
            Error::Scene { file: scene.source.clone(), key: key.into(), problem: format!("{problem}: {e}") }
        })?;
        // Written by the host each frame, as the rasterizer's are.
        let frame =
            host_buffer(ctx, std::mem::size_of::<FrameData>() as u64, vk::BufferUsageFlags::UNIFORM_BUFFER, "frame uniforms", build.stats)?;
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
        let emitter_data = if pass.reads_emitters() { Emitters::of(scene, &traced) } else { Emitters::default() };
        let emitters = if pass.reads_emitters() {
            let bytes = (emitter_data.items.len().max(1) * std::mem::size_of::<EmitterGpu>()) as u64;
            Some(host_buffer(ctx, bytes, vk::BufferUsageFlags::STORAGE_BUFFER, "emitting triangles", build.stats)?)
        } else {
            None
        };
        pass.write_sets(&frame, &materials, lights.as_ref(), env, emitters.as_ref())?;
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
        Ok(Tracer {
            commands,
            pass,
            frame,
            lights,
            emitters,
            emitter_data,
            _materials: materials,
            _environment: environment,
            traced,
            made: Made::of(scene),
            placed_for: None,
            plan,
            stats,
            progress: None,
            batch: scene.render.samples_per_pixel.min(64),
            pending: false,
            encode_scratch: None,
            ctx: ctx.clone(),
        })
    }

    pub fn stats(&self) -> &RenderStats {
        &self.stats
    }

    pub fn plan(&self) -> &FramePlan {
        &self.plan
    }

    pub fn context(&self) -> &Context {
        &self.ctx
    }

    pub fn commands(&mut self) -> &mut Commands {
        &mut self.commands
    }

    pub fn set_progress(&mut self, progress: Option<Progress>) {
        self.progress = progress;
    }

    /// The scene-order instance index of the shader's instance slot `slot` (for hit tests).
    pub fn instance_of_slot(&self, slot: u32) -> Option<u32> {
        self.traced.instance_of_slot(slot)
    }

    fn check_same_scene(&self, scene: &Scene) -> Result<()> {
        if !self.made.matches(scene) {
            return Err(Error::Scene {
                file: scene.source.clone(),
                key: "(scene)".into(),
                problem: "cannot render with this renderer: its objects, materials, lights, output or render settings differ from \
                          the scene this renderer was made for"
                    .into(),
            });
        }
        Ok(())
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

    pub fn render_into(&mut self, scene: &Scene, out: &mut Pixels) -> Result<()> {
        self.trace_frame_only(scene)?;
        self.read_frame(out)
    }

    /// Traces a frame of `scene`, every tile, into the readback buffer.
    pub fn trace_frame_only(&mut self, scene: &Scene) -> Result<()> {
        self.check_same_scene(scene)?;
        let t = Instant::now();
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
                self.emitter_data = Emitters::of(scene, &self.traced);
                buf.write(bytemuck::cast_slice(&self.emitter_data.items))?;
            }
            self.placed_for = Some((scene.camera.eye, transforms(scene).copied().collect()));
        }
        self.stats.frame_data_reused = !moved;
        let (frame_data, lights) = frame::frame_and_lights(scene, &self.plan);
        self.frame.write(bytemuck::bytes_of(&frame_data))?;
        if let Some(l) = &mut self.lights {
            l.write(bytemuck::cast_slice(&lights))?;
        }
        let tf = self.trace_frame(scene);
        self.pass.trace_frame.write(bytemuck::bytes_of(&tf))?;
        self.pass.counters.fill_zero()?;
        self.stats.prepare = t.elapsed();

        let t = Instant::now();
        let (w, h) = (self.plan.target.width, self.plan.target.height);
        let spp = scene.render.samples_per_pixel;
        let n = self.pass.tiles.len();
        let mut redone = 0;
        for i in 0..n {
            // Samples in batches of `self.batch`, one submission each; a batch whose loops
            // ran past the device's budget is reported by the shader, and the tile is traced
            // again in smaller batches (kept for the tiles and frames after).
            let mut first = 0;
            while first < spp {
                let end = (first + self.batch).min(spp);
                let pass = &self.pass;
                self.commands.run(|dev, cmd| {
                    pass.record_tile(dev, cmd, i, [w, h], spp, first..end, end == spp, end == spp && i + 1 == n);
                    Ok(())
                })?;
                let cut =
                    self.pass.counters.mapped().map_or(0, |c| bytemuck::pod_read_unaligned::<u32>(&c[(i * COUNTER_WORDS + 7) * 4..][..4]));
                if cut > 0 {
                    if self.batch == 1 {
                        return Err(Error::Scene {
                            file: scene.source.clone(),
                            key: "render.max_depth".into(),
                            problem: format!(
                                "one sample of a pixel runs more loop iterations than {} allows an invocation (about 65535 on llvmpipe); \
                                 lower render.max_depth or simplify the scene",
                                self.ctx.info().name
                            ),
                        });
                    }
                    self.batch = (self.batch / 4).max(1);
                    redone += 1;
                    self.pass.counters.write_at(i * COUNTER_WORDS * 4, &[0u8; COUNTER_WORDS * 4])?;
                    first = 0;
                    continue;
                }
                first = end;
            }
            if let Some(p) = &mut self.progress {
                p(i + 1, n);
            }
        }
        let render = t.elapsed();
        self.stats.render = render;
        self.pending = true;
        let counters: Vec<u32> = bytemuck::pod_collect_to_vec(self.pass.counters.mapped().unwrap_or(&[]));
        if let Some(ts) = &mut self.stats.trace {
            ts.add_frame(&counters, COUNTER_WORDS, render, rebuilt, moved);
            ts.batch = self.batch;
            ts.batches_redone = redone;
        }
        Ok(())
    }

    /// The last traced frame's pixels into `out` (reusing its memory where it fits).
    pub fn read_frame(&mut self, out: &mut Pixels) -> Result<()> {
        self.pending = false;
        let (w, h) = (self.plan.target.width, self.plan.target.height);
        let t = Instant::now();
        let bytes = self.pass.readback.mapped().ok_or_else(|| Error::invalid("trace readback", "the buffer is not host-visible"))?;
        let floats: &[f32] = bytemuck::cast_slice(bytes);
        match (self.plan.post, &mut *out) {
            (Post::Hdr, Pixels::Hdr(img)) if img.dimensions() == (w, h) => img.copy_from_slice(floats),
            (Post::Hdr, _) | (Post::None, _) => {
                *out = Pixels::Hdr(
                    image::Rgba32FImage::from_raw(w, h, floats.to_vec())
                        .ok_or_else(|| Error::invalid("trace readback", "holds fewer pixels than the output"))?,
                )
            }
            (Post::Encode { tonemap, exposure, encoding }, out) => {
                // The float pixels go through a scratch image the tracer keeps: no allocation per frame.
                let hdr = self.encode_scratch.get_or_insert_with(|| image::Rgba32FImage::new(w, h));
                hdr.copy_from_slice(floats);
                match out {
                    Pixels::Ldr(img) if img.dimensions() == (w, h) => output::encode_into(hdr, tonemap, exposure, encoding, img),
                    out => *out = Pixels::Ldr(output::encode(hdr, tonemap, exposure, encoding)),
                }
            }
        }
        self.stats.readback = t.elapsed();
        Ok(())
    }
}
