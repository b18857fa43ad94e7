#version 460
// Displacement mapping, stage 2: one patch per base triangle, every edge and the inside cut
// at the material's level (the same on shared edges, so no cracks), clamped to the device.
#include "scene.glsl"

layout(vertices = 3) out;
layout(constant_id = 1) const uint MAX_LEVEL = 64u;

layout(location = 0) in vec3 c_position[];
layout(location = 1) in vec3 c_normal[];
layout(location = 2) in vec2 c_uv[];
layout(location = 3) flat in uint c_instance[];

layout(location = 0) out vec3 e_position[];
layout(location = 1) out vec3 e_normal[];
layout(location = 2) out vec2 e_uv[];
layout(location = 3) flat out uint e_instance[];

void main() {
    e_position[gl_InvocationID] = c_position[gl_InvocationID];
    e_normal[gl_InvocationID] = c_normal[gl_InvocationID];
    e_uv[gl_InvocationID] = c_uv[gl_InvocationID];
    e_instance[gl_InvocationID] = c_instance[gl_InvocationID];
    if (gl_InvocationID == 0) {
        Material m = material_at(b_instances.items[c_instance[0]].info.x);
        float level = clamp(m.tessellation, 1.0, float(MAX_LEVEL));
        gl_TessLevelOuter[0] = level;
        gl_TessLevelOuter[1] = level;
        gl_TessLevelOuter[2] = level;
        gl_TessLevelInner[0] = level;
    }
}
