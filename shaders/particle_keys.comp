#version 460
// Sort keys for blended particles: squared distance to the eye (the origin of
// camera-relative space), or in an orthographic view the depth along the view axis; the dead nearest of all so they sort last, and padding to the
// sort's power of two below even those.
#include "particles.glsl"

layout(local_size_x = 256) in;

struct Entry {
    float key;
    uint index;
};
layout(std430, set = 0, binding = 1) writeonly buffer Order { Entry items[]; } b_order;

layout(push_constant) uniform Keys {
    vec4 origin;  // the emitter's origin, camera-relative
    vec4 axis;    // xyz: the view direction; w: 1 for an orthographic view
    uint count;   // slots; entries past this are padding
    uint padded;
} p_keys;

void main() {
    uint i = gl_GlobalInvocationID.x;
    if (i >= p_keys.padded) {
        return;
    }
    float key = uintBitsToFloat(0xff800000u); // -infinity
    if (i < p_keys.count) {
        Particle p = b_particles.items[i];
        vec3 d = p_keys.origin.xyz + p.position_age.xyz;
        float far = p_keys.axis.w > 0.5 ? dot(d, p_keys.axis.xyz) : dot(d, d);
        key = p.velocity_alive.w > 0.0 ? far : -3.0e38;
    }
    b_order.items[i] = Entry(key, i);
}
