//! The rasterizer's particle systems as a user drives them: steps run ahead, and the GPU's
//! state read back for tests and tools.

use ash::vk;

use super::Rasterizer;
use crate::error::{Error, Result};
use crate::gpu::{Buffer, BufferDesc, BufferMemory};
use crate::render::graph::Split;
use crate::render::passes::particles::ParticleSystems;

impl Rasterizer {
    pub(super) fn read_particle_buffer(&mut self, index: usize, order: bool) -> Result<Vec<u8>> {
        let Rasterizer { frame, slots, ctx, .. } = self;
        let Some(systems) = frame.get_mut::<ParticleSystems>() else {
            return Err(Error::invalid("particles", "the scene has no particle emitters"));
        };
        let what = if order { "an alpha emitter's sort order" } else { "an emitter" };
        let size = systems
            .buffer(index, order)
            .map(|b| b.desc.size)
            .ok_or_else(|| Error::invalid(format!("particles[{index}]"), format!("is not {what}")))?;
        let desc = BufferDesc { size, usage: vk::BufferUsageFlags::TRANSFER_DST, memory: BufferMemory::Readback };
        let readback = Buffer::new(ctx.device(), desc, "particle readback")?;
        // The readback buffer is dropped on return: a timed-out copy is waited out first.
        slots.iter_mut().try_for_each(|s| s.commands.finish())?;
        slots[0].commands.run_settled(|dev, cmd| {
            // Outside the frame graph (a readback for tools), so its own barriers, one full
            // barrier after everything before and after each dispatch of the simulation and
            // the sort (the graph's states stay true for the next frame).
            use crate::gpu::barrier;
            use vk::{AccessFlags2 as A, PipelineStageFlags2 as S};
            let all = (S::ALL_COMMANDS, A::MEMORY_READ | A::MEMORY_WRITE);
            let full = || barrier::record_memory(dev, cmd, &[barrier::memory(all, all)]);
            full();
            while systems.record_simulation(dev, cmd) == Split::Again {
                full();
            }
            full();
            let (steps, mut at) = (systems.sort_steps(), 0);
            while systems.record_sort(dev, cmd, &steps, &mut at) == Split::Again {
                full();
            }
            full();
            if let Some(from) = systems.buffer(index, order) {
                ParticleSystems::record_copy(dev, cmd, from, &readback);
            }
            Ok(())
        })?;
        let bytes = readback.mapped().ok_or_else(|| Error::invalid("particle readback", "the buffer is not host-visible"))?;
        Ok(bytes.to_vec())
    }
}
