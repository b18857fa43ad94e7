//! The ray-tracing pass: the compute shader `whitted.comp` in the variant a scene needs (its
//! bottom-level structure, an environment, procedural patterns), the storage buffers it
//! walks, and its dispatches over tiles of the image (`tile_run` cuts them; `nodes` puts
//! them in the frame graph).

use ash::vk;

use super::buffers::TraceBuffers;
use super::TraceScene;
use crate::error::{Error, Result};
use crate::gpu::descriptor::{DescriptorSets, Resource};
use crate::gpu::shader::{PathComp, Shader, WhittedComp};
use crate::gpu::{Buffer, BufferMemory, ComputeDesc, Image, Pipeline, Sampler};
use crate::render::bindings;
use crate::render::bindings::{COUNTERS, EMITTERS, PIXELS, SUMS, TARGETS, TRACE_FRAME};
use crate::render::gpu_scene::tracked_buffer;
use crate::render::passes::Build;
use crate::scene::{FresnelTerm, Integrator, LightSampling, PixelFilter, Scene};

/// Bytes of a pixel's running sums (`Sum` in `tracer.glsl`).
pub const SUM_BYTES: usize = 48;

/// Where the driver ends every loop of an invocation after a number of iterations in all
/// (llvmpipe: 65535), the shader counts its own and reports a batch that came within this
/// many of it.
const LOOP_BUDGET_BELOW_LIMIT: u32 = 5_535;
/// Counter words per tile (see `whitted.comp`).
pub const COUNTER_WORDS: usize = 10;
const GROUP: u32 = 8;

/// `TraceFrame` in `whitted.comp`.
#[repr(C)]
#[derive(Debug, Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
pub struct TraceFrameData {
    pub inv_view_proj: [f32; 16],
    pub background: [f32; 4],
    pub flags: [f32; 4],
    pub forward: [f32; 4],
    /// Emitting triangles, their total power, 0, 0.
    pub emitters: [f32; 4],
}

#[repr(C)]
#[derive(Debug, Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct Push {
    tile: [u32; 4],
    image: [u32; 4],
    /// 0, the most samples a pixel traces in this dispatch, the samples a pixel ends with, the seed.
    batch: [u32; 4],
}

/// The trace shader a scene needs: `path.comp` or `whitted.comp` in the variant of its
/// structures, environment, patterns and (path tracing) emitters and adaptive sampling.
pub enum TraceShader {
    Whitted(WhittedComp),
    Path(PathComp),
}

impl TraceShader {
    pub fn of(scene: &Scene) -> TraceShader {
        let env = scene.environment.is_some();
        let procedural = scene.objects.iter().any(|o| scene.materials[o.material].desc.procedural.is_some());
        let accel = crate::trace::accel_variant(scene.render.acceleration);
        match scene.render.integrator {
            Integrator::Path => TraceShader::Path(PathComp {
                area: crate::trace::Emitters::any(scene),
                adaptive: scene.render.target_error.is_some(),
                env,
                procedural,
                accel,
            }),
            _ => TraceShader::Whitted(WhittedComp { env, procedural, accel }),
        }
    }

    pub fn shader(&self) -> Shader {
        match self {
            TraceShader::Whitted(v) => v.shader(),
            TraceShader::Path(v) => v.shader(),
        }
    }

    /// The shader samples the emitting triangles (binding 21).
    pub fn area_lights(&self) -> bool {
        matches!(self, TraceShader::Path(PathComp { area: true, .. }))
    }
}

/// The scene's buffers the trace pass binds beside its own.
pub struct SharedBuffers<'a> {
    /// The frame uniforms, where the shader reads them (`reads_frame_uniforms`).
    pub frame: Option<&'a Buffer>,
    pub materials: &'a Buffer,
    pub lights: Option<&'a Buffer>,
    pub emitters: Option<&'a Buffer>,
}

/// Field order is drop order: the set before the pipeline's layouts, buffers after.
pub struct TracePass {
    sets: DescriptorSets,
    pipeline: Pipeline,
    pub(super) shader: Shader,
    pub trace_frame: Buffer,
    pub structures: TraceBuffers,
    pub pixels: Buffer,
    /// Each pixel's running sums across a frame's submissions and continuations.
    pub(super) sums: Buffer,
    /// Their host copy, for the error estimate and adaptive sampling.
    pub sums_readback: Buffer,
    /// Adaptive sampling: the samples each pixel ends with.
    pub targets: Option<Buffer>,
    pub counters: Buffer,
    /// The pixels' host copy.
    pub readback: Buffer,
    pub tiles: Vec<[u32; 4]>,
    /// The shader reads the frame uniforms (ambient light).
    pub(super) frame_uniforms: bool,
    /// `render.seed`.
    seed: u32,
    /// The shader samples area lights (the scene has emitters and is path traced).
    area_lights: bool,
    /// The loop iterations an invocation may run (llvmpipe), `None` where unlimited.
    pub loop_budget: Option<u32>,
}

/// Square tiles of `side` pixels over the image, row by row.
pub fn tiles(width: u32, height: u32, side: u32) -> Vec<[u32; 4]> {
    let mut t = Vec::new();
    for y in (0..height).step_by(side as usize) {
        for x in (0..width).step_by(side as usize) {
            t.push([x, y, side.min(width - x), side.min(height - y)]);
        }
    }
    t
}

impl TracePass {
    /// `outputs_hits`: the test variant that writes each pixel's primary hit instead of colour.
    pub fn new(b: &mut Build<'_>, traced: &TraceScene, environment: Option<(&Image, &Sampler)>, outputs_hits: bool) -> Result<TracePass> {
        let (ctx, scene, p) = (b.ctx, b.scene, b.plan);
        let (commands, stats) = (&mut *b.commands, &mut *b.stats);
        let dev = ctx.device();
        let r = &scene.render;
        // A scene too large for the device's buffers is an error naming the limit and what
        // to change: the per-pixel buffers grow with the output, the others with the geometry.
        let too_large = |key: &'static str, problem: &'static str| {
            move |e: Error| match e {
                Error::TooLarge { .. } | Error::Alloc { .. } => {
                    Error::Scene { file: scene.source.clone(), key: key.into(), problem: format!("{problem}: {e}") }
                }
                e => e,
            }
        };
        let geometry = too_large("objects", "the scene is too large to trace on this device");
        let frame_size = too_large("output", "the frame is too large to trace on this device (lower output.width or output.height)");
        let structures = TraceBuffers::upload(ctx, scene, traced, commands, stats).map_err(geometry)?;
        let storage = vk::BufferUsageFlags::STORAGE_BUFFER;
        let mut host = |size: usize, usage, memory, name: &str| tracked_buffer(ctx, size as u64, usage, memory, name, stats);
        let trace_frame =
            host(std::mem::size_of::<TraceFrameData>(), vk::BufferUsageFlags::UNIFORM_BUFFER, BufferMemory::Upload, "trace frame")?;
        let (w, h) = (p.target.width, p.target.height);
        let mut per_pixel = |bytes_per_pixel: usize, usage, memory, name: &str| {
            host(w as usize * h as usize * bytes_per_pixel, usage, memory, name).map_err(frame_size)
        };
        let pixels = per_pixel(16, storage | vk::BufferUsageFlags::TRANSFER_SRC, BufferMemory::Device, "trace pixels RGBA32F")?;
        let readback = per_pixel(16, vk::BufferUsageFlags::TRANSFER_DST, BufferMemory::Readback, "trace pixels readback")?;
        let sums = per_pixel(
            SUM_BYTES,
            storage | vk::BufferUsageFlags::TRANSFER_SRC | vk::BufferUsageFlags::TRANSFER_DST,
            BufferMemory::Device,
            "trace sample sums",
        )?;
        let sums_readback = per_pixel(SUM_BYTES, vk::BufferUsageFlags::TRANSFER_DST, BufferMemory::Readback, "trace sample sums readback")?;
        let targets = if r.target_error.is_some() && r.integrator == crate::scene::Integrator::Path {
            Some(per_pixel(4, storage, BufferMemory::Upload, "adaptive sample targets")?)
        } else {
            None
        };
        let tiles = tiles(w, h, r.tile_size());
        let counters = host(tiles.len() * COUNTER_WORDS * 4, storage, BufferMemory::Readback, "trace counters")?;

        let variant = TraceShader::of(scene);
        let shader = variant.shader();
        let mut bindings = vec![bindings::MATERIALS, TRACE_FRAME, PIXELS, COUNTERS, SUMS];
        // The frame uniforms hold the ambient light, which only the Whitted shader adds.
        let frame_uniforms = r.integrator != crate::scene::Integrator::Path;
        if frame_uniforms {
            bindings.push(bindings::FRAME);
        }
        bindings.extend(structures.bindings(true));
        if p.needs_lights {
            bindings.push(bindings::LIGHTS);
        }
        if environment.is_some() {
            bindings.push(bindings::ENVIRONMENT);
        }
        if variant.area_lights() {
            bindings.push(EMITTERS);
        }
        if targets.is_some() {
            bindings.push(TARGETS);
        }
        let loop_budget = ctx.info().invocation_loop_limit().map(|limit| limit - LOOP_BUDGET_BELOW_LIMIT);
        let mut specialization = p.light_groups.specialization().to_vec();
        specialization.extend([
            (7, r.max_depth),
            (
                8,
                match r.filter {
                    PixelFilter::Box => crate::shader_ids::FILTER_BOX,
                    PixelFilter::Gaussian => crate::shader_ids::FILTER_GAUSSIAN,
                },
            ),
            (
                9,
                match r.fresnel {
                    FresnelTerm::Exact => crate::shader_ids::FRESNEL_EXACT,
                    FresnelTerm::Schlick => crate::shader_ids::FRESNEL_SCHLICK,
                },
            ),
            (10, outputs_hits as u32),
            (11, loop_budget.unwrap_or(0)),
            // A float constant, passed as its bits; 0 is no clamp.
            (13, r.clamp.unwrap_or(0.0).to_bits()),
            (
                12,
                match r.light_sampling {
                    LightSampling::Mis => crate::shader_ids::SAMPLING_MIS,
                    LightSampling::Bsdf => crate::shader_ids::SAMPLING_BSDF,
                    LightSampling::Lights => crate::shader_ids::SAMPLING_LIGHTS,
                },
            ),
        ]);
        let pipeline = Pipeline::compute(
            dev,
            &ComputeDesc {
                name: "ray tracing",
                shader,
                bindings: &bindings,
                push_constant_size: std::mem::size_of::<Push>() as u32,
                specialization: &specialization,
            },
        )?;
        let kind = if r.integrator == crate::scene::Integrator::Path { "path tracing" } else { "whitted ray tracing" };
        stats.pipelines.push(format!("{kind} ({shader}, max depth {})", r.max_depth));
        let sets = pipeline.set0("whitted set")?;
        Ok(TracePass {
            sets,
            pipeline,
            shader,
            trace_frame,
            structures,
            pixels,
            sums,
            sums_readback,
            targets,
            counters,
            readback,
            tiles,
            frame_uniforms,
            seed: r.seed,
            area_lights: variant.area_lights(),
            loop_budget,
        })
    }

    /// Whether the shader reads the frame uniforms (the ambient light: Whitted only).
    pub fn reads_frame_uniforms(&self) -> bool {
        self.frame_uniforms
    }

    /// Whether the shader reads the emitting triangles (binding 21).
    pub fn reads_emitters(&self) -> bool {
        self.area_lights
    }

    /// Binds the scene's shared buffers (frame, materials, lights, environment) and its own.
    pub fn write_sets(&self, shared: &SharedBuffers<'_>, environment: Option<(&Image, &Sampler)>) -> Result<()> {
        let SharedBuffers { frame, materials, lights, emitters } = *shared;
        let mut w = vec![
            (bindings::MATERIALS.binding, Resource::Storage(materials)),
            (TRACE_FRAME.binding, Resource::Uniform(&self.trace_frame)),
            (PIXELS.binding, Resource::Storage(&self.pixels)),
            (COUNTERS.binding, Resource::Storage(&self.counters)),
            (SUMS.binding, Resource::Storage(&self.sums)),
        ];
        if let Some(t) = &self.targets {
            w.push((TARGETS.binding, Resource::Storage(t)));
        }
        if let Some(l) = lights {
            w.push((bindings::LIGHTS.binding, Resource::Storage(l)));
        }
        w.extend(self.structures.writes(true));
        match frame {
            Some(f) if self.frame_uniforms => w.push((bindings::FRAME.binding, Resource::Uniform(f))),
            None if self.frame_uniforms => {
                return Err(Error::invalid("whitted set", "the shader reads the frame uniforms; none were given"))
            }
            _ => {}
        }
        if let Some((cube, sampler)) = environment {
            w.push((bindings::ENVIRONMENT.binding, Resource::Texture(cube, sampler)));
        }
        if let Some(e) = emitters {
            w.push((EMITTERS.binding, Resource::Storage(e)));
        }
        self.sets.write(0, &w)
    }

    /// Zeroes every pixel's sums: the frame starts afresh.
    pub fn record_reset(&self, dev: &ash::Device, cmd: vk::CommandBuffer) {
        // SAFETY: `cmd` is recording; the buffer is alive and was made with TRANSFER_DST.
        unsafe { dev.cmd_fill_buffer(cmd, self.sums.raw, 0, vk::WHOLE_SIZE, 0) };
    }

    /// Records up to `step` more samples for each pixel of tile `index`, each pixel going on
    /// from its own count to `target` (or its adaptive target); `strata`: the samples per
    /// pixel the strata are laid out for.
    #[allow(clippy::too_many_arguments)]
    pub fn record_tile(
        &self,
        dev: &ash::Device,
        cmd: vk::CommandBuffer,
        index: usize,
        image: [u32; 2],
        strata: u32,
        step: u32,
        target: u32,
    ) {
        let t = self.tiles[index];
        let batch = [0, step, target, self.seed];
        let push = Push { tile: t, image: [image[0], image[1], strata, index as u32], batch };
        self.pipeline.bind(dev, cmd, self.sets.raw(0));
        // SAFETY: `cmd` is recording; the pipeline's layout declares this push-constant range.
        unsafe {
            dev.cmd_push_constants(cmd, self.pipeline.layout, vk::ShaderStageFlags::COMPUTE, 0, bytemuck::bytes_of(&push));
            dev.cmd_dispatch(cmd, t[2].div_ceil(GROUP), t[3].div_ceil(GROUP), 1);
        }
    }

    /// Copies every pixel and its sums to their host buffers.
    pub fn record_copy_out(&self, dev: &ash::Device, cmd: vk::CommandBuffer) {
        let region = vk::BufferCopy { src_offset: 0, dst_offset: 0, size: self.pixels.desc.size };
        let sums = vk::BufferCopy { src_offset: 0, dst_offset: 0, size: self.sums.desc.size };
        // SAFETY: the buffers are alive and large enough; the graph orders the writes before.
        unsafe {
            dev.cmd_copy_buffer(cmd, self.pixels.raw, self.readback.raw, &[region]);
            dev.cmd_copy_buffer(cmd, self.sums.raw, self.sums_readback.raw, &[sums]);
        }
    }
}
