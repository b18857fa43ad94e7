// The frame side of the compute-shader ray tracers (whitted.comp, path.comp): bindings,
// push constants, counters, offsets, shadow rays, the surface at a hit, and main(), which
// spreads each pixel's samples and sums them across batches. The including shader defines
// `radiance`, the integrator itself. Needs scene.glsl, lights.glsl (with RAY_TRACED) and
// trace.glsl first.

layout(local_size_x = 8, local_size_y = 8) in;

layout(constant_id = 7) const uint MAX_DEPTH = 5u;
layout(constant_id = 8) const uint FILTER = FILTER_BOX;
layout(constant_id = 9) const uint FRESNEL = FRESNEL_EXACT;
// 1: write each pixel's primary hit (instance, triangle, t) instead of colour, for tests.
layout(constant_id = 10) const uint OUTPUT_HITS = 0u;
// A sample whose brightest channel passes this is scaled down to it (render.clamp; biased,
// it removes energy); 0: no clamp.
layout(constant_id = 13) const float CLAMP = 0.0;
// The loop iterations an invocation may run before the device cuts its loops short (0: no
// such limit); past it the batch is reported as cut, and redone with fewer samples.
layout(constant_id = 11) const uint LOOP_BUDGET = 0u;

layout(set = 0, binding = 10) uniform TraceFrame {
    mat4 inv_view_proj;
    vec4 background;
    vec4 flags;    // x: primary misses see the environment, y: secondary misses do, z: near depth, w: orthographic
    vec4 forward;  // the view direction (orthographic rays)
    vec4 emitters; // x: emitting triangles, y: their total power (path.comp's area lights)
} u_trace;

// Per triangle (in the triangle buffer's order): its vertex normals in object space.
struct Shading {
    vec4 na;
    vec4 nb;
    vec4 nc;
};
layout(std430, set = 0, binding = 15) readonly buffer TriangleShading { Shading items[]; } b_shading;
layout(std430, set = 0, binding = 18) writeonly buffer Pixels { vec4 items[]; } b_pixels;
// Per pixel, across the submissions of a frame (and of its continuations): the running
// weighted mean of colour and alpha (an incremental mean keeps its precision at 1e5 samples,
// where a float sum would not), the sum of filter weights, the samples tried (the next
// sample's index) and those that were finite, and Welford's running mean and M2 of the
// samples' luminance, from which the host estimates each pixel's variance.
struct Sum {
    vec4 color;
    vec4 stats; // x: sum of weights, y: samples tried, z: finite samples, w: 0
    vec4 lum;   // x: mean luminance, y: M2
};
layout(std430, set = 0, binding = 20) buffer Sums { Sum items[]; } b_sums;
// Adaptive sampling: the samples each pixel ends with (else the push constant's, for all).
#ifdef ADAPTIVE_TARGETS
layout(std430, set = 0, binding = 22) readonly buffer Targets { uint items[]; } b_targets;
#endif
// Per tile: primary, shadow, secondary rays; nodes, triangle tests; most nodes, most tests
// per ray; invocations whose loops ran past LOOP_BUDGET; non-finite samples left out; the
// most loop iterations an invocation spent on one sample (how many fit in the budget).
layout(std430, set = 0, binding = 19) buffer Counters { uint items[]; } b_counters;

#ifdef ENVIRONMENT
layout(set = 0, binding = 6) uniform samplerCube u_environment;
#endif

layout(push_constant) uniform Push {
    uvec4 tile;   // x0, y0, width, height
    uvec4 image;  // width, height, samples per pixel the strata are laid out for, tile index
    uvec4 batch;  // 0, most samples a pixel traces in this submission, samples a pixel ends with, render.seed
} pc;

const uint LIGHT_COUNT = DIRECTIONAL_SHADOWED + DIRECTIONAL + POINT + SPOT_SHADOWED + SPOT;
uint g_shadow_rays = 0u;
uint g_secondary_rays = 0u;
uint g_max_nodes = 0u;
uint g_max_tests = 0u;

// The current hit's offset origins, on the front and the back of the surface (set before the
// local term, read by ray_visibility).
vec3 g_above;
vec3 g_below;
vec3 g_normal;  // geometric, facing the incoming ray
vec3 g_shading; // the shading normal, facing the incoming ray
// Shadow rays towards lights on the shaded side leave from the shading point of Hanika
// (2021), offset: `g_lifted`, once `g_lift_checked` says no surface lies between it and the
// hit (a thin wall within the offset would otherwise let light through).
vec3 g_lifted;
bool g_lift_checked;

void end_ray(uint nodes0, uint tests0) {
    g_max_nodes = max(g_max_nodes, g_nodes - nodes0);
    g_max_tests = max(g_max_tests, g_tests - tests0);
}

// Waechter and Binder (Ray Tracing Gems, ch. 6): moves p off the surface along n by a few
// ulps of p's own magnitude (integer steps in its bit pattern), so the offset scales with
// the rounding error of p wherever the scene sits; near the origin a tiny fixed step.
vec3 offset_ray(vec3 p, vec3 n) {
    const float ORIGIN = 1.0 / 32.0;
    const float FLOAT_SCALE = 1.0 / 65536.0;
    const float INT_SCALE = 256.0;
    ivec3 of = ivec3(INT_SCALE * n);
    vec3 pi = intBitsToFloat(floatBitsToInt(p) + mix(of, -of, lessThan(p, vec3(0.0))));
    return mix(pi, p + FLOAT_SCALE * n, lessThan(abs(p), vec3(ORIGIN)));
}

// Where a shadow ray towards direction l leaves: below the surface for a light behind both
// normals, else from the lifted shading point (which is g_above where the facet's vertex
// normals lift nothing, and where the segment to it is blocked).
vec3 shadow_origin(vec3 l) {
    if (dot(l, g_normal) < 0.0 && dot(l, g_shading) <= 0.0) {
        return g_below;
    }
    if (!g_lift_checked) {
        g_lift_checked = true;
        g_shadow_rays += 1u;
        Hit h;
        h.t = 1.0;
        if (trace_scene(g_above, g_lifted - g_above, 0.0, h, true)) {
            g_lifted = g_above;
        }
    }
    return g_lifted;
}

float ray_visibility(vec3 p, vec3 l, float dist) {
    g_shadow_rays += 1u;
    uint nodes0 = g_nodes;
    uint tests0 = g_tests;
    vec3 o = shadow_origin(l);
    Hit h;
    // Towards a point light the ray stops short of it: t in (0, 1) along o -> light.
    bool point = dist < FAR_AWAY;
    vec3 d = point ? p + l * dist - o : l;
    h.t = point ? 1.0 : FAR_TRACE;
    bool blocked = trace_scene(o, d, 0.0, h, true);
    end_ray(nodes0, tests0);
    return blocked ? 0.0 : 1.0;
}

// Whether the segment from the current hit to `end` (a point offset off its own surface)
// is clear: t in (0, 1) along the offset origin -> end.
float ray_visible_to(vec3 end) {
    g_shadow_rays += 1u;
    uint nodes0 = g_nodes;
    uint tests0 = g_tests;
    vec3 o = shadow_origin(end - g_above);
    Hit h;
    h.t = 1.0;
    bool blocked = trace_scene(o, end - o, 0.0, h, true);
    end_ray(nodes0, tests0);
    return blocked ? 0.0 : 1.0;
}

vec3 miss(vec3 d, bool primary) {
#ifdef ENVIRONMENT
    if (primary ? u_trace.flags.x > 0.5 : u_trace.flags.y > 0.5) {
        return texture(u_environment, d).rgb;
    }
#endif
    return u_trace.background.rgb;
}

// What a ray sees where it hits: the point (from the triangle's own vertices, not o + t d:
// its error is that of the vertices, which the offsets are sized for), the normals facing
// the ray, the material (its procedural pattern applied) and the offset origins above and
// below the surface that secondary and shadow rays leave from.
struct Surface {
    vec3 p;
    vec3 p_obj;
    vec3 n;     // shading normal, facing the ray
    vec3 ng;    // geometric normal, facing the ray
    vec3 v;     // towards the ray's origin
    vec3 t;     // Ward: its anisotropy's tangent, as the rasterizer's; else 0 (any frame)
    bool front; // the ray arrived on the side the vertex normals point to
    uint model;
    Material m;
};

Surface surface_at(Hit h, vec3 d) {
    TraceInstance inst = b_trace_instances.items[h.instance];
    Material m = material_at(inst.info.y);
    uint model = inst.info.z;
    Triangle tri = b_triangles.items[h.triangle];
    float w0 = 1.0 - h.uv.x - h.uv.y;
    vec3 p_obj = tri.a.xyz * w0 + tri.b.xyz * h.uv.x + tri.c.xyz * h.uv.y;
    vec3 p = row_point(inst.to_world, p_obj);
    Instance placed;
    placed.rows = inst.to_world;
    vec3 ng = instance_normal(placed, cross(tri.b.xyz - tri.a.xyz, tri.c.xyz - tri.a.xyz));
    Shading sh = b_shading.items[h.triangle];
    vec3 ns_obj = sh.na.xyz * w0 + sh.nb.xyz * h.uv.x + sh.nc.xyz * h.uv.y;
    vec3 ns = instance_normal(placed, ns_obj);
    // Ward's anisotropy runs around the object's y axis, y x n of the interpolated normal,
    // as the rasterizer's (forward.vert); zero at the poles, where any frame is taken.
    vec3 t = model == MODEL_WARD ? instance_vector(placed, cross(vec3(0.0, 1.0, 0.0), ns_obj)) : vec3(0.0);
    // Outside is where the vertex normals point (the winding may disagree): it decides
    // whether a ray enters or leaves a dielectric.
    ng = dot(ng, ns) < 0.0 ? -ng : ng;
    vec3 v = -normalize(d);
    bool front = dot(ng, v) >= 0.0;
    ng = front ? ng : -ng;
    ns = front ? ns : -ns;
    // A shading normal facing away from the viewer is bent back to the horizon's side.
    vec3 n = model == MODEL_FLAT ? ng : (dot(ns, v) > 0.0 ? ns : normalize(ns - v * (dot(ns, v) - 1e-4)));
    g_normal = ng;
    g_shading = n;
    g_above = offset_ray(p, ng);
    g_below = offset_ray(p, -ng);
    // Hanika, "Hacking the shadow terminator" (Ray Tracing Gems II, 2021): on a smooth mesh
    // a point of a facet lies below the tangent planes of its vertices' normals, so a shadow
    // ray towards a light the shading normal faces can hit the neighbouring facets, and
    // pixels near the terminator go black. The point is lifted onto those planes (each
    // vertex's share by its barycentric weight, only where it lies below), in object space
    // (planes stay planes under the transform). Zero on flat facets.
    g_lifted = g_above;
    g_lift_checked = true;
    if (model != MODEL_FLAT) {
        float side = front ? 1.0 : -1.0;
        vec3 lift = vec3(0.0);
        vec3 na = sh.na.xyz;
        vec3 nb = sh.nb.xyz;
        vec3 nc = sh.nc.xyz;
        if (dot(na, na) > 0.0 && dot(nb, nb) > 0.0 && dot(nc, nc) > 0.0) {
            na = normalize(na) * side;
            nb = normalize(nb) * side;
            nc = normalize(nc) * side;
            lift -= w0 * min(0.0, dot(p_obj - tri.a.xyz, na)) * na;
            lift -= h.uv.x * min(0.0, dot(p_obj - tri.b.xyz, nb)) * nb;
            lift -= h.uv.y * min(0.0, dot(p_obj - tri.c.xyz, nc)) * nc;
        }
        if (dot(lift, lift) > 0.0) {
            g_lifted = offset_ray(row_point(inst.to_world, p_obj + lift), ng);
            g_lift_checked = false;
        }
    }

#ifdef PROCEDURAL
    if (m.pattern != 0u) {
        float scale = m.pattern_scale;
        // A ray has no screen footprint to filter the checker by (samples per pixel do
        // that): a width of 1e-4 of the point's magnitude keeps its division well
        // conditioned in f32 (a zero width would be all rounding) and blurs nothing visible.
        g_iters += uint(m.pattern_octaves); // fBm's octave loop
        vec3 q = p_obj * scale;
        vec3 footprint = vec3(max(length(q), 1.0) * 1e-4);
        float k = procedural_mix(m.pattern, q, footprint, m.pattern_octaves, m.pattern_turbulence);
        vec3 pattern = mix(m.pattern_a, m.pattern_b, k);
        m.diffuse *= pattern;
        m.ambient *= pattern;
    }
#endif
    return Surface(p, p_obj, n, ng, v, t, front, model, m);
}

// Radiance along a primary ray; `first_hit`: its hit (instance slot, triangle, t, 1) or a miss.
vec3 radiance(vec3 o, vec3 d, out vec4 first_hit);

// The pixel's hash and the sample being traced, for integrators that draw random numbers.
uint g_pixel_seed = 0u;
uint g_sample = 0u;

// A small integer hash (PCG), so every sample's jitter depends only on the pixel and the
// sample number: the same picture whatever the tiling.
uint pcg(uint v) {
    uint state = v * 747796405u + 2891336453u;
    uint word = ((state >> ((state >> 28u) + 4u)) ^ state) * 277803737u;
    return (word >> 22u) ^ word;
}

// A uniform number in [0, 1) for (pixel hash, sample, dimension), hashed from the three
// rather than iterated (an iterated hash can fall into short cycles and bias the jitter).
float luminance(vec3 c) {
    return dot(c, vec3(0.2126, 0.7152, 0.0722));
}

float random01(uint pixel_hash, uint sample_index, uint dim) {
    return float(pcg(pixel_hash + pcg(2u * sample_index + dim)) >> 8) * (1.0 / 16777216.0);
}

void main() {
    uvec2 local = gl_GlobalInvocationID.xy;
    if (local.x >= pc.tile.z || local.y >= pc.tile.w) {
        return;
    }
    uvec2 pixel = pc.tile.xy + local;
    uint width = pc.image.x;
    uint height = pc.image.y;
    uint spp = pc.image.z;
    // Strata: a grid of up to 16 x 16 over the filter's support; past 256 samples, sample s
    // goes to stratum s mod 256, so each gets spp / 256 of them.
    uint cols = min(uint(ceil(sqrt(float(spp)))), 16u);
    uint rows = min((spp + cols - 1u) / cols, 16u);
    // Samples spread over the filter's support: the pixel (box) or 3x3 pixels (Gaussian).
    float support = FILTER == FILTER_GAUSSIAN ? 3.0 : 1.0;
    uint index = pixel.y * width + pixel.x;
    // Each pixel goes on from its own count, one sample after another, so its sums are the
    // same bits however the samples are split into submissions (the host zeroes the sums
    // when a frame starts afresh).
    Sum acc = b_sums.items[index];
    uint start = uint(acc.stats.y);
#ifdef ADAPTIVE_TARGETS
    uint target = b_targets.items[index];
#else
    uint target = pc.batch.z;
#endif
    uint end = max(start, min(target, start + pc.batch.y));
    // render.seed changes the noise; seed 0 is the original hash.
    uint seed = pcg(pixel.x + pcg(pixel.y)) ^ (pc.batch.w * 0x9e3779b9u);
    vec4 first_hit = vec4(0.0);
    uint done = 0u;
    uint non_finite = 0u;
    for (uint s = start; s < end; ++s) {
        g_iters += 1u;
        vec2 jitter = spp == 1u ? vec2(0.5) : vec2(random01(seed, s, 0u), random01(seed, s, 1u));
        uint cell = s % (cols * rows);
        vec2 offset = (vec2(cell % cols, cell / cols) + jitter) / vec2(cols, rows) - 0.5;
        offset *= support;
        float weight = FILTER == FILTER_GAUSSIAN ? exp(-2.0 * dot(offset, offset)) : 1.0;
        vec2 ndc = (vec2(pixel) + 0.5 + offset) / vec2(width, height) * 2.0 - 1.0;
        vec4 near = u_trace.inv_view_proj * vec4(ndc, u_trace.flags.z, 1.0);
        vec3 p = near.xyz / near.w;
        bool ortho = u_trace.flags.w > 0.5;
        vec3 o = ortho ? p : vec3(0.0);
        vec3 d = ortho ? u_trace.forward.xyz : p;
        vec4 hit;
        g_pixel_seed = seed;
        g_sample = s;
        vec3 c = radiance(o, d, hit);
        if (s == 0u) {
            first_hit = hit;
        }
        done += 1u;
        acc.stats.y += 1.0;
        // A non-finite sample (an overflow, a NaN) never enters the sums: it is counted.
        if (any(isnan(c)) || any(isinf(c))) {
            non_finite += 1u;
            continue;
        }
        float peak = max(c.r, max(c.g, c.b));
        c *= CLAMP > 0.0 && peak > CLAMP ? CLAMP / peak : 1.0;
        acc.stats.x += weight;
        acc.color += (weight / acc.stats.x) * (vec4(c, hit.w > 0.0 ? 1.0 : u_trace.background.a) - acc.color);
        acc.stats.z += 1.0;
        float l = luminance(c);
        float dl = l - acc.lum.x;
        acc.lum.x += dl / acc.stats.z;
        acc.lum.y += dl * (l - acc.lum.x);
    }
    // An invocation whose loops the device may have cut short keeps its old sums: the host
    // traces the submission again in smaller steps.
    bool cut = (LOOP_BUDGET > 0u && g_iters >= LOOP_BUDGET) || done != end - start;
    if (!cut && end > start) {
        b_sums.items[index] = acc;
        // A pixel whose every sample was non-finite is black.
        vec4 mean = acc.stats.x > 0.0 ? acc.color : vec4(0.0, 0.0, 0.0, 1.0);
        if (OUTPUT_HITS == 0u) {
            b_pixels.items[index] = mean;
        } else if (start == 0u) {
            b_pixels.items[index] = first_hit;
        }
    }
    uint base = pc.image.w * 10u;
    atomicAdd(b_counters.items[base + 0u], done);
    atomicAdd(b_counters.items[base + 1u], g_shadow_rays);
    atomicAdd(b_counters.items[base + 2u], g_secondary_rays);
    atomicAdd(b_counters.items[base + 3u], g_nodes);
    atomicAdd(b_counters.items[base + 4u], g_tests);
    atomicMax(b_counters.items[base + 5u], g_max_nodes);
    atomicMax(b_counters.items[base + 6u], g_max_tests);
    if (cut) {
        atomicAdd(b_counters.items[base + 7u], 1u);
    }
    if (non_finite > 0u) {
        atomicAdd(b_counters.items[base + 8u], non_finite);
    }
    if (done > 0u) {
        atomicMax(b_counters.items[base + 9u], (g_iters + done - 1u) / done);
    }
}
