#version 460
// variants: diffuse=DIFFUSE_MAP | procedural=PROCEDURAL
// The unlit model: the material's diffuse colour (plus emission), no lights bound at all.
#include "scene.glsl"
#include "sampling.glsl"

layout(location = 3) in vec2 v_uv;
layout(location = 4) flat in uint v_material;
layout(location = 0) out vec4 o_color;
#ifdef DIFFUSE_MAP
layout(set = 1, binding = 0) uniform sampler2D u_diffuse_map;
#endif
#ifdef PROCEDURAL
#include "procedural.glsl"
#endif

void main() {
    Material m = material_at(v_material);
    vec4 diffuse = vec4(m.diffuse, m.opacity);
#ifdef DIFFUSE_MAP
    diffuse *= sample_scaled(u_diffuse_map, v_uv, m.diffuse_uv);
#endif
#ifdef PROCEDURAL
    diffuse.rgb *= procedural_color(m);
#endif
    o_color = vec4(diffuse.rgb + m.emission, diffuse.a);
}
