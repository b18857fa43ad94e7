//! Ray queries on the GPU: a list of rays traced through a scene's structures by
//! `shaders/rays.comp`, closest hit or any hit. The same traversal as the Whitted shader;
//! tests compare it with the CPU twin on arbitrary rays, benchmarks time it against other
//! ray tracers on the same rays.

use std::time::{Duration, Instant};

use ash::vk;
use glam::Vec3;

use super::buffers::TraceBuffers;
use crate::error::{Error, Result};
use crate::gpu::descriptor::{DescriptorSets, Resource};
use crate::gpu::shader::RaysComp;
use crate::gpu::{Buffer, BufferDesc, BufferMemory, Commands, ComputeDesc, Context, Pipeline};
use crate::render::bindings::{HITS, RAYS};
use crate::render::RenderStats;
use crate::scene::Scene;
use crate::trace::TraceScene;

const GROUP: u32 = 64;
/// Rays per submission (a GPU watchdog never sees a long one).
const BATCH: usize = 1 << 20;

/// A ray for a query: t in (t_min, t_max) along `dir` (not necessarily unit length).
#[repr(C)]
#[derive(Debug, Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
pub struct QueryRay {
    pub origin: [f32; 3],
    pub t_min: f32,
    pub dir: [f32; 3],
    pub t_max: f32,
}

impl QueryRay {
    pub fn new(origin: Vec3, dir: Vec3, t_min: f32, t_max: f32) -> QueryRay {
        QueryRay { origin: origin.to_array(), t_min, dir: dir.to_array(), t_max }
    }
}

/// A query's hit: the scene-order instance and t.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct QueryHit {
    pub instance: u32,
    pub t: f32,
}

#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct Push {
    first: u32,
    count: u32,
    any: u32,
}

/// Field order is drop order.
pub struct RayQuery {
    commands: Commands,
    sets: DescriptorSets,
    pipeline: Pipeline,
    rays: Option<(Buffer, Buffer, Buffer)>,
    buffers: TraceBuffers,
    traced: TraceScene,
    ctx: Context,
}

impl RayQuery {
    /// Builds `scene`'s structures (its `render.acceleration`) with the eye as the origin of
    /// the rays' space, as the tracer does.
    pub fn new(ctx: &Context, scene: &Scene) -> Result<RayQuery> {
        let traced = TraceScene::build(scene, scene.render.acceleration);
        let mut commands = Commands::new(ctx.device(), "ray queries")?;
        let mut stats = RenderStats::default();
        let mut buffers = TraceBuffers::upload(ctx, scene, &traced, &mut commands, &mut stats)?;
        buffers.place(&traced)?;
        let shader = RaysComp { accel: super::accel_variant(scene.render.acceleration) }.shader();
        let mut bindings = buffers.bindings(false);
        bindings.extend([RAYS, HITS]);
        let pipeline = Pipeline::compute(
            ctx.device(),
            &ComputeDesc {
                name: "ray queries",
                shader,
                bindings: &bindings,
                push_constant_size: std::mem::size_of::<Push>() as u32,
                specialization: &[],
            },
        )?;
        let sets = pipeline.set0("ray queries set")?;
        Ok(RayQuery { commands, sets, pipeline, rays: None, buffers, traced, ctx: ctx.clone() })
    }

    pub fn traced(&self) -> &TraceScene {
        &self.traced
    }

    /// Traces `rays` (camera-relative: the eye is the origin), the closest hit of each, or
    /// with `any` whether each hits anything (then t is that of some hit). Returns the hits
    /// and the time from the first submission to the last fence.
    pub fn trace(&mut self, rays: &[QueryRay], any: bool) -> Result<(Vec<Option<QueryHit>>, Duration)> {
        if rays.is_empty() {
            return Ok((Vec::new(), Duration::ZERO));
        }
        let bytes = std::mem::size_of_val(rays) as u64;
        if self.rays.as_ref().is_none_or(|(r, _, _)| r.desc.size < bytes) {
            let dev = self.ctx.device();
            let storage = vk::BufferUsageFlags::STORAGE_BUFFER;
            let input = Buffer::new(dev, BufferDesc { size: bytes, usage: storage, memory: BufferMemory::Upload }, "query rays")?;
            let out_desc = BufferDesc {
                size: rays.len() as u64 * 16,
                usage: storage | vk::BufferUsageFlags::TRANSFER_SRC,
                memory: BufferMemory::Device,
            };
            let output = Buffer::new(dev, out_desc, "query hits")?;
            let read =
                BufferDesc { size: rays.len() as u64 * 16, usage: vk::BufferUsageFlags::TRANSFER_DST, memory: BufferMemory::Readback };
            let readback = Buffer::new(dev, read, "query hits readback")?;
            let mut w = self.buffers.writes(false);
            w.extend([(RAYS.binding, Resource::Storage(&input)), (HITS.binding, Resource::Storage(&output))]);
            self.sets.write(0, &w)?;
            self.rays = Some((input, output, readback));
        }
        let (input, output, readback) = self.rays.as_mut().expect("made above");
        input.write(bytemuck::cast_slice(rays))?;
        let t = Instant::now();
        let n = rays.len();
        for first in (0..n).step_by(BATCH) {
            let count = BATCH.min(n - first);
            let last = first + count == n;
            let (pipeline, sets, output, readback) = (&self.pipeline, &self.sets, &*output, &*readback);
            self.commands.run(|dev, cmd| {
                pipeline.bind(dev, cmd, sets.raw(0));
                let push = Push { first: first as u32, count: count as u32, any: any as u32 };
                use crate::gpu::barrier;
                use vk::AccessFlags2 as A;
                use vk::PipelineStageFlags2 as S;
                // SAFETY: `cmd` is recording; the layout declares the push-constant range; the
                // buffers are alive and large enough for n rays.
                unsafe {
                    dev.cmd_push_constants(cmd, pipeline.layout, vk::ShaderStageFlags::COMPUTE, 0, bytemuck::bytes_of(&push));
                    dev.cmd_dispatch(cmd, (count as u32).div_ceil(GROUP), 1, 1);
                }
                if last {
                    barrier::record_memory(
                        dev,
                        cmd,
                        &[barrier::memory((S::COMPUTE_SHADER, A::SHADER_STORAGE_WRITE), (S::ALL_TRANSFER, A::TRANSFER_READ))],
                    );
                    let region = vk::BufferCopy { src_offset: 0, dst_offset: 0, size: n as u64 * 16 };
                    // SAFETY: as above; the barrier orders the writes before the copy.
                    unsafe { dev.cmd_copy_buffer(cmd, output.raw, readback.raw, &[region]) };
                    barrier::record(dev, cmd, &[], &[barrier::transfer_to_host(readback.raw)]);
                }
                Ok(())
            })?;
        }
        let elapsed = t.elapsed();
        let bytes = readback.mapped().ok_or_else(|| Error::invalid("query readback", "the buffer is not host-visible"))?;
        let hits: &[[f32; 4]] = bytemuck::cast_slice(&bytes[..n * 16]);
        let out = hits
            .iter()
            .map(|h| (h[3] > 0.0).then(|| QueryHit { instance: self.traced.instance_of_slot(h[0].to_bits()).unwrap_or(u32::MAX), t: h[2] }))
            .collect();
        Ok((out, elapsed))
    }
}
