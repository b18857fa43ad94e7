// The light buffer (set 0, binding 3) and the shading models. Needs scene.glsl.
#include "ids.glsl"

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

vec3 brdf_times_cos(uint model, Material m, vec3 n, vec3 t, vec3 v, vec3 l);

// A light's reflected contribution, times its visibility only where there is light to
// block: a ray tracer sends no shadow ray for a light behind the surface.
vec3 visible(vec3 unshadowed, int layer, vec3 p, vec3 l, float d) {
    return max(unshadowed.r, max(unshadowed.g, unshadowed.b)) > 0.0 ? unshadowed * light_visibility(layer, p, l, d) : vec3(0.0);
}

// Light reflected towards v at p, summed over every light of the scene.
vec3 reflected_light(uint model, Material m, vec3 p, vec3 n, vec3 t, vec3 v) {
    vec3 sum = vec3(0.0);
    vec3 l;
    float d;
    for (uint i = 0u; i < DIRECTIONAL_SHADOWED; ++i) {
        Light light = b_lights.items[i];
        l = -light.direction_shadow.xyz;
        sum += visible(light.color.rgb * brdf_times_cos(model, m, n, t, v, l), int(i), p, l, FAR_AWAY);
    }
    for (uint i = 0u; i < DIRECTIONAL; ++i) {
        Light light = b_lights.items[FIRST_DIRECTIONAL + i];
        l = -light.direction_shadow.xyz;
        sum += visible(light.color.rgb * brdf_times_cos(model, m, n, t, v, l), -1, p, l, FAR_AWAY);
    }
    for (uint i = 0u; i < POINT; ++i) {
        vec3 radiance = point_light(b_lights.items[FIRST_POINT + i], p, n, l, d);
        sum += visible(radiance * brdf_times_cos(model, m, n, t, v, l), -1, p, l, d);
    }
    for (uint i = 0u; i < SPOT_SHADOWED; ++i) {
        vec3 radiance = spot_light(b_lights.items[FIRST_SPOT_SHADOWED + i], p, n, l, d);
        sum += visible(radiance * brdf_times_cos(model, m, n, t, v, l), int(DIRECTIONAL_SHADOWED + i), p, l, d);
    }
    for (uint i = 0u; i < SPOT; ++i) {
        vec3 radiance = spot_light(b_lights.items[FIRST_SPOT + i], p, n, l, d);
        sum += visible(radiance * brdf_times_cos(model, m, n, t, v, l), -1, p, l, d);
    }
    return sum;
}

vec3 fresnel_schlick(vec3 f0, float cos_theta) {
    return f0 + (1.0 - f0) * pow(clamp(1.0 - cos_theta, 0.0, 1.0), 5.0);
}

// pow that is defined at 0^0 (= 1 for shininess 0) and never NaN for huge exponents.
float safe_pow(float x, float e) {
    return pow(max(x, 1e-30), e);
}

// Light reflected towards v by one light, for every model but unlit.
// n, v, l unit; t unit tangent (Ward); radiance arriving.
vec3 brdf_times_cos(uint model, Material m, vec3 n, vec3 t, vec3 v, vec3 l) {
    vec3 kd = m.diffuse_opacity.rgb;
    vec3 ks = m.specular_shininess.rgb;
    float shininess = m.specular_shininess.w;
    bool fresnel = m.params.w > 0.5;
    float nl = dot(n, l);
    if (model == MODEL_WRAP) {
        float w = m.params.x;
        return kd * max((nl + w) / (1.0 + w), 0.0);
    }
    if (nl <= 0.0) {
        return vec3(0.0);
    }
    vec3 h = normalize(l + v);
    if (model == MODEL_LAMBERT) {
        return kd * nl;
    }
    if (model == MODEL_PBR) {
        float metallic = m.ambient_metallic.w;
        float rough = clamp(m.emissive_roughness.w, 0.02, 1.0);
        float a2 = rough * rough * rough * rough;
        float nv = max(dot(n, v), 1e-4);
        float nh = max(dot(n, h), 0.0);
        vec3 f0 = mix(vec3(0.04), kd, metallic);
        vec3 f = fresnel_schlick(f0, max(dot(h, v), 0.0));
        float dd = nh * nh * (a2 - 1.0) + 1.0;
        float d = a2 / (PI * dd * dd);
        float k = (rough + 1.0) * (rough + 1.0) / 8.0;
        float g = (nl / (nl * (1.0 - k) + k)) * (nv / (nv * (1.0 - k) + k));
        vec3 spec = d * g * f / (4.0 * nl * nv);
        vec3 diffuse = (1.0 - f) * (1.0 - metallic) * kd / PI;
        // Scaled by pi so that a white Lambertian surface matches the lambert model.
        return PI * (diffuse + spec) * nl;
    }
    vec3 spec;
    if (model == MODEL_PHONG || model == MODEL_GOURAUD) {
        vec3 r = reflect(-l, n);
        spec = ks * safe_pow(dot(r, v), shininess);
    } else if (model == MODEL_WARD) {
        float ax = max(m.params.y, 1e-3);
        float ay = max(m.params.z, 1e-3);
        vec3 b = cross(n, t);
        float nv = max(dot(n, v), 1e-4);
        float nh = max(dot(n, h), 1e-4);
        float ht = dot(h, t) / ax;
        float hb = dot(h, b) / ay;
        float e = -(ht * ht + hb * hb) / (nh * nh);
        spec = ks * exp(e) / (4.0 * PI * ax * ay * sqrt(nl * nv));
    } else {
        // Blinn-Phong, and flat (Blinn-Phong with the face normal).
        spec = ks * safe_pow(dot(n, h), shininess);
    }
    if (fresnel) {
        spec *= fresnel_schlick(ks, max(dot(h, v), 0.0)) / max(max(ks.r, max(ks.g, ks.b)), 1e-4);
    }
    return kd * nl + spec * nl;
}

vec3 ambient_and_emissive(Material m) {
    return m.ambient_metallic.rgb * u_frame.ambient.rgb + m.emissive_roughness.rgb;
}
