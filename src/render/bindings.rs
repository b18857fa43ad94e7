//! The binding numbers of descriptor set 0 that shaders share, in one table: the scene's
//! (`shaders/include/scene.glsl`: frame, instances, materials, lights, shadows, environment,
//! billboards), the particles' draw, the tracers' (`tracer.glsl`, `trace.glsl`) and the ray
//! queries'. A shader declares only those it uses, and reflection checks every pipeline's
//! list against its SPIR-V, so a number written wrong here fails at pipeline creation,
//! naming the shader. Numbers only one pass's own shaders use (the particle simulation's
//! state, the wireframe's vertices) stay in that pass.

use crate::gpu::shader::Binding;

// The scene, for every rasterized pass and the tracers.
pub const FRAME: Binding = Binding::uniform(0, 0);
pub const INSTANCES: Binding = Binding::storage(0, 1);
pub const MATERIALS: Binding = Binding::storage(0, 2);
pub const LIGHTS: Binding = Binding::storage(0, 3);
pub const SHADOW_MAPS: Binding = Binding::texture(0, 4);
pub const SHADOW_MATRICES: Binding = Binding::storage(0, 5);
pub const ENVIRONMENT: Binding = Binding::texture(0, 6);
pub const BILLBOARDS: Binding = Binding::storage(0, 7);
pub const SPRITE: Binding = Binding::texture(0, 8);

// Drawing particles (`particle.vert`), beside the frame and the sprite.
pub const PARTICLES: Binding = Binding::storage(0, 9);
pub const PARTICLE_ORDER: Binding = Binding::storage(0, 10);

// The traced scene's structures (`trace.glsl`), for the tracers and the ray queries.
pub const TOP_NODES: Binding = Binding::storage(0, 11);
pub const TRACE_INSTANCES: Binding = Binding::storage(0, 12);
pub const NODES: Binding = Binding::storage(0, 13);
pub const TRIANGLES: Binding = Binding::storage(0, 14);
pub const SHADING: Binding = Binding::storage(0, 15);
pub const MESHES: Binding = Binding::storage(0, 16);
pub const GRID: Binding = Binding::storage(0, 17);

// A traced frame (`tracer.glsl`), beside the scene's materials, lights, frame and environment.
pub const TRACE_FRAME: Binding = Binding::uniform(0, 10);
pub const PIXELS: Binding = Binding::storage(0, 18);
pub const COUNTERS: Binding = Binding::storage(0, 19);
pub const SUMS: Binding = Binding::storage(0, 20);
/// Path tracing with area lights: the emitting triangles (`trace::Emitters`).
pub const EMITTERS: Binding = Binding::storage(0, 21);
/// Adaptive sampling: the samples each pixel ends with.
pub const TARGETS: Binding = Binding::storage(0, 22);

// Ray queries (`rays.comp`), beside the structures.
pub const RAYS: Binding = Binding::storage(0, 21);
pub const HITS: Binding = Binding::storage(0, 22);

#[cfg(test)]
mod tests {
    use super::*;

    const SCENE: [Binding; 9] = [FRAME, INSTANCES, MATERIALS, LIGHTS, SHADOW_MAPS, SHADOW_MATRICES, ENVIRONMENT, BILLBOARDS, SPRITE];
    const STRUCTURES: [Binding; 7] = [TOP_NODES, TRACE_INSTANCES, NODES, TRIANGLES, SHADING, MESHES, GRID];
    const TRACED_FRAME: [Binding; 6] = [TRACE_FRAME, PIXELS, COUNTERS, SUMS, EMITTERS, TARGETS];

    /// The bindings one shader may declare together: no number twice.
    #[test]
    fn bindings_a_shader_declares_together_are_distinct() {
        let shaders: [(&str, Vec<Binding>); 3] = [
            ("the tracers", [&SCENE[..], &STRUCTURES, &TRACED_FRAME].concat()),
            ("the particles' draw", [&SCENE[..], &[PARTICLES, PARTICLE_ORDER]].concat()),
            ("the ray queries", [&STRUCTURES[..], &[RAYS, HITS]].concat()),
        ];
        for (who, list) in shaders {
            let mut numbers: Vec<(u32, u32)> = list.iter().map(|b| (b.set, b.binding)).collect();
            numbers.sort();
            let n = numbers.len();
            numbers.dedup();
            assert_eq!(numbers.len(), n, "{who} use a binding number twice: {list:?}");
        }
    }
}
