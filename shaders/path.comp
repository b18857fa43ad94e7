#version 460
// variants: area=AREA_LIGHTS | adaptive=ADAPTIVE_TARGETS | env=ENVIRONMENT | procedural=PROCEDURAL | accel={bvh, spheres=ACCEL_SPHERES, grid=ACCEL_GRID}
// Unidirectional path tracing: at each hit the material's BSDF (bsdf.glsl: a diffuse lobe and
// the model's glossy lobe, or a mirror, or a smooth dielectric) is sampled for the next
// direction; point, spot and directional lights are sampled directly with a shadow ray (BSDF
// sampling can never hit them); emissive surfaces (the AREA_LIGHTS variant) are both
// sampled directly and found by the paths, the two weighted by the power heuristic
// (render.light_sampling picks one alone instead); the environment is found by the paths.
// Russian roulette after three bounces; at most MAX_DEPTH rays a path, and with area lights
// one more from the last vertex that only looks for emission: the BSDF half of that vertex's
// light sample, so that the three light_sampling strategies estimate the same paths.
#define RAY_TRACED
#include "scene.glsl"
#include "lights.glsl"
#include "trace.glsl"
#ifdef PROCEDURAL
#include "noise.glsl"
#endif
#include "tracer.glsl"
#include "bsdf.glsl"

layout(constant_id = 12) const uint SAMPLING = SAMPLING_MIS;

#ifdef AREA_LIGHTS
// An emitting triangle (trace::emitters): a, b - a, c - a, cross(b - a, c - a) towards the
// emitting side; the cumulative probability of choosing it, its area, two-sidedness, its
// radiance and luminance.
struct Emitter {
    vec4 a;        // w: cumulative probability
    vec4 e1;       // w: area
    vec4 e2;       // w: 1 when both sides emit
    vec4 radiance; // w: luminance
};
layout(std430, set = 0, binding = 21) readonly buffer Emitters { Emitter items[]; } b_emitters;
#endif

// A uniform number in [0, 1) for this pixel, sample and dimension (camera jitter uses its own).
float path_random(uint dim) {
    return float(pcg(g_pixel_seed + pcg(g_sample + pcg(dim + 1013u))) >> 8) * (1.0 / 16777216.0);
}

// A material as BSDF lobes: its shading model's (lights.glsl, the rasterizer's too), the
// glossy one sampled in proportion to the lobes' reflectance, or a single delta lobe.
Lobes lobes_of(Surface sf) {
    Material m = sf.m;
    uint env = m.environment;
    Lobes l = model_lobes(sf.model, m);
    if (env == ENV_REFLECT) {
        l.glossy = Bsdf(BSDF_MIRROR, m.specular, vec2(0.0));
        l.glossy_fresnel = vec3(0.0);
        l.delta = true;
    } else if (env == ENV_REFRACT || env == ENV_FRESNEL) {
        l.glossy = Bsdf(BSDF_DIELECTRIC, vec3(1.0), vec2(m.ior, 0.0));
        l.glossy_fresnel = vec3(0.0);
        l.delta = true;
    }
    float wd = l.delta ? 0.0 : luminance(l.diffuse.color);
    float wg = l.delta ? 1.0 : luminance(l.glossy.color);
    l.p_glossy = wd + wg > 0.0 ? wg / (wd + wg) : 0.0;
    return l;
}

float lobes_pdf(Lobes l, vec3 wo, vec3 wi) {
    return (1.0 - l.p_glossy) * bsdf_pdf(l.diffuse, wo, wi) + l.p_glossy * bsdf_pdf(l.glossy, wo, wi);
}

// Reflection leaves above the geometric surface. Lobes are sampled about the shading normal,
// so on a smooth mesh a sampled direction can lie below the facet the ray hit: pbrt-v4 and
// Mitsuba 3 trace it into the object, where the path is lost (a white sphere of 16 x 8
// segments in the white furnace had pixels at 31/32). Here a reflected direction below the
// facet is mirrored in the facet's plane, keeping the sample's weight: the path goes on as
// if reflected by the facet, and a lossless material stays lossless. Direct light is
// evaluated as before (the same as Whitted and the rasterizer). `g_ng_local` is the
// geometric normal in the hit's shading frame.
vec3 g_ng_local = vec3(0.0, 0.0, 1.0);

vec3 above_facet(vec3 w) {
    float c = dot(w, g_ng_local);
    return c < 0.0 ? w - 2.0 * c * g_ng_local : w;
}

// The lights' convention is the rasterizer's: a white Lambertian surface facing a light of
// colour 1 has radiance 1, so a light's irradiance is pi times its colour.
vec3 direct_light(Surface sf, Lobes l, vec3 wo, vec3 t, vec3 b) {
    vec3 sum = vec3(0.0);
    for (uint i = 0u; i < LIGHT_COUNT; ++i) {
        g_iters += 1u;
        Light light = b_lights.items[i];
        uint kind = uint(light.position_kind.w);
        vec3 dir;
        float dist = FAR_AWAY;
        vec3 e;
        if (kind == LIGHT_DIRECTIONAL) {
            dir = -light.direction_shadow.xyz;
            e = light.color.rgb;
        } else if (kind == LIGHT_POINT) {
            e = point_light(light, sf.p, sf.n, dir, dist);
        } else {
            e = spot_light(light, sf.p, sf.n, dir, dist);
        }
        vec3 wi = vec3(dot(dir, t), dot(dir, b), dot(dir, sf.n));
        vec3 f = lobes_eval(l, wo, wi) * max(wi.z, 0.0) * PI * e;
        if (max(f.r, max(f.g, f.b)) > 0.0) {
            sum += f * ray_visibility(sf.p, dir, dist);
        }
    }
    return sum;
}

// The power heuristic (beta = 2) of Veach's multiple importance sampling, as 1 / (1 + (b/a)^2):
// a tiny emitter's density (1e20 for a side of 1e-8 100 away) squared overflows f32, and
// a2 / (a2 + b2) was inf / inf, a NaN that lost every sample.
float power_heuristic(float a, float b) {
    if (!(a > 0.0)) {
        return 0.0;
    }
    float r = b / a;
    return 1.0 / (1.0 + r * r);
}

#ifdef AREA_LIGHTS
// The solid-angle density with which light sampling picks a direction that sees an emitter
// of luminance `lum` at distance^2 `d2` and cosine `cos_l` there: luminance / total power
// per unit area, converted to solid angle.
float light_pdf(float lum, float d2, float cos_l) {
    return cos_l > 0.0 ? lum / u_trace.emitters.y * d2 / cos_l : 0.0;
}

// One sample of the area lights: a triangle chosen by power, a uniform point on it, a
// shadow ray; weighted against BSDF sampling by the power heuristic (under MIS).
vec3 area_light(Surface sf, Lobes l, vec3 wo, vec3 t, vec3 b, vec3 u) {
    uint lo = 0u;
    uint hi = uint(u_trace.emitters.x) - 1u;
    while (lo < hi) {
        g_iters += 1u;
        uint mid = (lo + hi) / 2u;
        if (b_emitters.items[mid].a.w > u.x) {
            hi = mid;
        } else {
            lo = mid + 1u;
        }
    }
    Emitter e = b_emitters.items[lo];
    float su = sqrt(u.y);
    vec3 q = e.a.xyz + e.e1.xyz * (su * (1.0 - u.z)) + e.e2.xyz * (su * u.z);
    vec3 nl = normalize(cross(e.e1.xyz, e.e2.xyz));
    vec3 to = q - sf.p;
    float d2 = dot(to, to);
    if (!(d2 > 0.0)) {
        return vec3(0.0);
    }
    vec3 dir = to * inversesqrt(d2);
    float cos_l = -dot(dir, nl);
    if (e.e2.w > 0.5) {
        nl = cos_l < 0.0 ? -nl : nl;
        cos_l = abs(cos_l);
    }
    vec3 wi = vec3(dot(dir, t), dot(dir, b), dot(dir, sf.n));
    if (cos_l <= 0.0 || wi.z <= 0.0) {
        return vec3(0.0);
    }
    float pdf = light_pdf(e.radiance.w, d2, cos_l);
    float w = SAMPLING == SAMPLING_MIS ? power_heuristic(pdf, lobes_pdf(l, wo, wi)) : 1.0;
    vec3 f = lobes_eval(l, wo, wi) * wi.z * e.radiance.rgb * (w / pdf);
    if (max(f.r, max(f.g, f.b)) <= 0.0) {
        return vec3(0.0);
    }
    // The shadow ray ends just off the light, on the side facing the point.
    return f * ray_visible_to(offset_ray(q, nl));
}
#endif

vec3 radiance(vec3 o, vec3 d, out vec4 first_hit) {
    first_hit = vec4(uintBitsToFloat(0xffffffffu), uintBitsToFloat(0xffffffffu), -1.0, 0.0);
    vec3 sum = vec3(0.0);
    vec3 throughput = vec3(1.0);
    // The BSDF sample that led here: its solid-angle pdf (0 after a delta lobe or the
    // camera, which light sampling cannot reproduce) and the point it left from.
    float prev_pdf = 0.0;
    vec3 prev_p = vec3(0.0);
#ifdef AREA_LIGHTS
    const uint LAST = MAX_DEPTH + (SAMPLING == SAMPLING_LIGHTS ? 0u : 1u);
#else
    const uint LAST = MAX_DEPTH;
#endif
    for (uint depth = 1u; depth <= LAST; ++depth) {
        g_iters += 1u;
        bool emission_only = depth > MAX_DEPTH;
        g_secondary_rays += depth > 1u ? 1u : 0u;
        uint nodes0 = g_nodes;
        uint tests0 = g_tests;
        Hit h;
        h.t = FAR_TRACE;
        bool hit = trace_scene(o, d, 0.0, h, false);
        end_ray(nodes0, tests0);
        if (depth == 1u && hit) {
            first_hit = vec4(uintBitsToFloat(h.instance), uintBitsToFloat(h.triangle), h.t, 1.0);
        }
        if (!hit) {
            sum += emission_only ? vec3(0.0) : throughput * miss(normalize(d), depth == 1u);
            break;
        }
        Surface sf = surface_at(h, d);
        vec3 le = sf.m.emission;
        // Emitters emit on the side their vertex normals face (both if double-sided).
        if (max(le.r, max(le.g, le.b)) > 0.0 && (sf.front || sf.m.double_sided)) {
            float w = 1.0;
#ifdef AREA_LIGHTS
            if (prev_pdf > 0.0) {
                vec3 to = sf.p - prev_p;
                float pl = light_pdf(luminance(le), dot(to, to), dot(sf.ng, sf.v));
                w = SAMPLING == SAMPLING_LIGHTS ? 0.0 : (SAMPLING == SAMPLING_MIS ? power_heuristic(prev_pdf, pl) : 1.0);
            }
#endif
            sum += throughput * le * w;
        }
        if (emission_only) {
            break;
        }
        if (sf.model == MODEL_UNLIT) {
            // Unlit surfaces show their colour and scatter nothing.
            sum += throughput * sf.m.diffuse;
            break;
        }
        Lobes l = lobes_of(sf);
        vec3 t;
        vec3 b;
        shading_frame(sf.n, sf.t, t, b);
        vec3 wo = vec3(dot(sf.v, t), dot(sf.v, b), dot(sf.v, sf.n));
        g_ng_local = vec3(dot(sf.ng, t), dot(sf.ng, b), dot(sf.ng, sf.n));
        if (!l.delta) {
            sum += throughput * direct_light(sf, l, wo, t, b);
#ifdef AREA_LIGHTS
            if (SAMPLING != SAMPLING_BSDF) {
                uint ld = 4u * (MAX_DEPTH + 1u) + 3u * depth;
                sum += throughput * area_light(sf, l, wo, t, b, vec3(path_random(ld), path_random(ld + 1u), path_random(ld + 2u)));
            }
#endif
        }
        if (depth == LAST) {
            break;
        }
        // The next direction: one lobe chosen, weighted by the mixture's pdf.
        uint dims = 4u * depth;
        vec2 u = vec2(path_random(dims), path_random(dims + 1u));
        float pick = path_random(dims + 2u);
        BsdfSample s;
        bool ok;
        prev_pdf = 0.0;
        prev_p = sf.p;
        if (l.delta) {
            // The dielectric needs to know inside from outside: its frame's +z is the outward
            // normal, so a ray from inside sees wo mirrored in z (the third number is its
            // Fresnel choice).
            vec3 flip = sf.front ? vec3(1.0) : vec3(1.0, 1.0, -1.0);
            ok = bsdf_sample(l.glossy, wo * flip, u, pick, s);
            s.wi *= flip;
            // A mirror's reflection below the facet leaves above it (the dielectric's
            // transmission may go below).
            s.wi = l.glossy.kind == BSDF_MIRROR ? above_facet(s.wi) : s.wi;
        } else {
            bool glossy = pick < l.p_glossy;
            ok = bsdf_sample(glossy ? l.glossy : l.diffuse, wo, u, 0.0, s);
            float pdf = lobes_pdf(l, wo, s.wi);
            prev_pdf = pdf;
            s.weight = (pdf > 0.0 && s.wi.z > 0.0) ? lobes_eval(l, wo, s.wi) * s.wi.z / pdf : vec3(0.0);
            // Weighed as sampled, traced above the facet. (Its MIS weight against light
            // sampling keeps the sampled direction's density: exact where the normals agree,
            // an approximation only for the directions within their difference of the
            // facet's horizon.)
            s.wi = above_facet(s.wi);
        }
        if (!ok || max(s.weight.r, max(s.weight.g, s.weight.b)) <= 0.0) {
            break;
        }
        throughput *= s.weight;
        // Russian roulette from the fourth ray on: continue with probability p, weighted 1 / p.
        if (depth >= 3u) {
            float p = min(max(throughput.r, max(throughput.g, throughput.b)), 0.95);
            if (path_random(dims + 3u) >= p) {
                break;
            }
            throughput /= p;
        }
        vec3 dir = t * s.wi.x + b * s.wi.y + sf.n * s.wi.z;
        o = dot(dir, sf.ng) >= 0.0 ? g_above : g_below;
        d = dir;
    }
    return sum;
}
