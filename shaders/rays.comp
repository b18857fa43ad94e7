#version 460
// variants: accel={bvh, spheres=ACCEL_SPHERES, grid=ACCEL_GRID}
// Traces a list of rays through a scene's structures: the closest hit, or whether anything
// is hit (shadow rays). For tests against the CPU twin and for benchmarks against other
// ray tracers: the same rays, one invocation each.
#include "trace.glsl"

layout(local_size_x = 64) in;

struct QueryRay {
    vec4 origin_tmin;
    vec4 dir_tmax;
};
layout(std430, set = 0, binding = 21) readonly buffer Rays { QueryRay items[]; } b_rays;
// x instance slot, y triangle (raw bits), z t, w 1 for a hit (0: a miss).
layout(std430, set = 0, binding = 22) writeonly buffer Hits { vec4 items[]; } b_hits;

layout(push_constant) uniform Push {
    uint first;
    uint count;
    uint any;
} pc;

void main() {
    uint i = gl_GlobalInvocationID.x;
    if (i >= pc.count) {
        return;
    }
    QueryRay r = b_rays.items[pc.first + i];
    Hit h;
    h.t = r.dir_tmax.w;
    h.instance = 0u;
    h.triangle = 0u;
    bool found = trace_scene(r.origin_tmin.xyz, r.dir_tmax.xyz, r.origin_tmin.w, h, pc.any == 1u);
    b_hits.items[pc.first + i] = found ? vec4(uintBitsToFloat(h.instance), uintBitsToFloat(h.triangle), h.t, 1.0) : vec4(0.0);
}
