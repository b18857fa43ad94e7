#version 460
// Alpha-tested billboards discard below half coverage and write depth; blended ones are
// drawn back to front without depth writes.
layout(constant_id = 0) const uint ALPHA_TEST = 1u;
layout(set = 0, binding = 8) uniform sampler2D u_sprite;
layout(push_constant) uniform Push {
    vec4 size_facing;
    vec4 color;
} p_group;

layout(location = 0) in vec2 v_uv;
layout(location = 0) out vec4 o_color;

void main() {
    vec4 texel = texture(u_sprite, v_uv) * vec4(p_group.color.rgb, 1.0);
    if (ALPHA_TEST == 1u && texel.a < 0.5) {
        discard;
    }
    o_color = ALPHA_TEST == 1u ? vec4(texel.rgb, 1.0) : texel;
}
