#version 460
#define VERTEX_SHADER
#include "transform.glsl"
#include "mesh_io.glsl"

layout(location = 0) in vec3 a_position;
layout(location = 1) in vec3 a_color;
layout(location = 2) in vec2 a_uv;

void main() {
    gl_Position = u_transform.clip_from_object * vec4(a_position, 1.0);
    v_color = a_color;
    v_uv = a_uv;
}
