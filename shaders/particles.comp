#version 460
// One fixed step of one emitter, one thread per slot. Mirrored line by line by
// `scene::particles::step` in Rust; the tests compare the two.
#include "particles.glsl"

layout(local_size_x = 256) in;

layout(push_constant) uniform Step {
    vec4 velocity_cos;  // mean initial velocity; w: cos of the spread angle
    vec4 gravity_drag;
    vec4 timing;        // x: rate, y: lifetime, z: step, w: speed jitter
    vec4 shape;         // x: spawn radius, y: phase of the first spawn in spawn intervals
    uvec4 spawn;        // x: first spawn number (low bits), y: spawns this step, z: seed, w: capacity
    uvec4 slot;         // x: first spawn number mod capacity (exact, from the 64-bit count)
} p_step;

uint pcg(uint v) {
    uint state = v * 747796405u + 2891336453u;
    uint word = ((state >> ((state >> 28u) + 4u)) ^ state) * 277803737u;
    return (word >> 22u) ^ word;
}

float next01(inout uint s) {
    s = pcg(s);
    return float(s >> 8u) * (1.0 / 16777216.0);
}

void basis(vec3 n, out vec3 t, out vec3 b) {
    float s = n.z >= 0.0 ? 1.0 : -1.0;
    float a = -1.0 / (s + n.z);
    float c = n.x * n.y * a;
    t = vec3(1.0 + s * n.x * n.x * a, s * c, -s * n.x);
    b = vec3(c, s + n.y * n.y * a, -n.y);
}

// Exactly over h under gravity g and linear drag k (dv/dt = g - k v), so any step and any drag
// are stable and the step size costs no accuracy:
//   v' = v e^(-kh) + g G,  p' = p + v G + g (h - G) / k,  G = (1 - e^(-kh)) / k,
// with series where k h is small (k = 0 gives v + g h and p + v h + g h^2 / 2).
void integrate(inout Particle p, float h) {
    vec3 v = p.velocity_alive.xyz;
    vec3 g = p_step.gravity_drag.xyz;
    float k = p_step.gravity_drag.w;
    float kh = k * h;
    float decay = exp(-kh);
    float gain = kh < 1e-3 ? h * (1.0 - kh * (0.5 - kh / 6.0)) : (1.0 - decay) / k;
    float rest = kh < 1e-3 ? h * h * (0.5 - kh / 6.0) : (h - gain) / k;
    p.position_age.xyz += v * gain + g * rest;
    p.velocity_alive.xyz = v * decay + g * gain;
    p.position_age.w += h;
    if (p.position_age.w >= p_step.timing.y) {
        p.velocity_alive.w = 0.0;
    }
}

void main() {
    uint slot = gl_GlobalInvocationID.x;
    uint capacity = p_step.spawn.w;
    if (slot >= capacity) {
        return;
    }
    Particle p = b_particles.items[slot];
    float h = p_step.timing.z;
    uint j = (slot + capacity - p_step.slot.x) % capacity;
    if (j < p_step.spawn.y) {
        uint m = p_step.spawn.x + j;
        float born_at = (float(j) + p_step.shape.y) / p_step.timing.x;
        uint s = pcg(p_step.spawn.z ^ pcg(m));
        float cos_t = 1.0 + (p_step.velocity_cos.w - 1.0) * next01(s);
        float phi = 6.28318530717958647692 * next01(s);
        float sin_t = sqrt(max(1.0 - cos_t * cos_t, 0.0));
        float speed = length(p_step.velocity_cos.xyz);
        vec3 axis = speed > 0.0 ? p_step.velocity_cos.xyz / speed : vec3(0.0, 1.0, 0.0);
        vec3 t, b;
        basis(axis, t, b);
        vec3 dir = t * (sin_t * cos(phi)) + b * (sin_t * sin(phi)) + axis * cos_t;
        speed *= 1.0 + p_step.timing.w * (2.0 * next01(s) - 1.0);
        float r = p_step.shape.x * pow(next01(s), 1.0 / 3.0);
        float z = 2.0 * next01(s) - 1.0;
        float a = 6.28318530717958647692 * next01(s);
        float rho = sqrt(max(1.0 - z * z, 0.0));
        p.position_age = vec4(vec3(rho * cos(a), rho * sin(a), z) * r, 0.0);
        p.velocity_alive = vec4(dir * speed, 1.0);
        integrate(p, h - born_at);
    } else if (p.velocity_alive.w > 0.0) {
        integrate(p, h);
    }
    b_particles.items[slot] = p;
}
