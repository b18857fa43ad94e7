#version 460
// variants: env=ENVIRONMENT | procedural=PROCEDURAL | accel={bvh, spheres=ACCEL_SPHERES, grid=ACCEL_GRID}
// Whitted ray tracing (Whitted 1980): per sample, a primary ray; at each hit the scene's
// shading model gives the local term with a shadow ray per light, and mirrors and dielectrics
// spawn reflected and refracted rays up to MAX_DEPTH rays deep. One invocation per pixel of
// a tile; its samples are stratified and jittered, weighted by the pixel filter.
#define RAY_TRACED
#include "scene.glsl"
#include "lights.glsl"
#include "trace.glsl"
#ifdef PROCEDURAL
#include "noise.glsl"
#endif
#include "tracer.glsl"
// The exact dielectric Fresnel term, shared with the path tracer.
#include "bsdf.glsl"

float fresnel_term(float cos_i, float eta) {
    if (FRESNEL == FRESNEL_SCHLICK) {
        float sin2_t = eta * eta * max(0.0, 1.0 - cos_i * cos_i);
        if (sin2_t >= 1.0) {
            return 1.0;
        }
        // Schlick with the cosine on the optically thinner side.
        float c = eta > 1.0 ? sqrt(1.0 - sin2_t) : cos_i;
        float f0 = (eta - 1.0) / (eta + 1.0);
        f0 *= f0;
        return f0 + (1.0 - f0) * pow(1.0 - c, 5.0);
    }
    return fresnel_dielectric_exact(cos_i, eta);
}

struct Pending {
    vec3 o;
    vec3 d;
    vec3 weight;
    uint depth;
};

// Radiance along one primary ray.
vec3 radiance(vec3 o, vec3 d, out vec4 first_hit) {
    // One pending ray per level at most (render.max_depth <= 16).
    Pending stack[17];
    uint top = 0u;
    stack[top++] = Pending(o, d, vec3(1.0), 1u);
    vec3 sum = vec3(0.0);
    first_hit = vec4(uintBitsToFloat(0xffffffffu), uintBitsToFloat(0xffffffffu), -1.0, 0.0);
    while (top > 0u) {
        g_iters += 1u + LIGHT_COUNT;
        Pending r = stack[--top];
        g_secondary_rays += r.depth > 1u ? 1u : 0u;
        uint nodes0 = g_nodes;
        uint tests0 = g_tests;
        Hit h;
        h.t = FAR_TRACE;
        bool hit = trace_scene(r.o, r.d, 0.0, h, false);
        end_ray(nodes0, tests0);
        if (r.depth == 1u && hit) {
            first_hit = vec4(uintBitsToFloat(h.instance), uintBitsToFloat(h.triangle), h.t, 1.0);
        }
        if (!hit) {
            sum += r.weight * miss(normalize(r.d), r.depth == 1u);
            continue;
        }
        Surface sf = surface_at(h, r.d);
        Material m = sf.m;
        uint model = sf.model;
        vec3 p = sf.p;
        vec3 n = sf.n;
        vec3 v = sf.v;
        bool front = sf.front;
        uint env = m.environment;
        bool dielectric = env == ENV_REFRACT || env == ENV_FRESNEL;
        vec3 tint = m.diffuse;
        if (dielectric) {
            // As in the rasterizer: a transmitting surface's diffuse colour tints what comes
            // through and takes no part in the lighting.
            m.diffuse = vec3(0.0);
            m.ambient = vec3(0.0);
        }
        float opacity = m.opacity;
        vec3 local;
        if (model == MODEL_UNLIT) {
            local = m.diffuse;
        } else {
            local = ambient_and_emissive(m) + reflected_light(model, m, p, n, sf.t, v);
        }
        sum += r.weight * opacity * local;
        if (r.depth >= MAX_DEPTH) {
            continue;
        }
        // Light seen through a partly transparent surface, straight on.
        if (opacity < 1.0 && top < 17u) {
            stack[top++] = Pending(g_below, r.d, r.weight * (1.0 - opacity), r.depth + 1u);
        }
        vec3 w = r.weight * opacity;
        if (env == ENV_REFLECT) {
            vec3 kr = m.specular;
            if (max(kr.r, max(kr.g, kr.b)) > 0.0 && top < 17u) {
                stack[top++] = Pending(g_above, reflect(-v, n), w * kr, r.depth + 1u);
            }
        } else if (dielectric) {
            // Entering through the front, leaving through the back.
            float ior = m.ior;
            float eta = front ? 1.0 / ior : ior;
            float cos_i = clamp(dot(n, v), 0.0, 1.0);
            float f = fresnel_term(cos_i, eta);
            vec3 tdir = refract(-v, n, eta);
            bool tir = dot(tdir, tdir) == 0.0;
            // "refract" transmits only (total internal reflection aside), "fresnel" splits by F.
            float kr = tir ? 1.0 : (env == ENV_FRESNEL ? f : 0.0);
            float kt = tir ? 0.0 : (env == ENV_FRESNEL ? 1.0 - f : 1.0);
            if (kt > 0.0 && top < 17u) {
                stack[top++] = Pending(g_below, tdir, w * kt * tint, r.depth + 1u);
            }
            if (kr > 0.0 && top < 17u) {
                stack[top++] = Pending(g_above, reflect(-v, n), w * kr, r.depth + 1u);
            }
        }
    }
    return sum;
}

