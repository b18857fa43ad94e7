#version 460
// Lines (curves, control polygons): camera-relative world points, flattened on the CPU each
// frame to the curve's pixel tolerance, with a colour each.
#include "scene.glsl"

layout(location = 0) in vec3 a_position;
layout(location = 1) in vec4 a_color;

layout(location = 0) out vec4 v_color;

void main() {
    v_color = a_color;
    gl_Position = u_frame.view_proj * vec4(a_position, 1.0);
}
