#version 460
// The skybox: one triangle over the whole screen at the far plane, and the world direction
// through each corner (the eye is the origin of camera-relative space).
#include "scene.glsl"

layout(constant_id = 0) const uint REVERSE_Z = 1u;
layout(location = 0) out vec3 v_direction;

void main() {
    vec2 ndc = vec2((gl_VertexIndex << 1) & 2, gl_VertexIndex & 2) * 2.0 - 1.0;
    // A point on the near plane in view space, then rotated into the world.
    vec4 view = inverse(u_frame.proj) * vec4(ndc, REVERSE_Z == 1u ? 1.0 : 0.0, 1.0);
    vec3 dir = u_frame.proj[3][3] == 1.0 ? vec3(0.0, 0.0, -1.0) : view.xyz / view.w;
    v_direction = transpose(mat3(u_frame.view)) * dir;
    gl_Position = vec4(ndc, REVERSE_Z == 1u ? 0.0 : 1.0, 1.0);
}
