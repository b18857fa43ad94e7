//! Particle systems on the GPU: state buffers simulated in fixed steps by a compute shader,
//! blended emitters sorted back to front by a bitonic sort, all drawn as textured quads.
//! Built only for scenes with emitters; the sort only when one of them blends with alpha.

use ash::vk;
use glam::DVec3;

mod graph;
pub(crate) use graph::make;
mod sort;

use sort::KeysPush;

use super::sprite;
use super::Build;
use crate::error::{Error, Result};
use crate::gpu::barrier;
use crate::gpu::descriptor::{DescriptorSets, Resource};
use crate::gpu::shader::{self, Binding, ParticleVert};
use crate::gpu::{Blend, Buffer, BufferDesc, BufferMemory, ComputeDesc, CullMode, GraphicsDesc, Image, Pipeline, Sampler};
use crate::render::bindings::{self, PARTICLES, PARTICLE_ORDER};
use crate::render::graph::{BufferHandle, Split};
use crate::scene::particles::{self, Emitter, Particle, ParticleBlend};
use crate::scene::Scene;

const STATE: Binding = Binding::storage(0, 0);
const ORDER: Binding = Binding::storage(0, 1);
const GROUP: u32 = 256;

/// `particles.comp`'s push constants.
#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct StepPush {
    velocity_cos: [f32; 4],
    gravity_drag: [f32; 4],
    timing: [f32; 4],
    shape: [f32; 4],
    spawn: [u32; 4],
    slot: [u32; 4],
}

/// `particle.vert`'s push constants.
#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct DrawPush {
    origin_lifetime: [f32; 4],
    color_start: [f32; 4],
    color_end: [f32; 4],
    size: [f32; 4],
}

struct EmitterGpu {
    state: Buffer,
    /// (key, index) pairs, a power of two of them; only for alpha-blended emitters.
    order: Option<Buffer>,
    simulate_sets: DescriptorSets,
    sort_sets: Option<(DescriptorSets, DescriptorSets)>,
    draw_sets: DescriptorSets,
    _sprite: Image,
    _sampler: Sampler,
    emitter: Emitter,
}

impl EmitterGpu {
    fn padded(&self) -> u32 {
        self.emitter.capacity.next_power_of_two()
    }
}

/// One dispatch of the particle sort: the emitter, and its bitonic stage (k, j) or its keys.
pub type SortStep = (usize, Option<[u32; 2]>);

/// Field order is drop order: descriptor sets and buffers before the pipelines' layouts.
pub struct ParticleSystems {
    emitters: Vec<EmitterGpu>,
    simulate: Pipeline,
    sort: Option<(Pipeline, Pipeline)>,
    /// Additive, then alpha-blended (sorted) draw pipelines, each only if an emitter uses it.
    draw: [Option<Pipeline>; 2],
    step: f64,
    /// Steps recorded so far, and the step the next frame shows.
    simulated: u64,
    pub wanted: u64,
    fresh: bool,
    /// The eye of the last frame, for sorting again when the state is read back.
    pub last_eye: DVec3,
    /// The view axis of the last frame's orthographic camera (`None` in perspective).
    pub last_axis: Option<DVec3>,
    /// The state buffers and sort orders (`true`) as the frame graph knows them.
    handles: Vec<(BufferHandle, bool)>,
    /// The sort's next dispatch in this recording, and the frame's dispatches.
    sort_at: usize,
    sort_plan: Vec<SortStep>,
}

fn blend_index(b: ParticleBlend) -> usize {
    (b == ParticleBlend::Alpha) as usize
}

impl ParticleSystems {
    pub fn new(b: &mut Build<'_>, frame: &Buffer) -> Result<Option<ParticleSystems>> {
        let (ctx, scene, target) = (b.ctx, b.scene, &b.target);
        let (commands, stats) = (&mut *b.commands, &mut *b.stats);
        if scene.particles.is_empty() {
            return Ok(None);
        }
        let dev = ctx.device();
        let simulate = Pipeline::compute(
            dev,
            &ComputeDesc {
                name: "particles simulate",
                shader: shader::PARTICLES_COMP,
                bindings: &[STATE],
                push_constant_size: std::mem::size_of::<StepPush>() as u32,
                specialization: &[],
            },
        )?;
        stats.pipelines.push(format!("particles simulate ({})", shader::PARTICLES_COMP));
        let sorted = scene.particles.iter().any(|e| e.blend == ParticleBlend::Alpha);
        let sort = if sorted {
            let keys = Pipeline::compute(
                dev,
                &ComputeDesc {
                    name: "particle keys",
                    shader: shader::PARTICLE_KEYS_COMP,
                    bindings: &[STATE, ORDER],
                    push_constant_size: std::mem::size_of::<KeysPush>() as u32,
                    specialization: &[],
                },
            )?;
            let bitonic = Pipeline::compute(
                dev,
                &ComputeDesc {
                    name: "bitonic sort",
                    shader: shader::BITONIC_COMP,
                    bindings: &[ORDER],
                    push_constant_size: 12,
                    specialization: &[],
                },
            )?;
            stats.pipelines.push(format!("particle sort ({}, {})", shader::PARTICLE_KEYS_COMP, shader::BITONIC_COMP));
            Some((keys, bitonic))
        } else {
            None
        };
        let mut draw: [Option<Pipeline>; 2] = [None, None];
        for blend in [ParticleBlend::Additive, ParticleBlend::Alpha] {
            if !scene.particles.iter().any(|e| e.blend == blend) {
                continue;
            }
            let alpha = blend == ParticleBlend::Alpha;
            let name = if alpha { "particles+alpha" } else { "particles+additive" };
            let vertex = ParticleVert { sorted: alpha }.shader();
            let mut bindings = vec![bindings::FRAME, bindings::SPRITE, PARTICLES];
            if alpha {
                bindings.push(PARTICLE_ORDER);
            }
            let pipeline = Pipeline::graphics(
                dev,
                &GraphicsDesc {
                    fragment: Some(shader::PARTICLE_FRAG),
                    color_format: Some(target.color),
                    depth_format: Some(target.depth),
                    samples: target.samples,
                    cull: CullMode::None,
                    // Tested against the scene, never written: particles do not hide each other.
                    depth: target.depth_test(false),
                    blend: if alpha { Blend::Alpha } else { Blend::Additive },
                    bindings: &bindings,
                    push_constant_size: std::mem::size_of::<DrawPush>() as u32,
                    // Four vertices a quad instead of six: a third fewer vertex shader runs.
                    strip: true,
                    ..GraphicsDesc::new(name, vertex)
                },
            )?;
            stats.pipelines.push(format!("{name} ({vertex} + {})", shader::PARTICLE_FRAG));
            draw[blend_index(blend)] = Some(pipeline);
        }

        let mut emitters = Vec::new();
        for (i, e) in scene.particles.iter().enumerate() {
            let name = format!("particles[{i}]");
            let size = e.capacity as u64 * std::mem::size_of::<Particle>() as u64;
            let usage = vk::BufferUsageFlags::STORAGE_BUFFER | vk::BufferUsageFlags::TRANSFER_DST | vk::BufferUsageFlags::TRANSFER_SRC;
            let state = Buffer::new(dev, BufferDesc { size, usage, memory: BufferMemory::Device }, &format!("{name} state"))?;
            stats.resources.push((format!("{name} state, {} particles", e.capacity), size));
            let order = if e.blend == ParticleBlend::Alpha {
                let n = e.capacity.next_power_of_two() as u64;
                let b = Buffer::new(
                    dev,
                    BufferDesc {
                        size: n * 8,
                        usage: vk::BufferUsageFlags::STORAGE_BUFFER | vk::BufferUsageFlags::TRANSFER_SRC,
                        memory: BufferMemory::Device,
                    },
                    &format!("{name} sort order"),
                )?;
                stats.resources.push((format!("{name} sort order, {n} entries"), n * 8));
                Some(b)
            } else {
                None
            };
            let (sprite, sampler) = sprite::upload(ctx, commands, &e.texture, &name, stats)?;

            let simulate_sets = simulate.set0(&name)?;
            simulate_sets.write(0, &[(0, Resource::Storage(&state))])?;
            let sort_sets = match (&sort, &order) {
                (Some((keys, bitonic)), Some(order)) => {
                    let k = keys.set0(&format!("{name} keys"))?;
                    k.write(0, &[(0, Resource::Storage(&state)), (1, Resource::Storage(order))])?;
                    let b = bitonic.set0(&format!("{name} sort"))?;
                    b.write(0, &[(1, Resource::Storage(order))])?;
                    Some((k, b))
                }
                _ => None,
            };
            let pipeline = draw[blend_index(e.blend)].as_ref().ok_or_else(|| Error::invalid(&name, "no draw pipeline"))?;
            let draw_sets = pipeline.set0(&name)?;
            let mut writes = vec![(0, Resource::Uniform(frame)), (8, Resource::Texture(&sprite, &sampler)), (9, Resource::Storage(&state))];
            if let Some(o) = &order {
                writes.push((10, Resource::Storage(o)));
            }
            draw_sets.write(0, &writes)?;
            emitters.push(EmitterGpu {
                state,
                order,
                simulate_sets,
                sort_sets,
                draw_sets,
                _sprite: sprite,
                _sampler: sampler,
                emitter: e.clone(),
            });
        }
        Ok(Some(ParticleSystems {
            emitters,
            simulate,
            sort,
            draw,
            step: scene.simulation.step,
            simulated: 0,
            wanted: scene.simulation.frames,
            fresh: true,
            last_eye: scene.camera.eye,
            last_axis: None,
            handles: Vec::new(),
            sort_at: 0,
            sort_plan: Vec::new(),
        }))
    }

    /// Whether `scene` has the emitters these systems were built for, setting for setting.
    pub fn matches(&self, scene: &Scene) -> bool {
        scene.particles.len() == self.emitters.len() && scene.particles.iter().zip(&self.emitters).all(|(a, b)| a.same_as(&b.emitter))
    }

    /// Simulation steps the next frame runs.
    pub fn steps_due(&self) -> u64 {
        self.wanted.saturating_sub(self.simulated)
    }

    /// Records the simulation's next dispatches: the states cleared (the first frame), then
    /// one step of every emitter a call, up to `wanted`. The pass is split: the graph puts
    /// the barriers between the calls.
    pub fn record_simulation(&mut self, dev: &ash::Device, cmd: vk::CommandBuffer) -> Split {
        if self.fresh {
            for e in &self.emitters {
                // SAFETY: the buffer was made with TRANSFER_DST; `cmd` is recording.
                unsafe { dev.cmd_fill_buffer(cmd, e.state.raw, 0, vk::WHOLE_SIZE, 0) };
            }
            self.fresh = false;
        } else if self.simulated < self.wanted {
            let f = self.simulated;
            for e in &self.emitters {
                let x = &e.emitter;
                let sp = particles::spawns(x.rate, self.step, f);
                let push = StepPush {
                    velocity_cos: x.velocity.extend(x.cos_spread).to_array(),
                    gravity_drag: x.gravity.extend(x.drag).to_array(),
                    timing: [x.rate as f32, x.lifetime, self.step as f32, x.speed_jitter],
                    shape: [x.radius, sp.phase, 0.0, 0.0],
                    spawn: [sp.first as u32, sp.count, x.seed, x.capacity],
                    slot: [(sp.first % x.capacity as u64) as u32, 0, 0, 0],
                };
                self.simulate.bind(dev, cmd, e.simulate_sets.raw(0));
                // SAFETY: the layout has a compute push range of this size.
                unsafe {
                    dev.cmd_push_constants(cmd, self.simulate.layout, vk::ShaderStageFlags::COMPUTE, 0, bytemuck::bytes_of(&push));
                    dev.cmd_dispatch(cmd, x.capacity.div_ceil(GROUP), 1, 1);
                }
            }
            self.simulated += 1;
        }
        if self.simulated < self.wanted {
            Split::Again
        } else {
            Split::Done
        }
    }

    /// Every emitter's state buffer, and each alpha emitter's sort order, by name: what the
    /// frame graph orders the simulation, the sort and the draws by.
    pub fn graph_buffers(&self) -> Vec<(String, vk::Buffer, bool)> {
        let mut out = Vec::new();
        for (i, e) in self.emitters.iter().enumerate() {
            out.push((format!("particles[{i}] state"), e.state.raw, false));
            if let Some(o) = &e.order {
                out.push((format!("particles[{i}] order"), o.raw, true));
            }
        }
        out
    }

    /// The eye (and orthographic axis) this frame sorts and draws for.
    pub fn set_view(&mut self, eye: DVec3, ortho_axis: Option<DVec3>) {
        self.last_eye = eye;
        self.last_axis = ortho_axis;
    }

    /// Draws the emitters of one blend mode inside the target's scope: alpha-blended ones
    /// far to near by their origins; additive ones in any order (the sum does not care).
    pub fn record_draws(&self, dev: &ash::Device, cmd: vk::CommandBuffer, blend: ParticleBlend) {
        let eye = self.last_eye;
        let mut order: Vec<&EmitterGpu> = self.emitters.iter().filter(|e| e.emitter.blend == blend).collect();
        let rel = |e: &EmitterGpu| e.emitter.origin - eye;
        let dist = |e: &EmitterGpu| self.last_axis.map_or_else(|| rel(e).length_squared(), |a| rel(e).dot(a));
        order.sort_by(|a, b| dist(b).total_cmp(&dist(a)));
        for e in order {
            let Some(pipeline) = &self.draw[blend_index(e.emitter.blend)] else { continue };
            let x = &e.emitter;
            let o = (x.origin - eye).as_vec3();
            let push = DrawPush {
                origin_lifetime: o.extend(x.lifetime).to_array(),
                color_start: x.color_start,
                color_end: x.color_end,
                size: [x.size_start, x.size_end, 0.0, 0.0],
            };
            pipeline.bind(dev, cmd, e.draw_sets.raw(0));
            // SAFETY: inside the forward pass; the layout has a 64-byte vertex push range.
            unsafe {
                dev.cmd_push_constants(cmd, pipeline.layout, vk::ShaderStageFlags::VERTEX, 0, bytemuck::bytes_of(&push));
                dev.cmd_draw(cmd, 4, x.capacity, 0, 0);
            }
        }
    }

    /// Emitter `index`'s state buffer, or its sort order (`order`; alpha emitters only).
    pub fn buffer(&self, index: usize, order: bool) -> Option<&Buffer> {
        let e = self.emitters.get(index)?;
        if order {
            e.order.as_ref()
        } else {
            Some(&e.state)
        }
    }

    /// Records a copy of `from` (one of `buffer`'s) into `into`, a readback buffer.
    pub fn record_copy(dev: &ash::Device, cmd: vk::CommandBuffer, from: &Buffer, into: &Buffer) {
        use vk::{AccessFlags2 as A, PipelineStageFlags2 as S};
        barrier::record_memory(
            dev,
            cmd,
            &[barrier::memory((S::COMPUTE_SHADER, A::SHADER_STORAGE_WRITE), (S::ALL_TRANSFER, A::TRANSFER_READ))],
        );
        let region = vk::BufferCopy { src_offset: 0, dst_offset: 0, size: from.desc.size };
        // SAFETY: both buffers hold at least `size` bytes and have the transfer usages.
        unsafe { dev.cmd_copy_buffer(cmd, from.raw, into.raw, &[region]) };
        barrier::record(dev, cmd, &[], &[barrier::transfer_to_host(into.raw)]);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::gpu::shader::Shader;
    use crate::gpu::struct_layout::{rust_fields, struct_layout};

    /// The push-constant blocks of the particle shaders, member by member, from the SPIR-V.
    #[test]
    fn the_push_constants_match_their_spirv_layout() {
        let check = |shader: Shader, block: &str, (fields, size): (Vec<(&str, usize, usize)>, usize)| {
            let layout = struct_layout(shader.spirv(), block).unwrap_or_else(|e| panic!("{shader}: {e}"));
            layout.check(&format!("{block} in {shader}"), &fields, size).unwrap_or_else(|e| panic!("{e}"));
        };
        check(shader::PARTICLES_COMP, "Step", rust_fields!(StepPush { velocity_cos, gravity_drag, timing, shape, spawn, slot }));
        check(shader::PARTICLE_KEYS_COMP, "Keys", rust_fields!(KeysPush { origin, axis, count, padded }));
        check(ParticleVert::default().shader(), "Draw", rust_fields!(DrawPush { origin_lifetime, color_start, color_end, size }));
    }
}
