#version 460
// variants: procedural=PROCEDURAL
// Displacement mapping, stage 3: each new vertex moves along its interpolated normal by the
// height map, and its normal tilts by the height's surface gradient. Mirrored by
// `scene::displace` in Rust (the CPU path and the tests' reference).
#include "scene.glsl"

// Clockwise: Vulkan's tessellation domain has its origin at the upper left, which flips the
// winding relative to OpenGL, so `cw` here yields counter-clockwise (front-facing) triangles.
layout(triangles, equal_spacing, cw) in;
layout(set = 1, binding = 3) uniform sampler2D u_height;

layout(location = 0) in vec3 e_position[];
layout(location = 1) in vec3 e_normal[];
layout(location = 2) in vec2 e_uv[];
layout(location = 3) flat in uint e_instance[];

layout(location = 0) out vec3 v_position;
layout(location = 1) out vec3 v_normal;
layout(location = 2) out vec3 v_tangent;
layout(location = 3) out vec2 v_uv;
layout(location = 4) flat out uint v_material;
#ifdef PROCEDURAL
layout(location = 7) out vec3 v_object;
#endif

// Level 0 of the map's red channel. Linear filtering is done here in float from the four
// gathered texels (the sampler still applies the wrap mode): llvmpipe's own bilinear weights
// have 8 bits, which makes one-texel differences, and so normals, noisy.
float height(vec2 uv, Material m) {
    vec2 st = uv * m.displacement_uv;
    if (!m.displacement_linear) {
        return textureLod(u_height, st, 0.0).r;
    }
    vec2 size = vec2(textureSize(u_height, 0));
    vec2 f = fract(st * size - 0.5);
    // Gather order: (i0, j1), (i1, j1), (i1, j0), (i0, j0).
    vec4 g = textureGather(u_height, st, 0);
    return mix(mix(g.w, g.z, f.x), mix(g.x, g.y, f.x), f.y);
}

void main() {
    vec3 w = gl_TessCoord;
    vec3 p = e_position[0] * w.x + e_position[1] * w.y + e_position[2] * w.z;
    vec3 n = e_normal[0] * w.x + e_normal[1] * w.y + e_normal[2] * w.z;
    n = dot(n, n) > 0.0 ? normalize(n) : vec3(0.0, 1.0, 0.0);
    vec2 uv = e_uv[0] * w.x + e_uv[1] * w.y + e_uv[2] * w.z;
    Instance inst = b_instances.items[e_instance[0]];
    Material m = material_at(inst.info.x);
    float scale = m.displacement_scale;
    vec3 moved = p + n * (height(uv, m) - m.displacement_midlevel) * scale;

    // dP/du and dP/dv of the base triangle (zero where its UVs are degenerate).
    vec3 e1 = e_position[1] - e_position[0];
    vec3 e2 = e_position[2] - e_position[0];
    vec2 d1 = e_uv[1] - e_uv[0];
    vec2 d2 = e_uv[2] - e_uv[0];
    float r = d1.x * d2.y - d2.x * d1.y;
    vec3 t = vec3(0.0);
    vec3 b = vec3(0.0);
    if (abs(r) > 1e-20) {
        t = (e1 * d2.y - e2 * d1.y) / r;
        b = (e2 * d1.x - e1 * d2.x) / r;
    }
    // Central differences one texel apart, in mesh UV units.
    vec2 step = 1.0 / (vec2(textureSize(u_height, 0)) * m.displacement_uv);
    float dh_du = (height(uv + vec2(step.x, 0.0), m) - height(uv - vec2(step.x, 0.0), m)) / (2.0 * step.x);
    float dh_dv = (height(uv + vec2(0.0, step.y), m) - height(uv - vec2(0.0, step.y), m)) / (2.0 * step.y);
    vec3 tp = t - n * dot(n, t);
    vec3 bp = b - n * dot(n, b);
    vec3 r1 = cross(bp, n);
    vec3 r2 = cross(n, tp);
    float det = dot(tp, r1);
    vec3 normal = n;
    if (abs(det) > 1e-12 * length(tp) * length(bp) && !isinf(det) && !isnan(det)) {
        vec3 tilted = n - (r1 * dh_du + r2 * dh_dv) / det * scale;
        normal = dot(tilted, tilted) > 0.0 ? normalize(tilted) : n;
    }

    vec4 world = vec4(instance_point(inst, moved), 1.0);
    gl_Position = u_frame.view_proj * world;
    v_position = world.xyz;
    v_normal = instance_normal(inst, normal);
    // Ward's tangent, as forward.vert's.
    v_tangent = instance_vector(inst, cross(vec3(0.0, 1.0, 0.0), normal));
    v_uv = uv;
    v_material = inst.info.x;
#ifdef PROCEDURAL
    v_object = moved;
#endif
}
