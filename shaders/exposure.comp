#version 460
// Auto exposure, second half: the mean log2 luminance of the counted pixels, from the
// histogram's bin centres (summed as a tree, in the CPU twin's order), and the exposure
// that maps it to middle grey (0.18). No counted pixel: exposure 1.
#include "ids.glsl"

layout(local_size_x = 256) in;

layout(std430, set = 0, binding = 0) readonly buffer Histogram { uint bins[]; } b_histogram;
layout(std430, set = 0, binding = 1) writeonly buffer Result {
    float exposure;
    float mean_ev;
    uint counted;
    uint pad;
} b_result;

shared float s_sum[EXPOSURE_BINS];
shared uint s_count[EXPOSURE_BINS];

void main() {
    uint k = gl_LocalInvocationIndex;
    uint n = b_histogram.bins[k];
    float centre = float(k) / float(EXPOSURE_BINS_PER_EV) - float(EXPOSURE_EV_OFFSET);
    s_sum[k] = float(n) * centre;
    s_count[k] = n;
    barrier();
    for (uint stride = EXPOSURE_BINS / 2u; stride > 0u; stride /= 2u) {
        if (k < stride) {
            s_sum[k] += s_sum[k + stride];
            s_count[k] += s_count[k + stride];
        }
        barrier();
    }
    if (k == 0u) {
        uint total = s_count[0];
        float mean = total > 0u ? s_sum[0] / float(total) : 0.0;
        b_result.exposure = total > 0u ? 0.18 / exp2(mean) : 1.0;
        b_result.mean_ev = mean;
        b_result.counted = total;
        b_result.pad = 0u;
    }
}
