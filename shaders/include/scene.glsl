// Scene bindings, set 0. Mirrored by src/render/gpu_types.rs (std140 / std430; the Rust
// side asserts its sizes). Positions are camera-relative world space: the eye is the origin.

#include "ids.glsl"

layout(set = 0, binding = 0) uniform Frame {
    mat4 view;        // rotation only
    mat4 proj;
    mat4 view_proj;
    vec4 ambient;     // sum of ambient lights, linear RGB
    vec4 camera;      // orthographic: xyz the world view direction, w 1; perspective: 0
    vec4 tessellation; // patches: x target_px (0: each mesh's uniform level), y max level, zw viewport size
    vec4 tessellation_flags; // x: 1 to cull patches outside the view volume
} u_frame;

// The unit vector from a camera-relative point towards the viewer (V of the shading
// models): towards the eye in perspective; in an orthographic view every ray is parallel,
// so it is the constant reverse view direction, wherever the eye sits along the axis.
vec3 view_vector(vec3 p) {
    return u_frame.camera.w > 0.5 ? -u_frame.camera.xyz : normalize(-p);
}

// An instance's placement: the rows of its 3x4 object-to-camera-relative-world matrix. The
// normal matrix is derived from it (below), so an instance is 64 bytes, not 144.
struct Instance {
    vec4 rows[3];
    uvec4 info;       // x: material index
};
layout(std430, set = 0, binding = 1) readonly buffer Instances { Instance items[]; } b_instances;

#include "material.glsl"
layout(std430, set = 0, binding = 2) readonly buffer Materials { MaterialRecord items[]; } b_materials;

// Material `index` of the scene's table, unpacked into named fields.
Material material_at(uint index) {
    return unpack_material(b_materials.items[index]);
}


vec3 instance_point(Instance inst, vec3 p) {
    vec4 q = vec4(p, 1.0);
    return vec3(dot(inst.rows[0], q), dot(inst.rows[1], q), dot(inst.rows[2], q));
}

vec3 instance_vector(Instance inst, vec3 v) {
    return vec3(dot(inst.rows[0].xyz, v), dot(inst.rows[1].xyz, v), dot(inst.rows[2].xyz, v));
}

// The transformed unit normal. The inverse transpose of the linear part M is cof(M) / det(M),
// and cof(M)'s columns are cross products of M's columns; the normalization drops |det|, and
// its sign keeps normals of mirroring transforms outward. Exact for non-uniform scale, and
// three cross products per vertex instead of a second matrix per instance. (The scene refuses
// singular transforms, so cof(M) n is not zero for a non-zero n.)
vec3 instance_normal(Instance inst, vec3 n) {
    vec3 c0 = vec3(inst.rows[0].x, inst.rows[1].x, inst.rows[2].x);
    vec3 c1 = vec3(inst.rows[0].y, inst.rows[1].y, inst.rows[2].y);
    vec3 c2 = vec3(inst.rows[0].z, inst.rows[1].z, inst.rows[2].z);
    vec3 k0 = cross(c1, c2);
    vec3 m = mat3(k0, cross(c2, c0), cross(c0, c1)) * n;
    m = dot(c0, k0) < 0.0 ? -m : m;
    return dot(m, m) > 0.0 ? normalize(m) : n;
}

// Whether the instance's transform mirrors (negative determinant).
bool instance_mirrors(Instance inst) {
    vec3 c0 = vec3(inst.rows[0].x, inst.rows[1].x, inst.rows[2].x);
    vec3 c1 = vec3(inst.rows[0].y, inst.rows[1].y, inst.rows[2].y);
    vec3 c2 = vec3(inst.rows[0].z, inst.rows[1].z, inst.rows[2].z);
    return dot(c0, cross(c1, c2)) < 0.0;
}
