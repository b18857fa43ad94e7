// Particle state: set 0 binding 0 in the compute shaders, PARTICLE_BINDING where the draw
// shaders say. Mirrored by `scene::particles::Particle` (std430, 32 bytes).
#ifndef PARTICLE_BINDING
#define PARTICLE_BINDING 0
#endif
struct Particle {
    vec4 position_age;   // xyz: offset from the emitter's origin; w: age in seconds
    vec4 velocity_alive; // xyz: velocity; w: 1 while alive, 0 before birth and after death
};
layout(std430, set = 0, binding = PARTICLE_BINDING) buffer Particles { Particle items[]; } b_particles;
