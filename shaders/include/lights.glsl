// The light buffer (set 0, binding 3) and the shading models. Needs scene.glsl.
#include "ids.glsl"
#include "bsdf.glsl"

struct Light {
    vec4 position_kind;    // xyz camera-relative position, w kind
    vec4 direction_shadow; // xyz unit direction the light travels, w shadow layer or -1
    vec4 color;            // rgb colour * intensity
    vec4 attenuation;      // a, b, c of 1 / (a + b d + c d^2); w: spot exponent P
    vec4 cone;             // x cos(inner), y cos(outer)
};
layout(std430, set = 0, binding = 3) readonly buffer Lights { Light items[]; } b_lights;

const float PI = 3.14159265358979;

// A spot's cone: 1 inside the inner cone, 0 outside the outer one and on its edge, a
// smooth step between. Written out because smoothstep(e0, e1, x) is undefined for
// e0 >= e1, which inner == outer (a hard edge) and outer == 0 (lights nothing) give.
float spot_cone(float cos_angle, float cos_inner, float cos_outer) {
    if (cos_angle <= cos_outer) {
        return 0.0;
    }
    if (cos_angle >= cos_inner) {
        return 1.0;
    }
    // Here cos_inner > cos_angle > cos_outer, so the division is by a positive number.
    float t = (cos_angle - cos_outer) / (cos_inner - cos_outer);
    return t * t * (3.0 - 2.0 * t);
}

// The light buffer holds the scene's lights grouped by kind: directional lights that cast
// shadows, the other directional lights, point lights, spots that cast shadows, the other
// spots. The group sizes are specialization constants the renderer sets from the scene, so
// each loop below has a constant trip count and only its own kind's code: a scene with one
// directional light runs no attenuation, cone or shadow code at all. A shadowed light's
// shadow-map layer is its index among the shadowed lights, directional ones first.
layout(constant_id = 2) const uint DIRECTIONAL_SHADOWED = 0u;
layout(constant_id = 3) const uint DIRECTIONAL = 0u;
layout(constant_id = 4) const uint POINT = 0u;
layout(constant_id = 5) const uint SPOT_SHADOWED = 0u;
layout(constant_id = 6) const uint SPOT = 0u;
const uint FIRST_DIRECTIONAL = DIRECTIONAL_SHADOWED;
const uint FIRST_POINT = FIRST_DIRECTIONAL + DIRECTIONAL;
const uint FIRST_SPOT_SHADOWED = FIRST_POINT + POINT;
const uint FIRST_SPOT = FIRST_SPOT_SHADOWED + SPOT_SHADOWED;

// The fraction of shadow-map layer `layer`'s light that reaches p: defined by the shader
// that includes this file (1.0 where it has no shadows).
float shadow_at(int layer, vec3 p);

// The largest finite float: the distance to a directional light.
const float FAR_AWAY = 3.4028235e38;

// How much of a light reaches p along the unit direction l from `dist` away. Rasterized:
// its shadow-map layer (-1: the light casts no shadow map, so all of it). Ray traced
// (RAY_TRACED): a shadow ray, for every light, from the including shader's ray_visibility.
#ifdef RAY_TRACED
float ray_visibility(vec3 p, vec3 l, float dist);
float light_visibility(int layer, vec3 p, vec3 l, float dist) {
    return ray_visibility(p, l, dist);
}
#else
float light_visibility(int layer, vec3 p, vec3 l, float dist) {
    return layer < 0 ? 1.0 : shadow_at(layer, p);
}
#endif

// Radiance arriving at p from a point light, the unit direction l towards it and its distance d.
vec3 point_light(Light light, vec3 p, vec3 fallback_dir, out vec3 l, out float d) {
    vec3 to_light = light.position_kind.xyz - p;
    d = length(to_light);
    // A light at the shaded point: any direction is as good; avoid 0/0.
    l = d > 1e-12 ? to_light / d : fallback_dir;
    vec3 abc = light.attenuation.xyz;
    return light.color.rgb / max(abc.x + abc.y * d + abc.z * d * d, 1e-6);
}

// A spot: a point light times its falloff and cone.
vec3 spot_light(Light light, vec3 p, vec3 fallback_dir, out vec3 l, out float d) {
    vec3 radiance = point_light(light, p, fallback_dir, l, d);
    float cos_angle = dot(-l, light.direction_shadow.xyz);
    // pow(0, 0) is undefined in GLSL: an exponent of 0 is no falloff at all.
    float e = light.attenuation.w;
    float falloff = e > 0.0 ? pow(max(cos_angle, 0.0), e) : 1.0;
    return radiance * falloff * spot_cone(cos_angle, light.cone.x, light.cone.y);
}

// A light's reflected contribution, times its visibility only where there is light to
// block: a ray tracer sends no shadow ray for a light behind the surface.
vec3 visible(vec3 unshadowed, int layer, vec3 p, vec3 l, float d) {
    return max(unshadowed.r, max(unshadowed.g, unshadowed.b)) > 0.0 ? unshadowed * light_visibility(layer, p, l, d) : vec3(0.0);
}

// fresnel_schlick with a scalar F0.
float schlick_weight(float f0, float cos_theta) {
    return f0 + (1.0 - f0) * pow(clamp(1.0 - cos_theta, 0.0, 1.0), 5.0);
}

vec3 fresnel_schlick(vec3 f0, float cos_theta) {
    return f0 + (1.0 - f0) * pow(clamp(1.0 - cos_theta, 0.0, 1.0), 5.0);
}

// A shading model as BSDF lobes (bsdf.glsl), the one definition every integrator shades
// with: the rasterizer and Whitted evaluate them towards each light, the path tracer also
// samples them. With the lights' convention (a white Lambertian surface facing a light of
// colour 1 has radiance 1), a light of colour E reflects pi f(wo, wi) cos(theta_i) E.
//   lambert:        kd / pi
//   phong, gouraud: kd / pi + ks / pi cos^n(R, wi): Phong's ks (R.V)^n N.L, a normalized
//                   Phong lobe of colour 2 ks / (n + 2)
//   blinn_phong, flat: kd / pi + ks / pi cos^n(theta_h): a normalized Blinn-Phong lobe of
//                   colour 8 ks / (n + 8)
//   ward:           kd / pi + Ward's anisotropic lobe of ks
//   pbr:            the glTF metallic-roughness BRDF: GGX (height-correlated Smith) with
//                   F0 = mix(0.04, kd, metallic), alpha = roughness^2, over a diffuse lobe
//                   (1 - metallic) kd / pi weighted by 1 - F(0.04, wo.h)
// `fresnel` (the classic models) weights the glossy lobe by F(ks, wo.h) / max(ks). Wrap
// lighting is no reflectance function (it lights points facing away from the light): the
// rasterizer and Whitted add it as its own term, the path tracer shades its Lambert part.
struct Lobes {
    Bsdf diffuse;
    Bsdf glossy;
    float diffuse_f0;    // > 0: the diffuse lobe is weighted by 1 - F(diffuse_f0, wo.h)
    vec3 glossy_fresnel; // non-zero: the glossy lobe is weighted by F(this, wo.h) / max(this)
    float p_glossy;      // the path tracer's probability of sampling the glossy lobe
    bool delta;
};

Lobes model_lobes(uint model, Material m) {
    vec3 kd = m.diffuse;
    vec3 ks = m.specular;
    float n = max(m.shininess, 0.0);
    Lobes l;
    l.diffuse = Bsdf(BSDF_LAMBERT, kd, vec2(0.0));
    l.glossy = Bsdf(BSDF_LAMBERT, vec3(0.0), vec2(0.0));
    l.diffuse_f0 = 0.0;
    l.glossy_fresnel = m.fresnel ? ks : vec3(0.0);
    l.p_glossy = 0.0;
    l.delta = false;
    if (model == MODEL_PHONG || model == MODEL_GOURAUD) {
        l.glossy = Bsdf(BSDF_PHONG, ks * (2.0 / (n + 2.0)), vec2(n, 0.0));
    } else if (model == MODEL_BLINN_PHONG || model == MODEL_FLAT) {
        l.glossy = Bsdf(BSDF_BLINN_PHONG, ks * (8.0 / (n + 8.0)), vec2(n, 0.0));
    } else if (model == MODEL_WARD) {
        l.glossy = Bsdf(BSDF_WARD, ks, max(m.ward_alpha, vec2(1e-3)));
    } else if (model == MODEL_PBR) {
        float metallic = m.metallic;
        float rough = clamp(m.roughness, 0.02, 1.0);
        l.glossy = Bsdf(BSDF_GGX, mix(vec3(0.04), kd, metallic), vec2(rough * rough, 0.0));
        l.diffuse.color = kd * (1.0 - metallic);
        l.diffuse_f0 = 0.04;
        l.glossy_fresnel = vec3(0.0);
    }
    return l;
}

// f(wo, wi) of the lobes together, in the local frame (normal +z).
vec3 lobes_eval(Lobes l, vec3 wo, vec3 wi) {
    vec3 diffuse = bsdf_eval(l.diffuse, wo, wi);
    vec3 glossy = bsdf_eval(l.glossy, wo, wi);
    if (l.diffuse_f0 > 0.0 || max(l.glossy_fresnel.r, max(l.glossy_fresnel.g, l.glossy_fresnel.b)) > 0.0) {
        vec3 h = wo + wi;
        float c = dot(h, h) > 0.0 ? clamp(dot(wo, normalize(h)), 0.0, 1.0) : 1.0;
        if (l.diffuse_f0 > 0.0) {
            diffuse *= 1.0 - schlick_weight(l.diffuse_f0, c);
        }
        vec3 ks = l.glossy_fresnel;
        if (max(ks.r, max(ks.g, ks.b)) > 0.0) {
            glossy *= fresnel_schlick(ks, c) / max(ks.r, max(ks.g, ks.b));
        }
    }
    return diffuse + glossy;
}

// A unit tangent frame about n, along t where t is not parallel to n (Ward's anisotropy
// follows it), else any.
void shading_frame(vec3 n, vec3 t, out vec3 tx, out vec3 ty) {
    // Relative: Ward's tangent comes unnormalized (y x n, scaled by the instance).
    vec3 along = t - n * dot(n, t);
    if (dot(along, along) > 1e-12 * dot(t, t)) {
        tx = normalize(along);
        ty = cross(n, tx);
    } else {
        bsdf_basis(n, tx, ty);
    }
}

// pi f(v, l) cos(theta_l) of one light's direction l, from the lobes in the frame (tx, ty, n).
// v may lie a little below an interpolated normal's horizon at a silhouette: shaded as just
// above it, as the rasterizer always has.
vec3 brdf_times_cos(uint model, Material m, Lobes lobes, vec3 n, vec3 tx, vec3 ty, vec3 v, vec3 l) {
    float nl = dot(n, l);
    if (model == MODEL_WRAP) {
        float w = m.wrap;
        return m.diffuse * max((nl + w) / (1.0 + w), 0.0);
    }
    if (nl <= 0.0) {
        return vec3(0.0);
    }
    vec3 wo = vec3(dot(v, tx), dot(v, ty), max(dot(v, n), 1e-4));
    vec3 wi = vec3(dot(l, tx), dot(l, ty), nl);
    return PI * lobes_eval(lobes, wo, wi) * nl;
}

// Light reflected towards v at p, summed over every light of the scene.
vec3 reflected_light(uint model, Material m, vec3 p, vec3 n, vec3 t, vec3 v) {
    Lobes lobes = model_lobes(model, m);
    vec3 tx;
    vec3 ty;
    shading_frame(n, t, tx, ty);
    vec3 sum = vec3(0.0);
    vec3 l;
    float d;
    for (uint i = 0u; i < DIRECTIONAL_SHADOWED; ++i) {
        Light light = b_lights.items[i];
        l = -light.direction_shadow.xyz;
        sum += visible(light.color.rgb * brdf_times_cos(model, m, lobes, n, tx, ty, v, l), int(i), p, l, FAR_AWAY);
    }
    for (uint i = 0u; i < DIRECTIONAL; ++i) {
        Light light = b_lights.items[FIRST_DIRECTIONAL + i];
        l = -light.direction_shadow.xyz;
        sum += visible(light.color.rgb * brdf_times_cos(model, m, lobes, n, tx, ty, v, l), -1, p, l, FAR_AWAY);
    }
    for (uint i = 0u; i < POINT; ++i) {
        vec3 radiance = point_light(b_lights.items[FIRST_POINT + i], p, n, l, d);
        sum += visible(radiance * brdf_times_cos(model, m, lobes, n, tx, ty, v, l), -1, p, l, d);
    }
    for (uint i = 0u; i < SPOT_SHADOWED; ++i) {
        vec3 radiance = spot_light(b_lights.items[FIRST_SPOT_SHADOWED + i], p, n, l, d);
        sum += visible(radiance * brdf_times_cos(model, m, lobes, n, tx, ty, v, l), int(DIRECTIONAL_SHADOWED + i), p, l, d);
    }
    for (uint i = 0u; i < SPOT; ++i) {
        vec3 radiance = spot_light(b_lights.items[FIRST_SPOT + i], p, n, l, d);
        sum += visible(radiance * brdf_times_cos(model, m, lobes, n, tx, ty, v, l), -1, p, l, d);
    }
    return sum;
}

vec3 ambient_and_emissive(Material m) {
    return m.ambient * u_frame.ambient.rgb + m.emission;
}
