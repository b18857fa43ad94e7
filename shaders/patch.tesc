#version 460
// Bicubic patches, stage 2: the tessellation levels. Uniform (the mesh's patch_level, in
// the instance's info.y) or adaptive: each edge cut into n pieces so that the chords stray
// at most target_px from the curve on screen. A cubic's chord over 1/n of its parameter
// strays at most |p''| / (8 n^2), and |p''| <= 6 D with D the largest second difference of
// its control points, so n = ceil(sqrt(0.75 D / target_px)), D measured in pixels. An edge's
// level depends on its four control points only, computed in an order that does not depend
// on the edge's direction, so the two patches sharing it get the same level: no cracks. The
// inner levels also take the patch's inner rows and columns. A patch whose control points
// all lie outside one side of the view volume is culled (levels 0). Mirrored by
// render::patch_levels in Rust (the statistics and the tests).
#include "scene.glsl"

layout(vertices = 16) out;
// 0 for the shadow pass: a patch out of the camera's view may still cast into it.
layout(constant_id = 7) const uint CULL = 1u;

layout(location = 0) in vec3 c_position[];
layout(location = 1) flat in uint c_instance[];

layout(location = 0) out vec3 e_position[];
layout(location = 1) flat out uint e_instance[];

vec4 clip_of(Instance inst, vec3 p) {
    return u_frame.view_proj * vec4(instance_point(inst, p), 1.0);
}

vec2 pixels(vec4 c) {
    return (c.xy / c.w * 0.5 + 0.5) * u_frame.tessellation.zw;
}

// The level of the cubic through control points a, b, c, d (in order along it).
float edge_level(vec4 a, vec4 b, vec4 c, vec4 d, float uniform_level) {
    float max_level = u_frame.tessellation.y;
    float target = u_frame.tessellation.x;
    if (target <= 0.0) {
        return clamp(uniform_level, 1.0, max_level);
    }
    if (min(min(a.w, b.w), min(c.w, d.w)) <= 1e-6) {
        return max_level;
    }
    vec2 pa = pixels(a), pb = pixels(b), pc = pixels(c), pd = pixels(d);
    // (pa + pc) - 2 pb reads the same from either end (then it is (pd + pb) - 2 pc's twin).
    precise float d2 = max(length((pa + pc) - 2.0 * pb), length((pb + pd) - 2.0 * pc));
    return clamp(ceil(sqrt(0.75 * d2 / target)), 1.0, max_level);
}

void main() {
    e_position[gl_InvocationID] = c_position[gl_InvocationID];
    e_instance[gl_InvocationID] = c_instance[gl_InvocationID];
    if (gl_InvocationID != 0) {
        return;
    }
    Instance inst = b_instances.items[c_instance[0]];
    vec4 c[16];
    bvec4 all_lo = bvec4(true), all_hi = bvec4(true);
    bool z_lo = true, z_hi = true;
    for (int i = 0; i < 16; i++) {
        c[i] = clip_of(inst, c_position[i]);
        all_lo = bvec4(all_lo.x && c[i].x < -c[i].w, all_lo.y && c[i].y < -c[i].w, true, true);
        all_hi = bvec4(all_hi.x && c[i].x > c[i].w, all_hi.y && c[i].y > c[i].w, true, true);
        z_lo = z_lo && c[i].z < 0.0;
        z_hi = z_hi && c[i].z > c[i].w;
    }
    bool culled = CULL == 1u && u_frame.tessellation_flags.x > 0.5 && (all_lo.x || all_lo.y || all_hi.x || all_hi.y || z_lo || z_hi);
    if (culled) {
        gl_TessLevelOuter[0] = 0.0;
        gl_TessLevelOuter[1] = 0.0;
        gl_TessLevelOuter[2] = 0.0;
        gl_TessLevelOuter[3] = 0.0;
        gl_TessLevelInner[0] = 0.0;
        gl_TessLevelInner[1] = 0.0;
        return;
    }
    float level = float(inst.info.y);
    // Edges as Vulkan numbers them: 0 is u = 0, 1 is v = 0, 2 is u = 1, 3 is v = 1
    // (control point 4 i + j sits at u = j / 3, v = i / 3).
    float o0 = edge_level(c[0], c[4], c[8], c[12], level);
    float o1 = edge_level(c[0], c[1], c[2], c[3], level);
    float o2 = edge_level(c[3], c[7], c[11], c[15], level);
    float o3 = edge_level(c[12], c[13], c[14], c[15], level);
    gl_TessLevelOuter[0] = o0;
    gl_TessLevelOuter[1] = o1;
    gl_TessLevelOuter[2] = o2;
    gl_TessLevelOuter[3] = o3;
    // Inner rows (along u) and columns (along v) of the net.
    float r1 = edge_level(c[4], c[5], c[6], c[7], level);
    float r2 = edge_level(c[8], c[9], c[10], c[11], level);
    float c1 = edge_level(c[1], c[5], c[9], c[13], level);
    float c2 = edge_level(c[2], c[6], c[10], c[14], level);
    gl_TessLevelInner[0] = max(max(o1, o3), max(r1, r2));
    gl_TessLevelInner[1] = max(max(o0, o2), max(c1, c2));
}
