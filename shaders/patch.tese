#version 460
// variants: procedural=PROCEDURAL
// Bicubic patches, stage 3: each vertex of the cut domain evaluated on the Bezier patch,
// with its normal from the partial derivatives, n = dp/du x dp/dv. Where that vanishes (a
// row of coincident control points: the teapot's knob and bottom) the normal is the limit
// from inside the patch, 2 n(h) - n(2h) along v, else along u (Richardson). Mirrored by
// scene::patches (the CPU path, the twin the tests compare with).
#include "scene.glsl"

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

vec4 bernstein(float t) {
    float s = 1.0 - t;
    return vec4(s * s * s, 3.0 * s * s * t, 3.0 * s * t * t, t * t * t);
}

vec4 bernstein_derivative(float t) {
    float s = 1.0 - t;
    return vec4(-3.0 * s * s, 3.0 * s * s - 6.0 * s * t, 6.0 * s * t - 3.0 * t * t, 3.0 * t * t);
}

vec3 combine(vec4 bu, vec4 bv) {
    vec3 p = vec3(0.0);
    for (int i = 0; i < 4; i++) {
        vec3 row = e_position[4 * i] * bu.x + e_position[4 * i + 1] * bu.y + e_position[4 * i + 2] * bu.z + e_position[4 * i + 3] * bu.w;
        p += row * bv[i];
    }
    return p;
}

vec3 unit_cross(float u, float v) {
    vec3 n = cross(combine(bernstein_derivative(u), bernstein(v)), combine(bernstein(u), bernstein_derivative(v)));
    return dot(n, n) > 0.0 ? normalize(n) : vec3(0.0);
}

void main() {
    float u = gl_TessCoord.x;
    float v = gl_TessCoord.y;
    vec3 p = combine(bernstein(u), bernstein(v));
    vec3 pu = combine(bernstein_derivative(u), bernstein(v));
    vec3 pv = combine(bernstein(u), bernstein_derivative(v));
    vec3 n = cross(pu, pv);
    float scale = max(max(length(pu), length(pv)), 1.0);
    vec3 normal;
    if (length(n) > 1e-5 * scale * scale) {
        normal = normalize(n);
    } else {
        float h = 1.0 / 1024.0;
        float sv = v + 2.0 * h <= 1.0 ? h : -h;
        float su = u + 2.0 * h <= 1.0 ? h : -h;
        vec3 a = unit_cross(u, v + sv), b = unit_cross(u, v + 2.0 * sv);
        if (dot(a, a) == 0.0 || dot(b, b) == 0.0) {
            a = unit_cross(u + su, v);
            b = unit_cross(u + 2.0 * su, v);
        }
        if (dot(a, a) == 0.0 || dot(b, b) == 0.0) {
            a = unit_cross(u + su, v + sv);
            b = unit_cross(u + 2.0 * su, v + 2.0 * sv);
        }
        vec3 limit = 2.0 * a - b;
        normal = dot(limit, limit) > 0.0 ? normalize(limit) : vec3(0.0, 1.0, 0.0);
    }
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
