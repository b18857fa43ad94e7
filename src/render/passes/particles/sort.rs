//! The back-to-front sort of alpha-blended emitters: each emitter's keys (distance from
//! this frame's eye, or depth along the axis of an orthographic view), then the bitonic
//! stages over them, one dispatch a recording of a split pass, so that the graph puts the
//! barriers between them.

use ash::vk;

use super::{ParticleSystems, SortStep, GROUP};
use crate::render::graph::Split;

/// `particle_keys.comp`'s push constants.
#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
pub(super) struct KeysPush {
    pub(super) origin: [f32; 4],
    /// xyz: the view direction; w: 1 for an orthographic view (sort by depth, not distance).
    pub(super) axis: [f32; 4],
    pub(super) count: u32,
    pub(super) padded: u32,
}

impl ParticleSystems {
    /// The sort's dispatches this frame, in order: for each alpha emitter, its keys (`None`)
    /// and then its bitonic stages (k, j).
    pub fn sort_steps(&self) -> Vec<SortStep> {
        let mut steps = Vec::new();
        if self.sort.is_none() {
            return steps;
        }
        for (i, e) in self.emitters.iter().enumerate() {
            if e.sort_sets.is_none() || e.order.is_none() {
                continue;
            }
            let n = e.padded();
            steps.push((i, None));
            let mut k = 2;
            while k <= n {
                let mut j = k / 2;
                while j > 0 {
                    steps.push((i, Some([k, j])));
                    j /= 2;
                }
                k *= 2;
            }
        }
        steps
    }

    /// Records dispatch `*at` of `steps` (`sort_steps`), the sort of every alpha-blended
    /// emitter for this frame's eye (depth along the axis in an orthographic view): the keys,
    /// then the bitonic stages, one a call. The pass is split: the graph puts the barriers
    /// between the calls.
    pub fn record_sort(&self, dev: &ash::Device, cmd: vk::CommandBuffer, steps: &[SortStep], at: &mut usize) -> Split {
        let (Some(&(i, stage)), Some((keys, bitonic))) = (steps.get(*at), &self.sort) else { return Split::Done };
        let e = &self.emitters[i];
        let Some((key_sets, sort_sets)) = &e.sort_sets else { return Split::Done };
        let n = e.padded();
        match stage {
            None => {
                let origin = (e.emitter.origin - self.last_eye).as_vec3();
                let axis = self.last_axis.map_or([0.0; 4], |a| a.as_vec3().extend(1.0).to_array());
                let push = KeysPush { origin: origin.extend(0.0).to_array(), axis, count: e.emitter.capacity, padded: n };
                keys.bind(dev, cmd, key_sets.raw(0));
                // SAFETY: the keys layout has a compute push range of KeysPush's size.
                unsafe {
                    dev.cmd_push_constants(cmd, keys.layout, vk::ShaderStageFlags::COMPUTE, 0, bytemuck::bytes_of(&push));
                    dev.cmd_dispatch(cmd, n.div_ceil(GROUP), 1, 1);
                }
            }
            Some([k, j]) => {
                // Bound once an emitter, after its keys (barriers keep the binding).
                if *at == 0 || steps[*at - 1].1.is_none() {
                    bitonic.bind(dev, cmd, sort_sets.raw(0));
                }
                // SAFETY: the sort layout has a 12-byte compute push range.
                unsafe {
                    dev.cmd_push_constants(cmd, bitonic.layout, vk::ShaderStageFlags::COMPUTE, 0, bytemuck::cast_slice(&[k, j, n]));
                    dev.cmd_dispatch(cmd, n.div_ceil(GROUP), 1, 1);
                }
            }
        }
        *at += 1;
        if *at < steps.len() {
            Split::Again
        } else {
            Split::Done
        }
    }
}
