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
#include "noise.glsl"
layout(location = 7) in vec3 v_object;

// The procedural pattern's colour. The footprint comes from the varying's derivative and is
// scaled afterwards (see sample_scaled).
vec3 procedural_color(Material m) {
    float scale = m.procedural.y;
    vec3 w = fwidth(v_object) * scale;
    float t = procedural_mix(uint(m.procedural.x), v_object * scale, w, int(m.procedural.z), m.procedural.w);
    return mix(m.procedural_a.rgb, m.procedural_b.rgb, t);
}
#endif

void main() {
    Material m = b_materials.items[v_material];
    vec4 diffuse = m.diffuse_opacity;
#ifdef DIFFUSE_MAP
    diffuse *= sample_scaled(u_diffuse_map, v_uv, m.maps.xy);
#endif
#ifdef PROCEDURAL
    diffuse.rgb *= procedural_color(m);
#endif
    o_color = vec4(diffuse.rgb + m.emissive_roughness.rgb, diffuse.a);
}
