// A material: its GPU record (std430, packed by src/render/material_record.rs, one per
// scene material) and the named fields every shader reads, from unpack_material. Shaders
// read a record only through unpack_material (scene.glsl's material_at), so what a lane
// holds is said here and in the Rust packer, nowhere else. Needs ids.glsl.
#ifndef MATERIAL_GLSL
#define MATERIAL_GLSL

struct MaterialRecord {
    vec3 diffuse;
    float opacity;
    vec3 specular;
    float shininess;
    vec3 ambient;
    float metallic;
    vec3 emission;
    float roughness;
    vec2 ward_alpha;
    float wrap;
    uint flags;           // MATERIAL_FRESNEL | MATERIAL_DOUBLE_SIDED | MATERIAL_DISPLACEMENT_LINEAR
    vec2 diffuse_uv;      // each map's UV scale
    vec2 normal_uv;
    vec2 bump_uv;
    float bump_scale;
    float normal_scale;
    vec3 pattern_a;       // the procedural pattern's two colours
    uint pattern;         // PROC_*, 0: none
    vec3 pattern_b;
    float pattern_scale;
    uint pattern_octaves;
    float pattern_turbulence;
    uint environment;     // ENV_*
    float ior;
    vec2 displacement_uv;
    float displacement_scale;
    float displacement_midlevel;
    float tessellation;
    uint spare[3];
};

struct Material {
    vec3 diffuse;
    float opacity;
    vec3 specular;
    float shininess;
    vec3 ambient;
    float metallic;
    vec3 emission;
    float roughness;
    vec2 ward_alpha;      // Ward's alpha along the tangent and the bitangent
    float wrap;
    bool fresnel;         // highlights weighted by Fresnel-Schlick from the specular colour
    bool double_sided;    // emits on both sides
    vec2 diffuse_uv;
    vec2 normal_uv;
    vec2 bump_uv;
    float bump_scale;
    float normal_scale;
    uint pattern;
    vec3 pattern_a;
    vec3 pattern_b;
    float pattern_scale;
    int pattern_octaves;
    float pattern_turbulence;
    uint environment;
    float ior;
    vec2 displacement_uv;
    bool displacement_linear; // the height map filtered linearly (in float, by displace.tese)
    float displacement_scale;
    float displacement_midlevel;
    float tessellation;   // the uniform tessellation level of displaced meshes
};

Material unpack_material(MaterialRecord r) {
    Material m;
    m.diffuse = r.diffuse;
    m.opacity = r.opacity;
    m.specular = r.specular;
    m.shininess = r.shininess;
    m.ambient = r.ambient;
    m.metallic = r.metallic;
    m.emission = r.emission;
    m.roughness = r.roughness;
    m.ward_alpha = r.ward_alpha;
    m.wrap = r.wrap;
    m.fresnel = (r.flags & MATERIAL_FRESNEL) != 0u;
    m.double_sided = (r.flags & MATERIAL_DOUBLE_SIDED) != 0u;
    m.diffuse_uv = r.diffuse_uv;
    m.normal_uv = r.normal_uv;
    m.bump_uv = r.bump_uv;
    m.bump_scale = r.bump_scale;
    m.normal_scale = r.normal_scale;
    m.pattern = r.pattern;
    m.pattern_a = r.pattern_a;
    m.pattern_b = r.pattern_b;
    m.pattern_scale = r.pattern_scale;
    m.pattern_octaves = int(r.pattern_octaves);
    m.pattern_turbulence = r.pattern_turbulence;
    m.environment = r.environment;
    m.ior = r.ior;
    m.displacement_uv = r.displacement_uv;
    m.displacement_linear = (r.flags & MATERIAL_DISPLACEMENT_LINEAR) != 0u;
    m.displacement_scale = r.displacement_scale;
    m.displacement_midlevel = r.displacement_midlevel;
    m.tessellation = r.tessellation;
    return m;
}

#endif
