#version 460
// The unlit model: the material's diffuse colour (plus emission), no lights bound at all.
#include "scene.glsl"

layout(location = 4) flat in uint v_material;
layout(location = 0) out vec4 o_color;

void main() {
    Material m = b_materials.items[v_material];
    o_color = vec4(m.diffuse_opacity.rgb + m.emissive_roughness.rgb, m.diffuse_opacity.a);
}
