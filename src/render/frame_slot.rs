//! One frame in flight: its command buffer and fence, and host copies of the data a frame
//! writes (frame uniforms, instances, lights, shadow matrices, billboard positions). The
//! frame's command buffer starts by copying them into the buffers the passes bind, so the
//! CPU can prepare the next frame into another slot while this one is still on the GPU.
//! Frames run on the one queue in submission order, so the bound buffers need no copies
//! of their own; the frame graph orders each copy after the last frame's reads.

use ash::vk;

use super::frame::Prepared;
use super::gpu_scene::GpuScene;
use super::passes::billboards::Billboards;
use super::passes::shadow::ShadowPass;
use crate::error::Result;
use crate::gpu::{Buffer, BufferDesc, BufferMemory, Commands, Context};

/// Field order is drop order: the command buffer waits for its submission before the host
/// copies it reads go.
pub struct FrameSlot {
    pub commands: Commands,
    /// (host copy, the buffer it fills) for frame uniforms, instances, lights, shadow
    /// matrices and each billboard group, in that order; absent ones are left out.
    staging: Vec<(String, Buffer, vk::Buffer)>,
    /// Bytes of each staging buffer the last `write` filled.
    filled: Vec<u64>,
    /// The generation of frame data the host copies hold.
    written: Option<u64>,
    lights: bool,
    shadows: bool,
}

/// A host copy for `target`, named `what` (the slot's number goes into the object's name).
fn staging_for(ctx: &Context, target: &Buffer, index: usize, what: &str) -> Result<(String, Buffer, vk::Buffer)> {
    let desc = BufferDesc { size: target.desc.size, usage: vk::BufferUsageFlags::TRANSFER_SRC, memory: BufferMemory::Upload };
    Ok((what.to_string(), Buffer::new(ctx.device(), desc, &format!("frame slot {index} {what}"))?, target.raw))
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
        let mut staging =
            vec![staging_for(ctx, &gpu.frame, index, "frame uniforms")?, staging_for(ctx, &gpu.instances, index, "instances")?];
        if let Some(l) = &gpu.lights {
            staging.push(staging_for(ctx, l, index, "lights")?);
        }
        if let Some(s) = shadows {
            staging.push(staging_for(ctx, &s.matrices, index, "shadow matrices")?);
        }
        for (i, b) in billboards.into_iter().flat_map(|b| b.position_buffers()).enumerate() {
            staging.push(staging_for(ctx, b, index, &format!("billboards[{i}] positions"))?);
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
            if let Some((_, host, _)) = self.staging.get_mut(i) {
                if !bytes.is_empty() {
                    host.write(bytes)?;
                }
                self.filled[i] = bytes.len() as u64;
            }
        }
        self.written = Some(generation);
        Ok(())
    }

    /// (host copy, the buffer it fills) for each piece of frame data, in `staging`'s order:
    /// the same buffers to fill in every slot, a host copy of each per slot.
    pub fn staging(&self) -> impl Iterator<Item = (&str, vk::Buffer, vk::Buffer)> {
        self.staging.iter().map(|(name, host, target)| (name.as_str(), host.raw, *target))
    }

    /// The command buffer to record into, and the copies to record first.
    pub fn parts(&mut self) -> (&mut Commands, Copies<'_>) {
        (&mut self.commands, Copies { staging: &self.staging, filled: &self.filled })
    }
}

/// A slot's copies from its host copies into the bound buffers.
pub struct Copies<'a> {
    staging: &'a [(String, Buffer, vk::Buffer)],
    filled: &'a [u64],
}

impl Copies<'_> {
    /// Records the copies into the bound buffers (the frame graph orders them after the
    /// previous frame's reads and before this frame's).
    pub fn record(&self, dev: &ash::Device, cmd: vk::CommandBuffer) {
        for ((_, host, target), &bytes) in self.staging.iter().zip(self.filled) {
            if bytes > 0 {
                let region = [vk::BufferCopy { src_offset: 0, dst_offset: 0, size: bytes }];
                // SAFETY: both buffers hold at least `bytes`; `cmd` is recording.
                unsafe { dev.cmd_copy_buffer(cmd, host.raw, *target, &region) };
            }
        }
    }
}
