//! One frame in flight: its command buffer and fence, and host copies of the data a frame
//! writes (frame uniforms, instances, lights, shadow matrices, billboard positions). The
//! frame's command buffer starts by copying them into the buffers the passes bind, so the
//! CPU can prepare the next frame into another slot while this one is still on the GPU.
//! Frames run on the one queue in submission order, so the bound buffers need no copies.

use ash::vk;

use super::frame::Prepared;
use super::gpu_scene::GpuScene;
use super::passes::billboards::Billboards;
use super::passes::shadow::ShadowPass;
use crate::error::Result;
use crate::gpu::barrier;
use crate::gpu::{Buffer, BufferDesc, BufferMemory, Commands, Context};

/// Field order is drop order: the command buffer waits for its submission before the host
/// copies it reads go.
pub struct FrameSlot {
    pub commands: Commands,
    /// (host copy, the buffer it fills) for frame uniforms, instances, lights, shadow
    /// matrices and each billboard group, in that order; absent ones are left out.
    staging: Vec<(Buffer, vk::Buffer)>,
    /// Bytes of each staging buffer the last `write` filled.
    filled: Vec<u64>,
    /// The generation of frame data the host copies hold.
    written: Option<u64>,
    lights: bool,
    shadows: bool,
}

fn staging_for(ctx: &Context, target: &Buffer, name: &str) -> Result<(Buffer, vk::Buffer)> {
    let desc = BufferDesc { size: target.desc.size, usage: vk::BufferUsageFlags::TRANSFER_SRC, memory: BufferMemory::Upload };
    Ok((Buffer::new(ctx.device(), desc, name)?, target.raw))
}

impl FrameSlot {
    pub fn new(
        ctx: &Context,
        commands: Commands,
        gpu: &GpuScene,
        shadows: Option<&ShadowPass>,
        billboards: Option<&Billboards>,
        index: usize,
    ) -> Result<FrameSlot> {
        let name = |what: &str| format!("frame slot {index} {what}");
        let mut staging = vec![staging_for(ctx, &gpu.frame, &name("frame"))?, staging_for(ctx, &gpu.instances, &name("instances"))?];
        if let Some(l) = &gpu.lights {
            staging.push(staging_for(ctx, l, &name("lights"))?);
        }
        if let Some(s) = shadows {
            staging.push(staging_for(ctx, &s.matrices, &name("shadow matrices"))?);
        }
        for (i, b) in billboards.into_iter().flat_map(|b| b.position_buffers()).enumerate() {
            staging.push(staging_for(ctx, b, &name(&format!("billboards[{i}] positions")))?);
        }
        let filled = vec![0; staging.len()];
        Ok(FrameSlot { commands, staging, filled, written: None, lights: gpu.lights.is_some(), shadows: shadows.is_some() })
    }

    /// Writes this frame's data (of `generation`) into the host copies, unless they hold it
    /// already. The slot's previous frame must be finished (its command buffer read them).
    pub fn write(&mut self, p: &Prepared, generation: u64) -> Result<()> {
        if self.written == Some(generation) {
            return Ok(());
        }
        self.written = None;
        let matrices: Vec<[f32; 16]> = p.shadow_matrices.iter().map(|m| m.to_cols_array()).collect();
        let mut parts: Vec<&[u8]> = vec![p.frame.as_ref().map_or(&[][..], bytemuck::bytes_of), bytemuck::cast_slice(&p.instances)];
        if self.lights {
            parts.push(bytemuck::cast_slice(&p.lights));
        }
        if self.shadows {
            parts.push(bytemuck::cast_slice(&matrices));
        }
        parts.extend(p.billboards.iter().map(|b| bytemuck::cast_slice::<[f32; 4], u8>(b)));
        for (i, bytes) in parts.into_iter().enumerate() {
            if let Some((host, _)) = self.staging.get_mut(i) {
                if !bytes.is_empty() {
                    host.write(bytes)?;
                }
                self.filled[i] = bytes.len() as u64;
            }
        }
        self.written = Some(generation);
        Ok(())
    }

    /// The command buffer to record into, and the copies to record first.
    pub fn parts(&mut self) -> (&mut Commands, Copies<'_>) {
        (&mut self.commands, Copies { staging: &self.staging, filled: &self.filled })
    }
}

/// A slot's copies from its host copies into the bound buffers.
pub struct Copies<'a> {
    staging: &'a [(Buffer, vk::Buffer)],
    filled: &'a [u64],
}

impl Copies<'_> {
    /// Records the copies into the bound buffers, after the previous frame's reads of them
    /// and before this frame's.
    pub fn record(&self, dev: &ash::Device, cmd: vk::CommandBuffer) {
        use vk::{AccessFlags2 as A, PipelineStageFlags2 as S};
        let readers = S::VERTEX_ATTRIBUTE_INPUT
            | S::VERTEX_SHADER
            | S::TESSELLATION_EVALUATION_SHADER
            | S::TESSELLATION_CONTROL_SHADER
            | S::FRAGMENT_SHADER
            | S::COMPUTE_SHADER;
        let reads = A::VERTEX_ATTRIBUTE_READ | A::UNIFORM_READ | A::SHADER_STORAGE_READ;
        // Write after read: the previous frame's reads finish before the copies overwrite.
        barrier::record_memory(dev, cmd, &[barrier::memory((readers, A::NONE), (S::ALL_TRANSFER, A::TRANSFER_WRITE))]);
        for ((host, target), &bytes) in self.staging.iter().zip(self.filled) {
            if bytes > 0 {
                let region = [vk::BufferCopy { src_offset: 0, dst_offset: 0, size: bytes }];
                // SAFETY: both buffers hold at least `bytes`; `cmd` is recording.
                unsafe { dev.cmd_copy_buffer(cmd, host.raw, *target, &region) };
            }
        }
        barrier::record_memory(dev, cmd, &[barrier::memory((S::ALL_TRANSFER, A::TRANSFER_WRITE), (readers, reads))]);
    }
}
