//! The rasterizer's side of `SceneRenderer`: uploads a scene once (`GpuScene`), builds only the passes its plan names,
//! each with only the pipelines it needs, and renders it as often as asked (camera, lights
//! and transforms may change in between) by walking the plan's pass list.

use std::time::Instant;

use ash::vk;

use super::frame::{self, Draw};
use super::frame_slot::FrameSlot;
use super::gpu_scene::GpuScene;
use super::gpu_types::{FrameData, InstanceData};
use super::made_for::MadeFor;
use super::passes::billboards::Billboards;
use super::passes::forward::ForwardPass;
use super::passes::lines::LinePass;
use super::passes::particles::ParticleSystems;
use super::passes::shadow::ShadowPass;
use super::passes::skybox::SkyboxPass;
use super::passes::wireframe::WireframePass;
use super::passes::{Build, DrawTarget, Geometry};
use super::patch_levels::{self, LevelRule};
use super::plan::{FramePlan, PassKind, PipelineKey};
use super::raster_graph::{self, Node, RasterGraph};
use super::stats::RenderStats;
use super::Target;
use crate::error::{Error, Result};
use crate::gpu::{Buffer, BufferDesc, BufferMemory, Commands, Context};
use crate::output::Pixels;
use crate::scene::{ParticleBlend, Scene};
use glam::Mat4;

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

/// What a frame's CPU work (`frame::prepare`) is derived from, beyond what the renderer was
/// made for: when none of it changed, the last frame's data is reused as it is, and neither
/// the frame slots' host copies nor the bound buffers are written again.
#[derive(Debug, Clone, PartialEq)]
struct FrameInputs {
    camera: crate::scene::Camera,
    lights: Vec<crate::scene::Light>,
    transforms: Vec<glam::DMat4>,
    billboards: Vec<glam::DVec3>,
    tessellation: crate::scene::TessellationDesc,
    portal_culling: bool,
}

impl FrameInputs {
    fn of(scene: &Scene) -> FrameInputs {
        FrameInputs {
            camera: scene.camera.clone(),
            lights: scene.lights.clone(),
            transforms: scene.objects.iter().flat_map(|o| o.transforms.iter().copied()).collect(),
            billboards: scene.billboards.iter().flat_map(|b| b.positions.iter().copied()).collect(),
            tessellation: scene.tessellation.clone(),
            portal_culling: scene.render.portal_culling,
        }
    }

    /// Takes `scene`'s inputs, reusing this copy's memory (the camera moves every frame of
    /// an orbit: no new allocation each time).
    fn refresh(&mut self, scene: &Scene) {
        self.camera = scene.camera.clone();
        self.lights.clone_from(&scene.lights);
        self.transforms.clear();
        self.transforms.extend(scene.objects.iter().flat_map(|o| o.transforms.iter().copied()));
        self.billboards.clear();
        self.billboards.extend(scene.billboards.iter().flat_map(|b| b.positions.iter().copied()));
        self.tessellation.clone_from(&scene.tessellation);
        self.portal_culling = scene.render.portal_culling;
    }

    /// Whether `scene` gives these inputs (compared in place, without copying it).
    fn same_as(&self, scene: &Scene) -> bool {
        self.camera == scene.camera
            && self.tessellation == scene.tessellation
            && self.portal_culling == scene.render.portal_culling
            && self.lights == scene.lights
            && self.transforms.iter().eq(scene.objects.iter().flat_map(|o| o.transforms.iter()))
            && self.billboards.iter().eq(scene.billboards.iter().flat_map(|b| b.positions.iter()))
    }
}

/// Field order is drop order: the command buffer and the passes (pipelines, sets) first,
/// then what they bind (the uploaded scene, the target), the context last.
pub(crate) struct Rasterizer {
    /// Frames in flight: one slot unless `set_frames_in_flight` asked for more. Slot 0's
    /// command buffer also carries the uploads and the particle readbacks.
    slots: Vec<FrameSlot>,
    forward: ForwardPass,
    shadows: Option<ShadowPass>,
    skybox: Option<SkyboxPass>,
    /// Only in scenes with billboards.
    billboards: Option<Billboards>,
    /// Only in scenes with emitters.
    particles: Option<ParticleSystems>,
    lines: Option<LinePass>,
    /// Only with `RenderOptions::wireframe`.
    wireframe: Option<WireframePass>,
    /// The frame as passes and the resources they use: the order and every barrier.
    graph: RasterGraph,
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
        let target = Target::new(ctx, plan.target).map_err(|e| match e {
            Error::Alloc { .. } | Error::TooLarge { .. } => Error::Scene {
                file: scene.source.clone(),
                key: "output".into(),
                problem: format!("the render target does not fit in memory: {e}"),
            },
            e => e,
        })?;
        stats.resources.extend(target.resources());
        let mut commands = Commands::new(ctx.device(), "scene frame")?;
        let reverse_z = scene.camera.reverse_z();
        let target_formats =
            DrawTarget { color: plan.target.format.vk(), depth: plan.depth_format(), samples: plan.target.samples, reverse_z };
        let mut build = Build { ctx, scene, plan: &plan, tessellate, target: target_formats, commands: &mut commands, stats: &mut stats };
        let gpu = GpuScene::upload(&mut build)?;
        build.stats.upload = t_upload.elapsed();

        let t_pipelines = Instant::now();
        let forward = ForwardPass::new(&mut build, &gpu.textures)?;
        let shadows = ShadowPass::new(&mut build)?;
        let skybox = if plan.has(PassKind::Skybox) { Some(SkyboxPass::new(&mut build)?) } else { None };
        let billboards = Billboards::new(&mut build, &gpu.frame)?;
        let particles = ParticleSystems::new(&mut build, &gpu.frame)?;
        let lines = LinePass::new(&mut build)?;
        let wireframe = options.wireframe.map(|w| WireframePass::new(&mut build, &w)).transpose()?;
        stats.pipeline_creation = t_pipelines.elapsed();
        stats.passes = plan.passes.iter().map(|p| p.name()).collect();

        // Bind what each pass reads.
        let shadow_res = shadows.as_ref().map(|s| (&s.map, &s.sampler, &s.matrices));
        forward.write_sets(|b| gpu.resource(b, shadow_res))?;
        if let Some(s) = &shadows {
            s.write_sets(&gpu.instances, &gpu.frame)?;
        }
        if let Some(l) = &lines {
            l.write_sets(&gpu.frame)?;
        }
        if let Some(w) = &wireframe {
            w.write_sets(&gpu.frame, gpu.geometry.vertices.as_ref(), gpu.geometry.indices.as_ref())?;
        }
        if let Some(sky) = &skybox {
            let (cube, sampler) = gpu.environment.as_ref().ok_or_else(|| Error::invalid("skybox", "the scene has no environment map"))?;
            sky.write_sets(&gpu.frame, cube, sampler)?;
        }

        let pipeline_of: Vec<usize> = scene
            .objects
            .iter()
            .map(|o| plan.pipelines.iter().position(|k| *k == PipelineKey::of_object(scene, o, tessellate)).unwrap_or(0))
            .collect();
        let slots = vec![FrameSlot::new(ctx, commands, &gpu, shadows.as_ref(), billboards.as_ref(), 0)?];
        let graph = raster_graph::build(raster_graph::Parts {
            plan: &plan,
            target: &target,
            slots: &slots,
            shadows: shadows.as_ref(),
            particles: particles.as_ref(),
            lines: lines.as_ref(),
        })?;
        stats.graph = graph.graph.describe();
        Ok(Rasterizer {
            graph,
            slots,
            forward,
            shadows,
            skybox,
            billboards,
            particles,
            lines,
            wireframe,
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

    /// How long a frame may take on the GPU before `render` reports a timeout (default
    /// 300 s). After a timeout the renderer refuses work until `wait_idle` returns.
    pub fn set_frame_timeout(&mut self, timeout: std::time::Duration) {
        self.slots.iter_mut().for_each(|s| s.commands.set_timeout(timeout));
    }

    /// Waits, without a time limit, for a frame that timed out; then the renderer works again.
    pub fn wait_idle(&mut self) -> Result<()> {
        self.slots.iter_mut().try_for_each(|s| s.commands.wait_idle())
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

    fn check_same_scene(&self, scene: &Scene) -> Result<()> {
        let sizes_changed = match &self.billboards {
            Some(b) => !b.matches(scene),
            None => !scene.billboards.is_empty(),
        };
        let particles_changed = match &self.particles {
            Some(p) => !p.matches(scene),
            None => !scene.particles.is_empty(),
        };
        let problem = if let Some(p) = self.made.difference(scene) {
            Some(p)
        } else if scene.meshes.len() != self.gpu.geometry.scene_meshes || sizes_changed {
            Some("its meshes or objects differ from the scene this renderer was made for")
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

    /// `render` into `out`, reusing its memory where it already has the output's size and
    /// kind (8-bit or float), as it does from the second frame on: no allocation per frame.
    pub fn render_into(&mut self, scene: &Scene, out: &mut Pixels) -> Result<()> {
        self.submit_frame(scene, 0)?;
        self.finish_frame(0, out)
    }

    /// Frames that may be in flight at once (at least 1): `render_sequence` prepares and
    /// submits a frame while earlier ones are still on the GPU. Each slot adds a command
    /// buffer, host copies of the per-frame data and a readback buffer.
    pub fn set_frames_in_flight(&mut self, frames: usize) -> Result<()> {
        self.finish_all()?;
        let frames = frames.max(1);
        self.target.set_slots(&self.ctx, frames)?;
        while self.slots.len() < frames {
            let i = self.slots.len();
            let mut commands = Commands::new(self.ctx.device(), &format!("scene frame {i}"))?;
            if let Some(t) = self.slots.first().map(|s| s.commands.timeout()) {
                commands.set_timeout(t);
            }
            self.slots.push(FrameSlot::new(&self.ctx, commands, &self.gpu, self.shadows.as_ref(), self.billboards.as_ref(), i)?);
        }
        // The graph again, over every slot's versions, from the states the frames so far left.
        let mut graph = raster_graph::build(raster_graph::Parts {
            plan: &self.plan,
            target: &self.target,
            slots: &self.slots,
            shadows: self.shadows.as_ref(),
            particles: self.particles.as_ref(),
            lines: self.lines.as_ref(),
        })?;
        graph.graph.inherit(&self.graph.graph);
        self.graph = graph;
        Ok(())
    }

    pub fn frames_in_flight(&self) -> usize {
        self.slots.len()
    }

    /// Whether frame slot `slot` holds a submitted frame not yet finished.
    pub(crate) fn slot_pending(&self, slot: usize) -> bool {
        self.slots.get(slot).is_some_and(|s| s.commands.pending())
    }

    /// Waits for every frame in flight (their pixels are dropped).
    pub(crate) fn finish_all(&mut self) -> Result<()> {
        self.slots.iter_mut().try_for_each(|s| s.commands.finish())
    }

    /// Prepares `scene`'s next frame into slot `slot` and submits it without waiting.
    pub(crate) fn submit_frame(&mut self, scene: &Scene, slot: usize) -> Result<()> {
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

    /// How patch.tesc cuts patches this frame: the scene's settings within the device's limit.
    fn level_rule(&self, scene: &Scene) -> LevelRule {
        let t = &scene.tessellation;
        LevelRule {
            target_px: t.target_px.map(|x| x as f32),
            max_level: t.max_level.min(self.ctx.info().max_tessellation_level).max(1) as f32,
            viewport: glam::Vec2::new(scene.output.width as f32, scene.output.height as f32),
            cull: t.cull,
        }
    }

    /// The most triangles one of `object`'s patches may become this frame (draws are split
    /// so that none makes too many).
    fn patch_triangles(&self, scene: &Scene, object: usize) -> u32 {
        let rule = self.level_rule(scene);
        let net = scene.meshes[scene.objects[object].mesh].patches.as_ref();
        let n = if rule.target_px.is_some() { rule.max_level as u64 } else { net.map_or(1, |n| n.level as u64).min(rule.max_level as u64) };
        (2 * n * n + 4 * n) as u32
    }

    /// Adds a patch draw's patches drawn, culled and triangles made to `counts`.
    fn count_patches(&self, scene: &Scene, counts: &mut [u64; 3], frame: &Option<FrameData>, instances: &[InstanceData], d: &Draw) {
        let (Some(f), Some(net)) = (frame, scene.meshes[scene.objects[d.object].mesh].patches.as_ref()) else { return };
        let view_proj = Mat4::from_cols_array(&f.view_proj);
        let rule = self.level_rule(scene);
        for inst in &instances[d.first_instance as usize..(d.first_instance + d.instance_count) as usize] {
            let r = inst.rows;
            let model = Mat4::from_cols_array_2d(&[r[0], r[1], r[2], [0.0, 0.0, 0.0, 1.0]]).transpose();
            let (drawn, culled, tris) = patch_levels::count(&net.points, view_proj * model, net.level, &rule);
            counts[0] += drawn;
            counts[1] += culled;
            counts[2] += tris;
        }
    }

    /// This frame's CPU work: `frame::prepare`, then the meshes each draw really uses.
    fn prepare(&self, scene: &Scene) -> frame::Prepared {
        let mut p = frame::prepare(scene, &self.plan, &self.pipeline_of);
        if let Some(f) = &mut p.frame {
            f.tessellation[1] = self.level_rule(scene).max_level;
        }
        let geometry = &self.gpu.geometry;
        for d in p.opaque.iter_mut().chain(&mut p.transparent) {
            d.mesh = geometry.draw_mesh[d.object];
            if self.tessellate && self.plan.pipelines[d.pipeline].patches {
                self.count_patches(scene, &mut p.patches, &p.frame, &p.instances, d);
                d.patch_triangles = self.patch_triangles(scene, d.object);
            } else if self.tessellate && self.plan.pipelines[d.pipeline].displaced {
                let n = scene.materials[d.material].desc.tessellation.min(self.ctx.info().max_tessellation_level) as u64;
                // A triangle patch at level n becomes about 1.5 n^2 triangles (13 at n = 3).
                d.patch_triangles = (3 * n * n / 2 + 3 * n) as u32;
            }
        }
        for d in &mut p.shadow_casters {
            d.mesh = geometry.shadow_mesh[d.object];
            // Tessellated patches cast as the camera's pass cuts them (from their control points).
            if self.tessellate && self.plan.pipelines[self.pipeline_of[d.object]].patches {
                d.mesh = geometry.draw_mesh[d.object];
                d.patch_triangles = self.patch_triangles(scene, d.object);
            }
        }
        p
    }

    /// Records the frame (`copy`: the slot's host copies into the bound buffers first) by
    /// walking the plan's passes, and submits it.
    fn record_and_submit(&mut self, scene: &Scene, slot: usize, p: &frame::Prepared, copy: bool) -> Result<()> {
        let t = Instant::now();
        let bg = &scene.output.background;
        let clear = [bg[0], bg[1], bg[2], bg.get(3).copied().unwrap_or(1.0)];
        let depth_clear = if self.reverse_z { 0.0 } else { 1.0 };
        if let Some(ps) = &mut self.particles {
            ps.set_view(scene.camera.eye, scene.camera.ortho_axis());
        }
        let geo = Geometry { instances: Some(&self.gpu.instances), ..self.gpu.geometry.view() };
        if let Some(l) = &mut self.lines {
            self.stats.line_segments = l.prepare(scene, slot)?;
            if let (Some(h), Some(raw)) = (self.graph.line_vertices, l.vertex_buffer(slot)) {
                self.graph.graph.set_buffer_version(h, slot, raw);
            }
        }
        let lines = self.lines.as_ref();
        let wireframe = self.wireframe.as_ref();
        // Displaced surfaces are outlined by nothing: their triangles are made on the GPU.
        let outlined: Vec<Draw> = if wireframe.is_some() {
            p.opaque.iter().filter(|d| !(self.tessellate && self.plan.pipelines[d.pipeline].displaced)).copied().collect()
        } else {
            Vec::new()
        };
        let (target, forward, shadows, skybox) = (&self.target, &self.forward, &self.shadows, &self.skybox);
        let billboards = self.billboards.as_ref();
        let particles = &mut self.particles;
        let graph = &mut self.graph.graph;
        let missing = |pass: PassKind| Error::invalid(format!("pass {}", pass.name()), "the plan names it but it was not built");
        let (commands, copies) = self.slots[slot].parts();
        let steps = commands.submit(|dev, cmd| {
            let mut steps = 0;
            graph.record(dev, cmd, slot, |step, dev, cmd| {
                let pass = match raster_graph::record_shared(step, target, dev, cmd, (clear, depth_clear), slot) {
                    None => return Ok(()),
                    Some(Node::Copies) => {
                        if copy {
                            copies.record(dev, cmd);
                        }
                        return Ok(());
                    }
                    Some(Node::Pass(pass)) => pass,
                    Some(node) => return Err(Error::invalid(format!("frame graph node {node:?}"), "is not the rasterizer's")),
                };
                match pass {
                    PassKind::ParticleSimulation => steps = particles.as_mut().ok_or_else(|| missing(pass))?.record_simulation(dev, cmd),
                    PassKind::ParticleSort => particles.as_ref().ok_or_else(|| missing(pass))?.record_sort(dev, cmd),
                    PassKind::ShadowMap(layer) => {
                        let s = shadows.as_ref().ok_or_else(|| missing(pass))?;
                        let m = p.shadow_matrices.get(layer).ok_or_else(|| missing(pass))?;
                        s.record_layer(dev, cmd, &geo, layer, m, &p.shadow_casters);
                    }
                    PassKind::Opaque => forward.record(dev, cmd, &geo, &p.opaque),
                    PassKind::Lines => lines.ok_or_else(|| missing(pass))?.record(dev, cmd, slot),
                    PassKind::Wireframe => wireframe.ok_or_else(|| missing(pass))?.record(dev, cmd, &geo, &outlined),
                    PassKind::BillboardsAlphaTested => billboards.ok_or_else(|| missing(pass))?.record(dev, cmd, false),
                    PassKind::Skybox => skybox.as_ref().ok_or_else(|| missing(pass))?.record(dev, cmd),
                    PassKind::Transparent => forward.record(dev, cmd, &geo, &p.transparent),
                    PassKind::BillboardsBlended => billboards.ok_or_else(|| missing(pass))?.record(dev, cmd, true),
                    PassKind::ParticlesAlpha => {
                        particles.as_ref().ok_or_else(|| missing(pass))?.record_draws(dev, cmd, ParticleBlend::Alpha)
                    }
                    PassKind::ParticlesAdditive => {
                        particles.as_ref().ok_or_else(|| missing(pass))?.record_draws(dev, cmd, ParticleBlend::Additive)
                    }
                    PassKind::RayTrace(..) | PassKind::RadiositySolve | PassKind::RadiosityDisplay => return Err(missing(pass)),
                    // The resolve is the end of the rendering scope; the rest are the graph's
                    // own nodes, and encoding runs after the fence.
                    PassKind::Resolve(_) | PassKind::Downsample(_) | PassKind::Readback | PassKind::Encode(_) => {}
                }
                Ok(())
            })?;
            Ok(steps)
        })?;
        self.stats.barriers_per_frame = self.graph.graph.barriers_last();
        self.stats.simulation_steps = steps;
        self.stats.render = t.elapsed();
        self.stats.instances_drawn = p.instances_drawn;
        self.stats.shadow_texels_per_unit = p.shadow_texels_per_unit.clone();
        self.stats.instances_culled = p.instances_culled;
        self.stats.portals = p.portals.clone();
        let ranges = &self.gpu.geometry.ranges;
        self.stats.triangles_drawn = p
            .opaque
            .iter()
            .chain(&p.transparent)
            .filter(|d| ranges[d.mesh].patch_size != 16)
            .map(|d| ranges[d.mesh].index_count as u64 / 3 * d.instance_count as u64)
            .sum::<u64>()
            + p.patches[2];
        self.stats.bezier_patches = p.patches;
        self.stats.patches_tessellated = p
            .opaque
            .iter()
            .chain(&p.transparent)
            .filter(|d| d.patch_triangles > 0 && ranges[d.mesh].patch_size == 3)
            .map(|d| self.gpu.geometry.ranges[d.mesh].index_count as u64 / 3 * d.instance_count as u64)
            .sum();
        Ok(())
    }

    /// Waits for the frame in slot `slot` and reads its pixels into `out` (reusing its
    /// memory where it has the output's size and kind).
    pub(crate) fn finish_frame(&mut self, slot: usize, out: &mut Pixels) -> Result<()> {
        let t = Instant::now();
        let Some(s) = self.slots.get_mut(slot) else {
            return Err(Error::invalid(format!("frame slot {slot}"), "no such slot"));
        };
        s.commands.finish()?;
        self.stats.render += t.elapsed();
        let t = Instant::now();
        let (w, h) = (self.plan.target.width, self.plan.target.height);
        let src = super::post::Source::Readback(self.target.readback(slot));
        super::post::deliver(self.plan.post, (w, h), src, &mut self.encode_scratch, out)?;
        self.stats.readback = t.elapsed();
        Ok(())
    }

    /// Moves every particle system `frames` fixed steps on; the next render shows the result.
    pub fn advance(&mut self, frames: u64) {
        if let Some(p) = &mut self.particles {
            p.wanted += frames;
        }
    }

    /// The simulation step the next frame shows (0 without particles).
    pub fn frame_number(&self) -> u64 {
        self.particles.as_ref().map_or(0, |p| p.wanted)
    }

    /// Emitter `index`'s particles at the step the next frame shows (running the steps
    /// still due), read back from the GPU: for tests and tools.
    pub fn read_particles(&mut self, index: usize) -> Result<Vec<crate::scene::particles::Particle>> {
        Ok(bytemuck::pod_collect_to_vec(&self.read_particle_buffer(index, false)?))
    }

    /// The draw order of alpha emitter `index` as the last frame's eye sorted it: particle
    /// indices, far to near, dead ones last, then padding past the capacity.
    pub fn read_particle_order(&mut self, index: usize) -> Result<Vec<u32>> {
        let pairs: Vec<[u32; 2]> = bytemuck::pod_collect_to_vec(&self.read_particle_buffer(index, true)?);
        Ok(pairs.iter().map(|p| p[1]).collect())
    }

    fn read_particle_buffer(&mut self, index: usize, order: bool) -> Result<Vec<u8>> {
        let Some(systems) = &mut self.particles else { return Err(Error::invalid("particles", "the scene has no particle emitters")) };
        let what = if order { "an alpha emitter's sort order" } else { "an emitter" };
        let size = systems
            .buffer(index, order)
            .map(|b| b.desc.size)
            .ok_or_else(|| Error::invalid(format!("particles[{index}]"), format!("is not {what}")))?;
        let desc = BufferDesc { size, usage: vk::BufferUsageFlags::TRANSFER_DST, memory: BufferMemory::Readback };
        let readback = Buffer::new(self.ctx.device(), desc, "particle readback")?;
        // The readback buffer is dropped on return: a timed-out copy is waited out first.
        self.slots.iter_mut().try_for_each(|s| s.commands.finish())?;
        self.slots[0].commands.run_settled(|dev, cmd| {
            // Outside the frame graph (a readback for tools), so its own barriers: after
            // everything before, between the simulation and the sort, and before everything
            // after (the graph's states stay true for the next frame).
            use crate::gpu::barrier;
            use vk::{AccessFlags2 as A, PipelineStageFlags2 as S};
            let all = (S::ALL_COMMANDS, A::MEMORY_READ | A::MEMORY_WRITE);
            let shader_rw = (S::COMPUTE_SHADER, A::SHADER_STORAGE_READ | A::SHADER_STORAGE_WRITE);
            barrier::record_memory(dev, cmd, &[barrier::memory(all, shader_rw)]);
            systems.record_simulation(dev, cmd);
            barrier::record_memory(dev, cmd, &[barrier::memory(shader_rw, shader_rw)]);
            systems.record_sort(dev, cmd);
            barrier::record_memory(dev, cmd, &[barrier::memory(shader_rw, all)]);
            if let Some(from) = systems.buffer(index, order) {
                ParticleSystems::record_copy(dev, cmd, from, &readback);
            }
            Ok(())
        })?;
        let bytes = readback.mapped().ok_or_else(|| Error::invalid("particle readback", "the buffer is not host-visible"))?;
        Ok(bytes.to_vec())
    }
}
