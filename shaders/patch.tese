#version 460
// variants: procedural=PROCEDURAL
// Bicubic patches, stage 3: each vertex of the cut domain evaluated on the Bezier patch,
// with its normal from the partial derivatives, n = dp/du x dp/dv. Where that vanishes (a
// row of coincident control points: the teapot's knob and bottom) the normal is the limit
// from inside the patch, 2 n(h) - n(2h) along v, else along u (Richardson). Mirrored by
// scene::patches (the CPU path, the twin the tests compare with).
#include "scene.glsl"
#include "bezier_patch.glsl"

// Clockwise: Vulkan's tessellation domain has its origin at the upper left, so `cw` here
// gives triangles counter-clockwise in (u, v), the CPU mesh's front-facing winding.
layout(quads, equal_spacing, cw) in;

layout(location = 0) in vec3 e_position[];
layout(location = 1) flat in uint e_instance[];

layout(location = 0) out vec3 v_position;
layout(location = 1) out vec3 v_normal;
layout(location = 2) out vec3 v_tangent;
layout(location = 3) out vec2 v_uv;
layout(location = 4) flat out uint v_material;
#ifdef PROCEDURAL
layout(location = 7) out vec3 v_object;
#endif

void main() {
    float u = gl_TessCoord.x;
    float v = gl_TessCoord.y;
    vec3 cp[16];
    for (int i = 0; i < 16; i++) {
        cp[i] = e_position[i];
    }
    vec3 p = patch_point(cp, u, v);
    vec3 pu = combine(cp, bernstein_derivative(u), bernstein(v));
    vec3 pv = combine(cp, bernstein(u), bernstein_derivative(v));
    vec3 normal = patch_normal(cp, u, v, pu, pv);
    Instance inst = b_instances.items[e_instance[0]];
    vec4 world = vec4(instance_point(inst, p), 1.0);
    gl_Position = u_frame.view_proj * world;
    v_position = world.xyz;
    v_normal = instance_normal(inst, normal);
    vec3 along = dot(pu, pu) > 0.0 ? pu : cross(normal, pv);
    along = dot(along, along) > 0.0 ? along : vec3(1.0, 0.0, 0.0);
    v_tangent = normalize(instance_vector(inst, along));
    v_uv = vec2(u, v);
    v_material = inst.info.x;
#ifdef PROCEDURAL
    v_object = p;
#endif
}
