#version 460
// variants: shadows=SHADOWS | diffuse=DIFFUSE_MAP | normal=NORMAL_MAP | bump=BUMP_MAP | procedural=PROCEDURAL | env=ENVIRONMENT
// Per-fragment lighting for every lit model but Gouraud; the model is a specialization
// constant, so each pipeline holds only the code of its own model.
#include "scene.glsl"
#include "sampling.glsl"
#include "lights.glsl"

layout(constant_id = 0) const uint MODEL = MODEL_BLINN_PHONG;

#ifdef SHADOWS
layout(set = 0, binding = 4) uniform sampler2DArrayShadow u_shadow_maps;
layout(std430, set = 0, binding = 5) readonly buffer Shadows { mat4 items[]; } b_shadows;

// 3x3 percentage-closer filtering; each tap is itself a 2x2 bilinear compare.
float shadow_at(int layer, vec3 p) {
    vec4 s = b_shadows.items[layer] * vec4(p, 1.0);
    vec3 ndc = s.xyz / s.w;
    vec2 uv = ndc.xy * 0.5 + 0.5;
    if (any(lessThan(uv, vec2(0.0))) || any(greaterThan(uv, vec2(1.0))) || ndc.z < 0.0 || ndc.z > 1.0) {
        return 1.0;
    }
    vec2 texel = 1.0 / vec2(textureSize(u_shadow_maps, 0).xy);
    // The rasterizer's bias is relative to the stored depth's float exponent and the slope:
    // for a surface square to the light (slope 0) it is a few units in the last place, less
    // than the receiver's own rounding from another transform and interpolation, and the
    // surface shadows itself in stripes. A constant 1e-5 of the light's depth range (a few
    // hundredths of a millimetre in a scene 10 m across) keeps it lit.
    float ref = ndc.z + 1e-5;
    float lit = 0.0;
    for (int y = -1; y <= 1; ++y) {
        for (int x = -1; x <= 1; ++x) {
            lit += texture(u_shadow_maps, vec4(uv + vec2(x, y) * texel, float(layer), ref));
        }
    }
    return lit / 9.0;
}
#else
float shadow_at(int layer, vec3 p) {
    return 1.0;
}
#endif

layout(location = 0) in vec3 v_position;
layout(location = 1) in vec3 v_normal;
layout(location = 2) in vec3 v_tangent;
layout(location = 3) in vec2 v_uv;
layout(location = 4) flat in uint v_material;
layout(location = 0) out vec4 o_color;

// The material's maps, set 1: bound per material, only in the variants that use them.
#ifdef DIFFUSE_MAP
layout(set = 1, binding = 0) uniform sampler2D u_diffuse_map;
#endif
#ifdef PROCEDURAL
#include "procedural.glsl"
#endif
#ifdef ENVIRONMENT
layout(set = 0, binding = 6) uniform samplerCube u_environment;

// Environment mapping in world orientation (the view vector v from view_vector): R = I - 2(N.I)N as GLSL's reflect, T by Snell's law, mixed by
// Fresnel-Schlick with F0 = ((n - 1) / (n + 1))^2.
vec3 environment_term(Material m, vec3 tint, vec3 n, vec3 v) {
    uint mode = m.environment;
    float ior = m.ior;
    vec3 i = -v;
    vec3 reflected = texture(u_environment, reflect(i, n)).rgb;
    vec3 t = refract(i, n, 1.0 / ior);
    // Total internal reflection gives t = 0: all is reflected then.
    vec3 refracted = dot(t, t) > 0.0 ? texture(u_environment, t).rgb : reflected;
    if (mode == ENV_REFLECT) {
        return m.specular * reflected;
    } else if (mode == ENV_REFRACT) {
        return tint * refracted;
    }
    float f0 = (ior - 1.0) / (ior + 1.0);
    float f = f0 * f0 + (1.0 - f0 * f0) * pow(clamp(1.0 - dot(n, v), 0.0, 1.0), 5.0);
    return mix(tint * refracted, reflected, f);
}
#endif
#ifdef NORMAL_MAP
layout(set = 1, binding = 1) uniform sampler2D u_normal_map;
layout(location = 6) in float v_handedness;
#endif
#ifdef BUMP_MAP
layout(set = 1, binding = 2) uniform sampler2D u_bump_map;

// Bump mapping without tangents (Mikkelsen 2010, "Bump Mapping Unparametrized Surfaces on
// the GPU"): the height's screen-space slope tilts the normal. The slope comes from
// height_and_slope, for the reason given there.
vec3 bumped(vec3 p, vec3 n, vec2 slope, float scale) {
    vec3 dpdx = dFdx(p);
    vec3 dpdy = dFdy(p);
    vec3 r1 = cross(dpdy, n);
    vec3 r2 = cross(n, dpdx);
    float det = dot(dpdx, r1);
    vec3 grad = sign(det) * scale * (slope.x * r1 + slope.y * r2);
    vec3 b = abs(det) * n - grad;
    return dot(b, b) > 0.0 ? normalize(b) : n;
}
#endif

void main() {
    Material m = material_at(v_material);
    vec3 v = view_vector(v_position);
    vec3 n;
    if (MODEL == MODEL_FLAT) {
        // The face's own normal, from how position changes across the screen.
        n = normalize(cross(dFdx(v_position), dFdy(v_position)));
        n = dot(n, v) < 0.0 ? -n : n;
    } else {
        n = normalize(v_normal);
        n = gl_FrontFacing ? n : -n;
    }
    // The tangent as given: shading_frame makes it a unit vector square to n where it can.
    vec3 t = v_tangent;
#ifdef NORMAL_MAP
    {
        t = normalize(v_tangent - n * dot(n, v_tangent));
        vec3 tn = sample_scaled(u_normal_map, v_uv, m.normal_uv).xyz * 2.0 - 1.0;
        tn.xy *= m.normal_scale;
        vec3 b = cross(n, t) * v_handedness;
        vec3 mapped = t * tn.x + b * tn.y + n * tn.z;
        n = dot(mapped, mapped) > 0.0 ? normalize(mapped) : n;
    }
#endif
#ifdef BUMP_MAP
    n = bumped(v_position, n, height_and_slope(u_bump_map, v_uv, m.bump_uv).yz, m.bump_scale);
#endif
#ifdef DIFFUSE_MAP
    vec4 texel = sample_scaled(u_diffuse_map, v_uv, m.diffuse_uv);
    m.diffuse *= texel.rgb;
    m.opacity *= texel.a;
    m.ambient *= texel.rgb;
#endif
#ifdef PROCEDURAL
    vec3 pattern = procedural_color(m);
    m.diffuse *= pattern;
    m.ambient *= pattern;
#endif
#ifdef ENVIRONMENT
    // A refracting surface transmits instead of scattering: its diffuse colour tints what
    // comes through and takes no part in the lighting.
    vec3 tint = m.diffuse;
    if (m.environment == ENV_REFRACT || m.environment == ENV_FRESNEL) {
        m.diffuse = vec3(0.0);
        m.ambient = vec3(0.0);
    }
#endif
    vec3 color = ambient_and_emissive(m) + reflected_light(MODEL, m, v_position, n, t, v);
#ifdef ENVIRONMENT
    color += environment_term(m, tint, n, v);
#endif
    o_color = vec4(color, m.opacity);
}
