//! Renders a `Scene`: uploads it once, builds only the pipelines and passes its plan
//! names, and renders it as often as asked (camera and lights may change in between).

use std::time::Instant;

use ash::vk;

use super::billboards::Billboards;
use super::frame::{self, Prepared};
use super::geometry::SceneGeometry;
use super::gpu_types::{with_tangents, FrameData, InstanceData, LightData, MeshVertex};
use super::materials::{self, MaterialMaps};
use super::particles::ParticleSystems;
use super::passes::{self, DrawTarget, ShadowPass};
use super::plan::{self, FramePlan, PipelineKey, Post};
use super::stats::RenderStats;
use super::Target;
use crate::error::{Error, Result};
use crate::gpu::descriptor::{DescriptorSets, Resource};
use crate::gpu::sampler::Wrap;
use crate::gpu::shader::Binding;
use crate::gpu::{
    upload, Blend, Buffer, BufferDesc, BufferMemory, Commands, Context, CullMode, DepthTest, GraphicsDesc, Image, ImageDesc, Pipeline,
    Sampler, SamplerDesc, Tessellation,
};
use crate::output::{self, Pixels};
use crate::scene::Scene;

struct Forward {
    pipeline: Pipeline,
    sets: DescriptorSets,
}

/// The environment cube map and, when the scene has a skybox, its pipeline.
struct Environment {
    cube: Image,
    sampler: Sampler,
    skybox: Option<(Pipeline, DescriptorSets)>,
}

struct Shadows {
    pipeline: Pipeline,
    sets: DescriptorSets,
    map: Image,
    _sampler: Sampler,
    matrices: Buffer,
    was_read: bool,
}

/// How displacement maps are applied.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum DisplacementPath {
    /// Tessellation shaders where the device has them, else CPU subdivision.
    #[default]
    Auto,
    /// Always subdivide and displace on the CPU at load.
    Cpu,
}

/// Choices a renderer makes once, when it is made.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct RenderOptions {
    pub displacement: DisplacementPath,
}

/// Field order is drop order: GPU objects first, the context last.
pub struct SceneRenderer {
    commands: Commands,
    material_maps: Vec<Option<MaterialMaps>>,
    forward: Vec<Forward>,
    shadows: Option<Shadows>,
    environment: Option<Environment>,
    /// Only in scenes with billboards.
    billboards: Option<Billboards>,
    /// Only in scenes with emitters.
    particles: Option<ParticleSystems>,
    /// Referenced by the material sets above; `None` for textures no drawn material uses.
    _textures: Vec<Option<Image>>,
    target: Target,
    geometry: SceneGeometry,
    /// Displacement runs in tessellation shaders (else displaced meshes were made on the CPU).
    tessellate: bool,
    frame_buffer: Buffer,
    instances: Buffer,
    materials: Buffer,
    lights: Option<Buffer>,
    instance_capacity: usize,
    pipeline_of: Vec<usize>,
    /// What the renderer was made for, to refuse a scene that changed: each object's (mesh,
    /// material) and each material's settings.
    object_parts: Vec<(usize, usize)>,
    material_descs: Vec<crate::scene::MaterialDesc>,
    reverse_z: bool,
    plan: FramePlan,
    stats: RenderStats,
    /// Float pixels on their way to 8 bits, for outputs tone mapped on the CPU.
    encode_scratch: Option<image::Rgba32FImage>,
    ctx: Context,
}

fn upload_buffer(desc: BufferDesc, ctx: &Context, name: &str, stats: &mut RenderStats) -> Result<Buffer> {
    let buffer = Buffer::new(ctx.device(), desc, name)?;
    stats.resources.push((name.into(), buffer.memory_size()));
    Ok(buffer)
}

fn host_buffer(ctx: &Context, size: u64, usage: vk::BufferUsageFlags, name: &str, stats: &mut RenderStats) -> Result<Buffer> {
    upload_buffer(BufferDesc { size: size.max(16), usage, memory: BufferMemory::Upload }, ctx, name, stats)
}

impl SceneRenderer {
    pub fn new(ctx: &Context, scene: &Scene) -> Result<SceneRenderer> {
        Self::with_options(ctx, scene, &RenderOptions::default())
    }

    pub fn with_options(ctx: &Context, scene: &Scene, options: &RenderOptions) -> Result<SceneRenderer> {
        let plan = FramePlan::new(scene);
        let tessellate = options.displacement == DisplacementPath::Auto && ctx.info().tessellation;
        let mut stats = RenderStats { load: scene.load_time, ..Default::default() };
        let dev = ctx.device();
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
        let mut commands = Commands::new(dev, "scene frame")?;

        let geometry = SceneGeometry::upload(ctx, scene, &plan, tessellate, &mut commands, &mut stats)?;
        if geometry.vertices.is_none() && scene.billboards.is_empty() && scene.particles.is_empty() {
            return Err(Error::Scene {
                file: scene.source.clone(),
                key: "objects".into(),
                problem: "the scene has no objects, billboards or particles to draw".into(),
            });
        }
        let used = materials::used(scene);
        let textures = materials::upload_textures(ctx, scene, &used, tessellate, &mut commands, &mut stats)?;
        let env_parts = match &scene.environment {
            Some(c) => {
                let faces: Vec<&[u8]> = c.faces.iter().map(|f| bytemuck::cast_slice::<f32, u8>(f.as_raw())).collect();
                let faces: [&[u8]; 6] = [faces[0], faces[1], faces[2], faces[3], faces[4], faces[5]];
                let cube = upload::cube(dev, &mut commands, c.size, crate::gpu::ColorFormat::Rgba32F, &faces, "environment")?;
                stats.resources.push((format!("environment cube {0}x{0} x6 RGBA32F", c.size), cube.memory_size()));
                let sampler = Sampler::new(dev, SamplerDesc { wrap: Wrap::ClampToEdge, ..Default::default() }, "environment sampler")?;
                Some((cube, sampler))
            }
            None => None,
        };
        let mut material_bytes = frame::material_data(scene);
        if material_bytes.is_empty() {
            // A scene of billboards only: one unused record, since buffers cannot be empty.
            material_bytes.push(bytemuck::Zeroable::zeroed());
        }
        let materials =
            upload::buffer(dev, &mut commands, vk::BufferUsageFlags::STORAGE_BUFFER, bytemuck::cast_slice(&material_bytes), "materials")?;
        stats.resources.push(("materials".into(), materials.memory_size()));

        let storage = vk::BufferUsageFlags::STORAGE_BUFFER;
        let frame_buffer =
            host_buffer(ctx, std::mem::size_of::<FrameData>() as u64, vk::BufferUsageFlags::UNIFORM_BUFFER, "frame uniforms", &mut stats)?;
        let instance_capacity = scene.instance_count() * if plan.shadows() { 2 } else { 1 };
        let instances =
            host_buffer(ctx, (instance_capacity * std::mem::size_of::<InstanceData>()) as u64, storage, "instances", &mut stats)?;
        let light_count = plan.light_groups.total() as usize;
        let lights = if plan.needs_lights {
            Some(host_buffer(ctx, (light_count.max(1) * std::mem::size_of::<LightData>()) as u64, storage, "lights", &mut stats)?)
        } else {
            None
        };
        let shadow_parts = if plan.shadows() {
            let n = plan.shadow_lights.len() as u32;
            let res = plan.shadow_resolution;
            let usage = vk::ImageUsageFlags::DEPTH_STENCIL_ATTACHMENT | vk::ImageUsageFlags::SAMPLED;
            let map = Image::new(dev, ImageDesc::depth(res, res).usage(usage).array(n), "shadow maps")?;
            stats.resources.push((format!("shadow maps {res}x{res} x{n} D32"), map.memory_size()));
            let sampler = Sampler::new(
                dev,
                SamplerDesc {
                    wrap: crate::gpu::sampler::Wrap::ClampToEdge,
                    compare: Some(vk::CompareOp::GREATER_OR_EQUAL),
                    ..Default::default()
                },
                "shadow sampler",
            )?;
            let matrices = host_buffer(ctx, 64 * n as u64, storage, "shadow matrices", &mut stats)?;
            Some((map, sampler, matrices))
        } else {
            None
        };
        stats.upload = t_upload.elapsed();

        let t_pipelines = Instant::now();
        let reverse_z = scene.camera.reverse_z();
        let depth = |write| if reverse_z { DepthTest::ReverseZ { write } } else { DepthTest::Conventional { write } };
        let shadows_on = plan.shadows();
        let mut forward = Vec::new();
        for key in &plan.pipelines {
            let tess = tessellate && key.displaced;
            let stages = key.stages(shadows_on, tessellate);
            let bindings = key.bindings(shadows_on, tessellate);
            let name = key.name();
            let layout = if key.tangents() { with_tangents(MeshVertex::layout()) } else { MeshVertex::layout() };
            let max_level = ctx.info().max_tessellation_level.min(crate::scene::displace::MAX_LEVEL);
            let mut specialization = vec![(0, key.model.id())];
            if tess {
                specialization.push((1, max_level));
            }
            specialization.extend(plan.light_groups.specialization());
            let pipeline = Pipeline::graphics(
                dev,
                &GraphicsDesc {
                    name: &name,
                    vertex: &stages.vertex,
                    fragment: Some(&stages.fragment),
                    vertex_layout: layout,
                    color_format: Some(plan.target.format.vk()),
                    depth_format: Some(plan.depth_format()),
                    samples: plan.target.samples,
                    cull: if key.double_sided { CullMode::None } else { CullMode::Back },
                    depth: depth(!key.blend),
                    blend: if key.blend { Blend::Alpha } else { Blend::Off },
                    bindings: &bindings,
                    push_constant_size: 0,
                    specialization: &specialization,
                    depth_bias: None,
                    tessellation: stages.tessellation.as_ref().map(|(c, e)| Tessellation { control: c, evaluation: e, control_points: 3 }),
                    strip: false,
                },
            )?;
            let how = if key.displaced && !tess { ", displaced on the CPU" } else { "" };
            stats.pipelines.push(format!("{name} ({}{how})", stages.names()));
            forward.push(Forward { sets: pipeline.set0(&name)?, pipeline });
        }
        let shadows = match shadow_parts {
            Some((map, sampler, matrices)) => {
                let pipeline = Pipeline::graphics(
                    dev,
                    &GraphicsDesc {
                        name: "shadow depth",
                        vertex: "shadow.vert",
                        fragment: None,
                        vertex_layout: MeshVertex::position_layout(),
                        color_format: None,
                        depth_format: Some(plan.depth_format()),
                        samples: 1,
                        // Both faces: open and double-sided meshes cast shadows too.
                        cull: CullMode::None,
                        depth: DepthTest::ReverseZ { write: true },
                        blend: Blend::Off,
                        bindings: &[plan::INSTANCES],
                        push_constant_size: 64,
                        specialization: &[],
                        // Reverse-Z: a negative bias pushes stored depth away from the light,
                        // more on slopes, so lit surfaces do not shadow themselves.
                        depth_bias: Some((-2.0, -2.5)),
                        tessellation: None,
                        strip: false,
                    },
                )?;
                stats.pipelines.push("shadow depth (shadow.vert)".into());
                let sets = pipeline.set0("shadow depth")?;
                Some(Shadows { pipeline, sets, map, _sampler: sampler, matrices, was_read: false })
            }
            None => None,
        };
        let environment = match env_parts {
            Some((cube, sampler)) => {
                let skybox = if scene.skybox {
                    let pipeline = Pipeline::graphics(
                        dev,
                        &GraphicsDesc {
                            name: "skybox",
                            vertex: "skybox.vert",
                            fragment: Some("skybox.frag"),
                            vertex_layout: Default::default(),
                            color_format: Some(plan.target.format.vk()),
                            depth_format: Some(plan.depth_format()),
                            samples: plan.target.samples,
                            cull: CullMode::None,
                            depth: DepthTest::Far { reverse: reverse_z },
                            blend: Blend::Off,
                            bindings: &[plan::FRAME, plan::ENVIRONMENT],
                            push_constant_size: 0,
                            specialization: &[(0, reverse_z as u32)],
                            depth_bias: None,
                            tessellation: None,
                            strip: false,
                        },
                    )?;
                    stats.pipelines.push("skybox (skybox.vert + skybox.frag)".into());
                    let sets = pipeline.set0("skybox")?;
                    Some((pipeline, sets))
                } else {
                    None
                };
                Some(Environment { cube, sampler, skybox })
            }
            None => None,
        };
        let draw_target =
            DrawTarget { color: plan.target.format.vk(), depth: plan.depth_format(), samples: plan.target.samples, reverse_z };
        let billboards = Billboards::new(ctx, scene, &mut commands, &frame_buffer, &draw_target, &mut stats)?;
        let particles = ParticleSystems::new(ctx, scene, &mut commands, &frame_buffer, &draw_target, &mut stats)?;
        stats.pipeline_creation = t_pipelines.elapsed();

        let pipeline_of: Vec<usize> = scene
            .objects
            .iter()
            .map(|o| plan.pipelines.iter().position(|k| *k == PipelineKey::of(&scene.materials[o.material])).unwrap_or(0))
            .collect();

        let layouts: Vec<_> = forward.iter().map(|f| &f.pipeline).collect();
        let material_maps = materials::material_maps(ctx, scene, &plan, &layouts, &used, &textures, tessellate)?;

        // The particle systems pushed their compute passes, which run first.
        for (i, _) in plan.shadow_lights.iter().enumerate() {
            stats.passes.push(format!("shadow map {i}"));
        }
        stats.passes.push("opaque".into());
        if billboards.as_ref().is_some_and(|b| b.has(false)) {
            stats.passes.push("billboards (alpha-tested)".into());
        }
        if environment.as_ref().is_some_and(|e| e.skybox.is_some()) {
            stats.passes.push("skybox".into());
        }
        if plan.has_transparent {
            stats.passes.push("transparent (sorted back to front)".into());
        }
        if billboards.as_ref().is_some_and(|b| b.has(true)) {
            stats.passes.push("billboards (blended, sorted back to front)".into());
        }
        if scene.particles.iter().any(|e| e.blend == crate::scene::ParticleBlend::Alpha) {
            stats.passes.push("particles (alpha, sorted back to front)".into());
        }
        if scene.particles.iter().any(|e| e.blend == crate::scene::ParticleBlend::Additive) {
            stats.passes.push("particles (additive)".into());
        }
        if plan.target.samples > 1 {
            stats.passes.push(format!("MSAA {}x resolve", plan.target.samples));
        }
        if plan.target.supersampling > 1 {
            stats.passes.push(format!("supersampling {}x downsample (blits)", plan.target.supersampling));
        }
        stats.passes.push("readback".into());
        if let Post::Encode { tonemap, .. } = plan.post {
            stats.passes.push(format!("tone map ({tonemap:?}) and encode on the CPU"));
        }

        let mut r = SceneRenderer {
            commands,
            material_maps,
            forward,
            shadows,
            environment,
            billboards,
            particles,
            _textures: textures,
            target,
            geometry,
            tessellate,
            frame_buffer,
            instances,
            materials,
            lights,
            instance_capacity,
            pipeline_of,
            object_parts: scene.objects.iter().map(|o| (o.mesh, o.material)).collect(),
            material_descs: scene.materials.iter().map(|m| m.desc.clone()).collect(),
            reverse_z,
            plan,
            stats,
            encode_scratch: None,
            ctx: ctx.clone(),
        };
        r.write_sets()?;
        Ok(r)
    }

    /// Points every pipeline's bindings at the scene's buffers; each layout has only what
    /// its shaders use.
    fn write_sets(&mut self) -> Result<()> {
        let shadow_res = self.shadows.as_ref().map(|s| (&s.map, &s._sampler, &s.matrices));
        let env = self.environment.as_ref().map(|e| (&e.cube, &e.sampler));
        let resource = |b: &Binding| -> Option<Resource<'_>> {
            match *b {
                x if x == plan::FRAME => Some(Resource::Uniform(&self.frame_buffer)),
                x if x == plan::INSTANCES => Some(Resource::Storage(&self.instances)),
                x if x == plan::MATERIALS => Some(Resource::Storage(&self.materials)),
                x if x == plan::LIGHTS => self.lights.as_ref().map(Resource::Storage),
                x if x == plan::SHADOW_MAPS => shadow_res.map(|(m, s, _)| Resource::Texture(m, s)),
                x if x == plan::SHADOW_MATRICES => shadow_res.map(|(_, _, b)| Resource::Storage(b)),
                x if x == plan::ENVIRONMENT => env.map(|(c, s)| Resource::Texture(c, s)),
                _ => None,
            }
        };
        let skybox = self.environment.as_ref().and_then(|e| e.skybox.as_ref()).map(|(p, s)| (p, s));
        let all_sets =
            self.forward.iter().map(|f| (&f.pipeline, &f.sets)).chain(self.shadows.iter().map(|s| (&s.pipeline, &s.sets))).chain(skybox);
        for (pipeline, sets) in all_sets {
            let Some(layout) = pipeline.set_layouts.first() else { continue };
            let mut writes = Vec::new();
            for b in &layout.bindings {
                let r =
                    resource(b).ok_or_else(|| Error::LayoutMismatch(format!("nothing to bind at set {} binding {}", b.set, b.binding)))?;
                writes.push((b.binding, r));
            }
            sets.write(0, &writes)?;
        }
        Ok(())
    }

    /// How long a frame may take on the GPU before `render` reports a timeout (default
    /// 300 s). After a timeout the renderer refuses work until `wait_idle` returns.
    pub fn set_frame_timeout(&mut self, timeout: std::time::Duration) {
        self.commands.set_timeout(timeout);
    }

    /// Waits, without a time limit, for a frame that timed out; then the renderer works again.
    pub fn wait_idle(&mut self) -> Result<()> {
        self.commands.wait_idle()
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
        let meshes_changed = scene.meshes.len() != self.geometry.scene_meshes
            || scene.objects.len() != self.object_parts.len()
            || scene.objects.iter().zip(&self.object_parts).any(|(o, p)| (o.mesh, o.material) != *p);
        let materials_changed = scene.materials.len() != self.material_descs.len()
            || scene.materials.iter().zip(&self.material_descs).any(|(m, d)| m.desc != *d);
        let problem = if meshes_changed || sizes_changed {
            Some("its meshes or objects differ from the scene this renderer was made for")
        } else if materials_changed {
            Some("its materials differ from the scene this renderer was made for (materials are uploaded once)")
        } else if particles_changed {
            Some("its particle emitters differ from the scene this renderer was made for")
        } else if scene.instance_count() * if self.plan.shadows() { 2 } else { 1 } > self.instance_capacity {
            Some("it has more instances than when the renderer was made")
        } else if scene.camera.reverse_z() != self.reverse_z {
            Some("the camera's depth mapping is fixed when the renderer is made")
        } else if FramePlan::new(scene) != self.plan {
            Some("its materials, shadows or output settings differ from the scene this renderer was made for")
        } else {
            None
        };
        match problem {
            Some(p) => Err(Error::Scene {
                file: scene.source.clone(),
                key: "(scene)".into(),
                problem: format!("cannot render with this renderer: {p}"),
            }),
            None => Ok(()),
        }
    }

    /// Renders a frame of `scene` (the one this renderer was made for, perhaps with another
    /// camera, lights or transforms) and returns its pixels.
    pub fn render(&mut self, scene: &Scene) -> Result<Pixels> {
        let (w, h) = (self.plan.target.width, self.plan.target.height);
        let mut out = match self.plan.post {
            Post::Hdr => Pixels::Hdr(image::Rgba32FImage::new(w, h)),
            _ => Pixels::Ldr(image::RgbaImage::new(w, h)),
        };
        self.render_into(scene, &mut out)?;
        Ok(out)
    }

    /// `render` into `out`, reusing its memory where it already has the output's size and
    /// kind (8-bit or float), as it does from the second frame on: no allocation per frame.
    pub fn render_into(&mut self, scene: &Scene, out: &mut Pixels) -> Result<()> {
        self.check_same_scene(scene)?;
        let t = Instant::now();
        let mut p = frame::prepare(scene, &self.plan, &self.pipeline_of);
        for d in p.opaque.iter_mut().chain(&mut p.transparent) {
            d.mesh = self.geometry.draw_mesh[d.object];
            if self.tessellate && self.plan.pipelines[d.pipeline].displaced {
                let n = scene.materials[d.material].desc.tessellation.min(self.ctx.info().max_tessellation_level) as u64;
                // A triangle patch at level n becomes about 1.5 n^2 triangles (13 at n = 3).
                d.patch_triangles = (3 * n * n / 2 + 3 * n) as u32;
            }
        }
        for d in &mut p.shadow_casters {
            d.mesh = self.geometry.shadow_mesh[d.object];
        }
        self.write_frame(&p)?;
        self.stats.prepare = t.elapsed();
        let t = Instant::now();
        let bg = &scene.output.background;
        let clear = [bg[0], bg[1], bg[2], bg.get(3).copied().unwrap_or(1.0)];
        let depth_clear = if self.reverse_z { 0.0 } else { 1.0 };
        let geo = self.geometry.view();
        let pipelines: Vec<_> = self.forward.iter().map(|f| (&f.pipeline, &f.sets)).collect();
        let material_sets: Vec<_> = self.material_maps.iter().map(|m| m.as_ref().map(|m| &m.sets)).collect();
        let (target, shadows) = (&self.target, &self.shadows);
        let skybox = self.environment.as_ref().and_then(|e| e.skybox.as_ref());
        let billboards = self.billboards.as_ref();
        let eye = scene.camera.eye;
        let ortho_axis = scene.camera.ortho_axis();
        let particles = &mut self.particles;
        let steps = self.commands.run(|dev, cmd| {
            let steps = particles.as_mut().map_or(0, |p| p.record_compute(dev, cmd, eye, ortho_axis));
            if let Some(s) = shadows {
                let pass = ShadowPass { map: &s.map, pipeline: &s.pipeline, sets: &s.sets, was_read: s.was_read };
                passes::record_shadows(dev, cmd, &geo, &pass, &p.shadow_matrices, &p.shadow_casters);
            }
            target.begin(dev, cmd, clear, depth_clear);
            passes::record_draws(dev, cmd, &geo, &pipelines, &material_sets, &p.opaque);
            if let Some(b) = billboards {
                b.record(dev, cmd, false);
            }
            if let Some((pipeline, sets)) = skybox {
                passes::record_skybox(dev, cmd, pipeline, sets);
            }
            passes::record_draws(dev, cmd, &geo, &pipelines, &material_sets, &p.transparent);
            if let Some(b) = billboards {
                b.record(dev, cmd, true);
            }
            if let Some(p) = particles.as_ref() {
                p.record_draws(dev, cmd, eye);
            }
            target.end(dev, cmd);
            Ok(steps)
        })?;
        self.stats.simulation_steps = steps;
        if let Some(s) = &mut self.shadows {
            s.was_read = true;
        }
        self.stats.render = t.elapsed();
        self.stats.instances_drawn = p.instances_drawn;
        self.stats.shadow_texels_per_unit = p.shadow_texels_per_unit.clone();
        self.stats.instances_culled = p.instances_culled;
        self.stats.triangles_drawn = p
            .opaque
            .iter()
            .chain(&p.transparent)
            .map(|d| self.geometry.ranges[d.mesh].index_count as u64 / 3 * d.instance_count as u64)
            .sum();
        self.stats.patches_tessellated = p
            .opaque
            .iter()
            .chain(&p.transparent)
            .filter(|d| d.patch_triangles > 0)
            .map(|d| self.geometry.ranges[d.mesh].index_count as u64 / 3 * d.instance_count as u64)
            .sum();

        let t = Instant::now();
        let (w, h) = (self.plan.target.width, self.plan.target.height);
        let readback = &self.target.readback;
        match (self.plan.post, &mut *out) {
            (Post::None, Pixels::Ldr(img)) if img.dimensions() == (w, h) => readback.rgba8_into(img)?,
            (Post::None, _) => *out = Pixels::Ldr(readback.rgba8()?),
            (Post::Hdr, Pixels::Hdr(img)) if img.dimensions() == (w, h) => readback.rgba32f_into(img)?,
            (Post::Hdr, _) => *out = Pixels::Hdr(readback.rgba32f()?),
            (Post::Encode { tonemap, exposure, encoding }, out) => {
                // The float pixels go through a scratch image the renderer keeps.
                let hdr = self.encode_scratch.get_or_insert_with(|| image::Rgba32FImage::new(w, h));
                readback.rgba32f_into(hdr)?;
                match out {
                    Pixels::Ldr(img) if img.dimensions() == (w, h) => output::encode_into(hdr, tonemap, exposure, encoding, img),
                    out => *out = Pixels::Ldr(output::encode(hdr, tonemap, exposure, encoding)),
                }
            }
        }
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
        let (eye, axis) = (systems.last_eye, systems.last_axis);
        // The readback buffer is dropped on return: a timed-out copy is waited out first.
        self.commands.run_settled(|dev, cmd| {
            systems.record_compute(dev, cmd, eye, axis);
            if let Some(from) = systems.buffer(index, order) {
                ParticleSystems::record_copy(dev, cmd, from, &readback);
            }
            Ok(())
        })?;
        let bytes = readback.mapped().ok_or_else(|| Error::invalid("particle readback", "the buffer is not host-visible"))?;
        Ok(bytes.to_vec())
    }

    fn write_frame(&mut self, p: &Prepared) -> Result<()> {
        if let Some(f) = &p.frame {
            self.frame_buffer.write(bytemuck::bytes_of(f))?;
        }
        if !p.instances.is_empty() {
            self.instances.write(bytemuck::cast_slice(&p.instances))?;
        }
        if let (Some(b), false) = (&mut self.lights, p.lights.is_empty()) {
            b.write(bytemuck::cast_slice(&p.lights))?;
        }
        if let Some(s) = &mut self.shadows {
            let m: Vec<[f32; 16]> = p.shadow_matrices.iter().map(|m| m.to_cols_array()).collect();
            s.matrices.write(bytemuck::cast_slice(&m))?;
        }
        if let Some(b) = &mut self.billboards {
            b.write_positions(&p.billboards)?;
        }
        Ok(())
    }
}
