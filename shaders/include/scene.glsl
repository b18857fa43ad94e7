// Scene bindings, set 0. Mirrored by src/render/gpu_types.rs (std140 / std430; the Rust
// side asserts its sizes). Positions are camera-relative world space: the eye is the origin.

const uint LIGHT_DIRECTIONAL = 1u;
const uint LIGHT_POINT = 2u;
const uint LIGHT_SPOT = 3u;

layout(set = 0, binding = 0) uniform Frame {
    mat4 view;        // rotation only
    mat4 proj;
    mat4 view_proj;
    vec4 ambient;     // sum of ambient lights, linear RGB
    uvec4 counts;     // x: lights in the light buffer
    vec4 camera;      // orthographic: xyz the world view direction, w 1; perspective: 0
} u_frame;

// The unit vector from a camera-relative point towards the viewer (V of the shading
// models): towards the eye in perspective; in an orthographic view every ray is parallel,
// so it is the constant reverse view direction, wherever the eye sits along the axis.
vec3 view_vector(vec3 p) {
    return u_frame.camera.w > 0.5 ? -u_frame.camera.xyz : normalize(-p);
}

struct Instance {
    mat4 model;       // object to camera-relative world
    mat4 normal;      // inverse transpose of model's 3x3, in a mat4 for alignment
    uvec4 info;       // x: material index
};
layout(std430, set = 0, binding = 1) readonly buffer Instances { Instance items[]; } b_instances;

struct Material {
    vec4 diffuse_opacity;
    vec4 specular_shininess;
    vec4 ambient_metallic;
    vec4 emissive_roughness;
    vec4 params;      // x: wrap, y: alpha_x, z: alpha_y, w: fresnel (0 or 1)
    vec4 maps;        // xy: diffuse map uv scale, z: bump scale, w: normal scale
    vec4 map_scales;  // xy: normal map uv scale, zw: bump map uv scale
    vec4 procedural;  // x: kind (0 none), y: scale, z: octaves, w: turbulence
    vec4 procedural_a;
    vec4 procedural_b;
    vec4 environment; // x: mode (0 none, 1 reflect, 2 refract, 3 fresnel), y: ior
    vec4 displacement; // x: scale, y: midlevel, z: tessellation level
    vec4 displacement_uv; // xy: displacement map uv scale, z: 1 for linear filtering
};
layout(std430, set = 0, binding = 2) readonly buffer Materials { Material items[]; } b_materials;

