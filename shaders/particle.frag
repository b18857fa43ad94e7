#version 460
// Sprite times the particle's colour, straight alpha: the pipeline's blend state makes it
// additive (src * a + dst) or over (src * a + dst * (1 - a)).
layout(set = 0, binding = 8) uniform sampler2D u_sprite;

layout(location = 0) in vec2 v_uv;
layout(location = 1) in vec4 v_color;
layout(location = 0) out vec4 o_color;

void main() {
    o_color = texture(u_sprite, v_uv) * v_color;
}
