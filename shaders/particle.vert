#version 460
// variants: sorted=SORTED
// Particles as camera-facing quads, a four-vertex triangle strip per instance; the SORTED variant draws
// them in the order the bitonic sort left (far to near). Colour and size follow age.
#define PARTICLE_BINDING 9
#include "scene.glsl"
#include "particles.glsl"

#ifdef SORTED
struct Entry {
    float key;
    uint index;
};
layout(std430, set = 0, binding = 10) readonly buffer Order { Entry items[]; } b_order;
#endif

layout(push_constant) uniform Draw {
    vec4 origin_lifetime; // xyz: the emitter's origin, camera-relative; w: lifetime
    vec4 color_start;
    vec4 color_end;
    vec4 size;            // x: at birth, y: at death
} p_draw;

layout(location = 0) out vec2 v_uv;
layout(location = 1) out vec4 v_color;

const vec2 CORNERS[4] = vec2[](vec2(0, 0), vec2(1, 0), vec2(0, 1), vec2(1, 1));

void main() {
#ifdef SORTED
    uint index = b_order.items[gl_InstanceIndex].index;
#else
    uint index = gl_InstanceIndex;
#endif
    Particle p = b_particles.items[index];
    vec2 c = CORNERS[gl_VertexIndex];
    v_uv = vec2(c.x, 1.0 - c.y);
    if (p.velocity_alive.w <= 0.0) {
        // Not alive: a point outside the clip volume, so the quad has no area.
        gl_Position = vec4(2.0, 2.0, 2.0, 1.0);
        v_color = vec4(0.0);
        return;
    }
    float t = clamp(p.position_age.w / p_draw.origin_lifetime.w, 0.0, 1.0);
    v_color = mix(p_draw.color_start, p_draw.color_end, t);
    float size = mix(p_draw.size.x, p_draw.size.y, t);
    vec3 right = vec3(u_frame.view[0][0], u_frame.view[1][0], u_frame.view[2][0]);
    vec3 up = vec3(u_frame.view[0][1], u_frame.view[1][1], u_frame.view[2][1]);
    vec3 world = p_draw.origin_lifetime.xyz + p.position_age.xyz + (right * (c.x - 0.5) + up * (c.y - 0.5)) * size;
    gl_Position = u_frame.view_proj * vec4(world, 1.0);
}
