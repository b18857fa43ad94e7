#version 460
#include "mesh_io.glsl"
layout(set = 0, binding = 1) uniform sampler2D u_texture;
layout(location = 0) out vec4 o_color;

void main() {
    o_color = texture(u_texture, v_uv) * vec4(v_color, 1.0);
}
