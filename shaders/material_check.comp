#version 460
// Every named field of unpack_material for each given record, as floats in the order of
// Material's declaration (bools as 0 or 1), for the test of what the Rust packer's lanes
// mean (render/material_record.rs).
#include "ids.glsl"
#include "material.glsl"

layout(local_size_x = 64) in;

layout(std430, set = 0, binding = 0) readonly buffer Records { MaterialRecord items[]; } b_records;
layout(std430, set = 0, binding = 1) writeonly buffer Fields { float items[]; } b_fields;

layout(push_constant) uniform Push {
    uint count;
} pc;

// Floats written per record (Rust's FIELD_FLOATS).
const uint STRIDE = 64u;
uint g_at;

void put(float x) {
    b_fields.items[g_at++] = x;
}
void put2(vec2 x) {
    put(x.x);
    put(x.y);
}
void put3(vec3 x) {
    put2(x.xy);
    put(x.z);
}
void put_bool(bool x) {
    put(x ? 1.0 : 0.0);
}

void main() {
    uint i = gl_GlobalInvocationID.x;
    if (i >= pc.count) {
        return;
    }
    Material m = unpack_material(b_records.items[i]);
    g_at = i * STRIDE;
    put3(m.diffuse);
    put(m.opacity);
    put3(m.specular);
    put(m.shininess);
    put3(m.ambient);
    put(m.metallic);
    put3(m.emission);
    put(m.roughness);
    put2(m.ward_alpha);
    put(m.wrap);
    put_bool(m.fresnel);
    put_bool(m.double_sided);
    put2(m.diffuse_uv);
    put2(m.normal_uv);
    put2(m.bump_uv);
    put(m.bump_scale);
    put(m.normal_scale);
    put(float(m.pattern));
    put3(m.pattern_a);
    put3(m.pattern_b);
    put(m.pattern_scale);
    put(float(m.pattern_octaves));
    put(m.pattern_turbulence);
    put(float(m.environment));
    put(m.ior);
    put2(m.displacement_uv);
    put_bool(m.displacement_linear);
    put(m.displacement_scale);
    put(m.displacement_midlevel);
    put(m.tessellation);
}
