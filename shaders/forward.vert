#version 460
// variants: gouraud=GOURAUD | tangents=TANGENTS | procedural=PROCEDURAL
// Meshes with per-instance transforms. The GOURAUD variant lights each vertex (the Phong
// model) and passes the colour on; the others pass what the fragment shader needs.
#include "scene.glsl"
#ifdef GOURAUD
#include "lights.glsl"
// Gouraud lights per vertex and takes no shadows.
float shadow_at(int layer, vec3 p) {
    return 1.0;
}
#endif

// The pipeline's shading model (the same specialization constant as the fragment shader's):
// only Ward's anisotropy needs the tangent below.
layout(constant_id = 0) const uint VERTEX_MODEL = 4u;

layout(location = 0) in vec3 a_position;
layout(location = 1) in vec3 a_normal;
layout(location = 2) in vec2 a_uv;
#ifdef TANGENTS
// MikkTSpace tangent and handedness, from a second vertex buffer (only for normal maps).
layout(location = 3) in vec4 a_tangent;
layout(location = 6) out float v_handedness;
#endif

layout(location = 0) out vec3 v_position;
layout(location = 1) out vec3 v_normal;
layout(location = 2) out vec3 v_tangent;
layout(location = 3) out vec2 v_uv;
layout(location = 4) flat out uint v_material;
#ifdef GOURAUD
layout(location = 5) out vec4 v_color;
#endif
#ifdef PROCEDURAL
// Object-space position: procedural textures stick to the object as it moves.
layout(location = 7) out vec3 v_object;
#endif

// The instance, as per-instance vertex data (gpu_types::with_instances): the vertex input
// stage fetches it once per instance.
layout(location = 8) in vec4 i_row0;
layout(location = 9) in vec4 i_row1;
layout(location = 10) in vec4 i_row2;
layout(location = 11) in uvec4 i_info;

void main() {
    Instance inst;
    inst.rows[0] = i_row0;
    inst.rows[1] = i_row1;
    inst.rows[2] = i_row2;
    inst.info = i_info;
    vec4 world = vec4(instance_point(inst, a_position), 1.0);
    gl_Position = u_frame.view_proj * world;
    v_position = world.xyz;
    v_normal = instance_normal(inst, a_normal);
    v_tangent = vec3(0.0);
    if (VERTEX_MODEL == MODEL_WARD) {
        // Ward's anisotropy runs around the object's y axis: y x n. Linear in n and left
        // unnormalized, so that interpolated it is y x (the interpolated normal), the ray
        // tracer's tangent (tracer.glsl); zero at the poles, where any frame is taken.
        v_tangent = instance_vector(inst, cross(vec3(0.0, 1.0, 0.0), a_normal));
    }
#ifdef TANGENTS
    v_tangent = instance_vector(inst, a_tangent.xyz);
    // A mirroring transform flips the bitangent too.
    v_handedness = a_tangent.w * (instance_mirrors(inst) ? -1.0 : 1.0);
#endif
    v_uv = a_uv;
    v_material = inst.info.x;
#ifdef PROCEDURAL
    v_object = a_position;
#endif
#ifdef GOURAUD
    Material m = material_at(inst.info.x);
    vec3 n = v_normal;
    vec3 v = view_vector(world.xyz);
    vec3 color = ambient_and_emissive(m) + reflected_light(MODEL_GOURAUD, m, world.xyz, n, v_tangent, v);
    v_color = vec4(color, m.opacity);
#endif
}
