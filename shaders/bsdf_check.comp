#version 460
// The GPU's BSDF sampling on given numbers, for tests against the CPU twin (src/gi/bsdf.rs).
#include "bsdf.glsl"

layout(local_size_x = 64) in;

struct Case {
    uvec4 kind;     // x: the BSDF kind
    vec4 color;
    vec4 params;    // xy: the parameters
    vec4 wo;
    vec4 u;         // xy: u, z: lobe
};
layout(std430, set = 0, binding = 0) readonly buffer Cases { Case items[]; } b_cases;
// Per case: wi and pdf; weight and (delta, sampled); f(wo, wi) and pdf(wo, wi) recomputed.
layout(std430, set = 0, binding = 1) writeonly buffer Results { vec4 items[]; } b_results;

layout(push_constant) uniform Push {
    uint count;
} pc;

void main() {
    uint i = gl_GlobalInvocationID.x;
    if (i >= pc.count) {
        return;
    }
    Case c = b_cases.items[i];
    Bsdf b = Bsdf(c.kind.x, c.color.rgb, c.params.xy);
    BsdfSample s;
    bool ok = bsdf_sample(b, c.wo.xyz, c.u.xy, c.u.z, s);
    b_results.items[3u * i] = vec4(s.wi, s.pdf);
    b_results.items[3u * i + 1u] = vec4(s.weight, (s.delta ? 1.0 : 0.0) + (ok ? 2.0 : 0.0));
    b_results.items[3u * i + 2u] = vec4(bsdf_eval(b, c.wo.xyz, s.wi), bsdf_pdf(b, c.wo.xyz, s.wi));
}
