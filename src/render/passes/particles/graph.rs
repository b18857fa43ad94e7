//! The particle systems in the rasterizer's frame graph: the simulation (step 0) and the
//! sort (step 1) as split compute passes before the shadows, then the alpha-blended
//! (step 2) and additive (step 3) draws among the transparent ones.

use super::ParticleSystems;
use crate::error::Result;
use crate::gpu::barrier::{BufferAccess, Shaders};
use crate::render::frame_graph::{unknown_step, Declare, FramePass, Rec};
use crate::render::graph::Split;
use crate::render::passes::draws::{Raster, RasterFrame};
use crate::render::passes::{Build, Inputs};
use crate::render::plan::PassKind;
use crate::scene::ParticleBlend;

const SIMULATION: u32 = 0;
const SORT: u32 = 1;
const ALPHA: u32 = 2;
const ADDITIVE: u32 = 3;

/// The particle systems, where the scene has emitters.
pub(crate) fn make(b: &mut Build<'_>, i: &Inputs<'_>) -> Result<Option<Box<dyn FramePass<Raster>>>> {
    Ok(crate::render::passes::boxed(ParticleSystems::new(b, &i.gpu.frame)?))
}

impl FramePass<Raster> for ParticleSystems {
    fn draws(&self, kind: PassKind) -> bool {
        use PassKind::*;
        matches!(kind, ParticleSimulation | ParticleSort | ParticlesAlpha | ParticlesAdditive)
    }

    fn import(&mut self, d: &mut Declare<'_>) {
        self.handles = self.graph_buffers().into_iter().map(|(name, raw, order)| (d.import_buffer(&name, raw), order)).collect();
    }

    fn declare(&mut self, kind: PassKind, d: &mut Declare<'_>) -> Result<()> {
        let handles = &self.handles;
        let name = kind.name();
        match kind {
            PassKind::ParticleSimulation => d.node(SIMULATION, name, |u| {
                // Kept: the simulation's steps must run even in a frame that draws nothing.
                u.side_effect();
                // The first frame clears the states (a transfer), then each step reads and
                // writes them: one split pass, its steps' barriers derived.
                u.split();
                for (h, _) in handles.iter().filter(|(_, order)| !order) {
                    u.buffer(*h, BufferAccess::TransferDst).buffer(*h, BufferAccess::Storage(Shaders::Compute));
                }
            }),
            PassKind::ParticleSort => d.node(SORT, name, |u| {
                // The keys, then each bitonic stage: one dispatch a recording.
                u.split();
                for (h, order) in handles {
                    let access = if *order { BufferAccess::Storage(Shaders::Compute) } else { BufferAccess::StorageRead(Shaders::Compute) };
                    u.buffer(*h, access);
                }
            }),
            _ => {
                let step = if kind == PassKind::ParticlesAlpha { ALPHA } else { ADDITIVE };
                d.draw_in_target(step, name, |u| {
                    for (h, _) in handles {
                        u.buffer(*h, BufferAccess::StorageRead(Shaders::Vertex));
                    }
                });
            }
        }
        Ok(())
    }

    fn record(&mut self, step: u32, r: &Rec<'_>, _f: &mut RasterFrame<'_>) -> Result<Split> {
        Ok(match step {
            SIMULATION => {
                // Each frame's sort starts from its first dispatch.
                self.sort_at = 0;
                self.record_simulation(r.dev, r.cmd)
            }
            SORT => {
                // The frame's dispatches, worked out at its first.
                if self.sort_at == 0 {
                    self.sort_plan = self.sort_steps();
                }
                let mut at = self.sort_at;
                let next = self.record_sort(r.dev, r.cmd, &self.sort_plan, &mut at);
                self.sort_at = if next == Split::Done { 0 } else { at };
                next
            }
            ALPHA => {
                self.record_draws(r.dev, r.cmd, ParticleBlend::Alpha);
                Split::Done
            }
            ADDITIVE => {
                self.record_draws(r.dev, r.cmd, ParticleBlend::Additive);
                Split::Done
            }
            _ => return Err(unknown_step("particles", step)),
        })
    }
}
