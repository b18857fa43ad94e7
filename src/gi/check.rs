//! The shaders' BSDF sampling (`shaders/include/bsdf.glsl`) run on given numbers, so tests
//! can compare it with the CPU twin in `bsdf`: one invocation of `bsdf_check.comp` per case.

use glam::{Vec2, Vec3};

use super::bsdf::Bsdf;
use crate::error::Result;
use crate::gpu::{oneshot, shader, Context};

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
    let n = cases.len() as u32;
    let r = oneshot::run(ctx, "bsdf check", shader::BSDF_CHECK_COMP, bytemuck::cast_slice(&packed), n, n as usize * 12)?;
    Ok(r.chunks_exact(12)
        .map(|c| GpuSample {
            sampled: c[7] >= 2.0,
            wi: Vec3::new(c[0], c[1], c[2]),
            pdf: c[3],
            weight: Vec3::new(c[4], c[5], c[6]),
            delta: c[7] % 2.0 == 1.0,
            eval: Vec3::new(c[8], c[9], c[10]),
            pdf_at_wi: c[11],
        })
        .collect())
}
