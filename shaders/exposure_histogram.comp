#version 460
// Auto exposure, first half: a histogram of the frame's log2 luminance, over its float
// pixels (a rasterized frame's readback, a traced frame's output). Black and non-finite
// pixels are not counted; the rest are clamped into the histogram's range. Each workgroup
// counts its pixels in shared memory and adds them to the histogram once a bin. Bins are
// centred on multiples of 1/8 EV, so exact powers of two (flat white, half grey) sit mid-bin,
// far from an edge a last-bit difference of log2 could cross. Frames of more than 65535
// workgroups of pixels are dispatched in rows of workgroups.
#include "ids.glsl"

layout(local_size_x = 256) in;

layout(std430, set = 0, binding = 0) readonly buffer Pixels { vec4 items[]; } b_pixels;
layout(std430, set = 0, binding = 1) buffer Histogram { uint bins[]; } b_histogram;

layout(push_constant) uniform Push { uint count; } p;

shared uint s_bins[EXPOSURE_BINS];

void main() {
    uint k = gl_LocalInvocationIndex;
    s_bins[k] = 0u;
    barrier();
    uint i = gl_GlobalInvocationID.y * gl_NumWorkGroups.x * 256u + gl_GlobalInvocationID.x;
    if (i < p.count) {
        vec3 c = b_pixels.items[i].rgb;
        // Rec. 709 luminance, added in this order (the CPU twin's).
        precise float l = 0.2126 * c.r + 0.7152 * c.g + 0.0722 * c.b;
        if (l > 0.0 && !isinf(l) && !isnan(l)) {
            float at = (log2(l) + float(EXPOSURE_EV_OFFSET)) * float(EXPOSURE_BINS_PER_EV) + 0.5;
            uint bin = uint(clamp(floor(at), 0.0, float(EXPOSURE_BINS - 1u)));
            atomicAdd(s_bins[bin], 1u);
        }
    }
    barrier();
    uint n = s_bins[k];
    if (n > 0u) {
        atomicAdd(b_histogram.bins[k], n);
    }
}
