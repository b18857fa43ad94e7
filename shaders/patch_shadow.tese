#version 460
// Bicubic patches into a shadow map: the same cut as the camera's (patch.tesc sets the
// levels from the camera; culling is off for shadows, specialization constant 7), each
// vertex placed by the light's clip-from-world matrix, pushed. So a tessellated surface
// is shadowed by itself, not by another tessellation of it (which would shadow it where the
// two differ).
#include "scene.glsl"
#include "bezier_patch.glsl"

layout(quads, equal_spacing, cw) in;

layout(push_constant) uniform Push {
    mat4 light_view_proj;
} p_light;

layout(location = 0) in vec3 e_position[];
layout(location = 1) flat in uint e_instance[];

void main() {
    vec3 cp[16];
    for (int i = 0; i < 16; i++) {
        cp[i] = e_position[i];
    }
    Instance inst = b_instances.items[e_instance[0]];
    gl_Position = p_light.light_view_proj * vec4(instance_point(inst, patch_point(cp, gl_TessCoord.x, gl_TessCoord.y)), 1.0);
}
