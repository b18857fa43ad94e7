//! The shaders' BSDF sampling (`shaders/include/bsdf.glsl`) run on given numbers, so tests
//! can compare it with the CPU twin in `bsdf`: one invocation of `bsdf_check.comp` per case.

use ash::vk;
use glam::{Vec2, Vec3};

use super::bsdf::Bsdf;
use crate::error::{Error, Result};
use crate::gpu::descriptor::Resource;
use crate::gpu::shader::{self, Binding};
use crate::gpu::{Buffer, BufferDesc, BufferMemory, Commands, ComputeDesc, Context, Pipeline};

#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct Case {
    kind: [u32; 4],
    color: [f32; 4],
    params: [f32; 4],
    wo: [f32; 4],
    u: [f32; 4],
}

/// What the GPU sampled for one case, and f and pdf recomputed at the sampled direction.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GpuSample {
    pub sampled: bool,
    pub wi: Vec3,
    pub pdf: f32,
    pub weight: Vec3,
    pub delta: bool,
    pub eval: Vec3,
    pub pdf_at_wi: f32,
}

/// Samples every (BSDF, wo, u, lobe) on the GPU.
pub fn sample_on_gpu(ctx: &Context, cases: &[(Bsdf, Vec3, Vec2, f32)]) -> Result<Vec<GpuSample>> {
    if cases.is_empty() {
        return Ok(Vec::new());
    }
    let dev = ctx.device();
    let packed: Vec<Case> = cases
        .iter()
        .map(|(b, wo, u, lobe)| {
            let (kind, color, params) = b.packed();
            Case {
                kind: [kind, 0, 0, 0],
                color: [color[0], color[1], color[2], 0.0],
                params: [params[0], params[1], 0.0, 0.0],
                wo: wo.extend(0.0).to_array(),
                u: [u.x, u.y, *lobe, 0.0],
            }
        })
        .collect();
    let storage = vk::BufferUsageFlags::STORAGE_BUFFER;
    let mut input = Buffer::new(
        dev,
        BufferDesc { size: std::mem::size_of_val(packed.as_slice()) as u64, usage: storage, memory: BufferMemory::Upload },
        "bsdf cases",
    )?;
    input.write(bytemuck::cast_slice(&packed))?;
    let output =
        Buffer::new(dev, BufferDesc { size: cases.len() as u64 * 48, usage: storage, memory: BufferMemory::Readback }, "bsdf results")?;
    let (cases_b, results_b) = (Binding::storage(0, 0), Binding::storage(0, 1));
    let pipeline = Pipeline::compute(
        dev,
        &ComputeDesc {
            name: "bsdf check",
            shader: shader::BSDF_CHECK_COMP,
            bindings: &[cases_b, results_b],
            push_constant_size: 4,
            specialization: &[],
        },
    )?;
    let sets = pipeline.set0("bsdf check set")?;
    sets.write(0, &[(0, Resource::Storage(&input)), (1, Resource::Storage(&output))])?;
    let mut commands = Commands::new(dev, "bsdf check")?;
    let n = cases.len() as u32;
    commands.run_settled(|d, cmd| {
        pipeline.bind(d, cmd, sets.raw(0));
        use crate::gpu::barrier;
        use vk::AccessFlags2 as A;
        use vk::PipelineStageFlags2 as S;
        // SAFETY: `cmd` is recording; the layout declares 4 bytes of push constants.
        unsafe {
            d.cmd_push_constants(cmd, pipeline.layout, vk::ShaderStageFlags::COMPUTE, 0, &n.to_ne_bytes());
            d.cmd_dispatch(cmd, n.div_ceil(64), 1, 1);
        }
        barrier::record_memory(d, cmd, &[barrier::memory((S::COMPUTE_SHADER, A::SHADER_STORAGE_WRITE), (S::HOST, A::HOST_READ))]);
        Ok(())
    })?;
    let bytes = output.mapped().ok_or_else(|| Error::invalid("bsdf results", "the buffer is not host-visible"))?;
    let r: &[[f32; 4]] = bytemuck::cast_slice(bytes);
    Ok(r.chunks_exact(3)
        .map(|c| GpuSample {
            sampled: c[1][3] >= 2.0,
            wi: Vec3::new(c[0][0], c[0][1], c[0][2]),
            pdf: c[0][3],
            weight: Vec3::new(c[1][0], c[1][1], c[1][2]),
            delta: c[1][3] % 2.0 == 1.0,
            eval: Vec3::new(c[2][0], c[2][1], c[2][2]),
            pdf_at_wi: c[2][3],
        })
        .collect())
}
