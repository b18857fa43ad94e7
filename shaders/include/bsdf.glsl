// BSDFs with importance sampling in the local shading frame (normal +z): the GPU side of
// src/gi/bsdf.rs, line for line (tests/bsdf.rs compares the two on the same numbers). The
// formulas are in docs/global-illumination.md.
#ifndef ASHLAR_BSDF_GLSL
#define ASHLAR_BSDF_GLSL
#include "ids.glsl"

const float BSDF_PI = 3.14159265358979;

struct Bsdf {
    uint kind;
    vec3 color;   // albedo, ks, F0 or kr
    vec2 params;  // exponent; alpha_x, alpha_y; alpha; ior
};

struct BsdfSample {
    vec3 wi;
    float pdf;
    vec3 weight;
    bool delta;
};

vec3 bsdf_reflect(vec3 wo) {
    return vec3(-wo.x, -wo.y, wo.z);
}

// An orthonormal basis with n as its third axis (Duff et al. 2017).
void bsdf_basis(vec3 n, out vec3 t, out vec3 b) {
    float s = n.z >= 0.0 ? 1.0 : -1.0;
    float a = -1.0 / (s + n.z);
    float c = n.x * n.y * a;
    t = vec3(1.0 + s * n.x * n.x * a, s * c, -s * n.x);
    b = vec3(c, s + n.y * n.y * a, -n.y);
}

vec3 cosine_hemisphere(vec2 u) {
    float r = sqrt(u.x);
    float phi = 2.0 * BSDF_PI * u.y;
    return vec3(r * cos(phi), r * sin(phi), sqrt(max(1.0 - u.x, 0.0)));
}

vec3 power_cosine(vec3 axis, float n, vec2 u) {
    float c = pow(u.x, 1.0 / (n + 1.0));
    float s = sqrt(max(1.0 - c * c, 0.0));
    float phi = 2.0 * BSDF_PI * u.y;
    vec3 t, b;
    bsdf_basis(axis, t, b);
    return normalize(t * (s * cos(phi)) + b * (s * sin(phi)) + axis * c);
}

float power_cosine_pdf(float n, float c) {
    return c <= 0.0 ? 0.0 : (n + 1.0) / (2.0 * BSDF_PI) * pow(c, n);
}

// The half vector of wo and wi on the +z side; false when they are opposite.
bool half_up(vec3 wo, vec3 wi, out vec3 h) {
    h = wo + wi;
    float len = length(h);
    if (!(len > 1e-7)) {
        return false;
    }
    h /= len;
    h = h.z < 0.0 ? -h : h;
    return true;
}

// Unpolarized dielectric Fresnel reflectance for cos theta on the incident side and
// eta = n_incident / n_transmitted; 1 past the critical angle.
float fresnel_dielectric_exact(float cos_i, float eta) {
    float sin2_t = eta * eta * max(1.0 - cos_i * cos_i, 0.0);
    if (sin2_t >= 1.0) {
        return 1.0;
    }
    float cos_t = sqrt(1.0 - sin2_t);
    float rs = (eta * cos_i - cos_t) / (eta * cos_i + cos_t);
    float rp = (cos_i - eta * cos_t) / (cos_i + eta * cos_t);
    return 0.5 * (rs * rs + rp * rp);
}

float ggx_d(float alpha, vec3 h) {
    if (h.z <= 0.0) {
        return 0.0;
    }
    float a2 = alpha * alpha;
    float t = h.z * h.z * (a2 - 1.0) + 1.0;
    return a2 / (BSDF_PI * t * t);
}

float ggx_lambda(float alpha, vec3 w) {
    float c2 = w.z * w.z;
    if (c2 >= 1.0) {
        return 0.0;
    }
    float tan2 = (1.0 - c2) / max(c2, 1e-12);
    return 0.5 * (sqrt(1.0 + alpha * alpha * tan2) - 1.0);
}

float ggx_g1(float alpha, vec3 w) {
    return 1.0 / (1.0 + ggx_lambda(alpha, w));
}

vec3 ggx_sample_visible(float alpha, vec3 wo, vec2 u) {
    vec3 vh = normalize(vec3(alpha * wo.x, alpha * wo.y, wo.z));
    float len2 = vh.x * vh.x + vh.y * vh.y;
    vec3 t1 = len2 > 0.0 ? vec3(-vh.y, vh.x, 0.0) / sqrt(len2) : vec3(1.0, 0.0, 0.0);
    vec3 t2 = cross(vh, t1);
    float r = sqrt(u.x);
    float phi = 2.0 * BSDF_PI * u.y;
    float p1 = r * cos(phi);
    float s = 0.5 * (1.0 + vh.z);
    float p2 = (1.0 - s) * sqrt(max(1.0 - p1 * p1, 0.0)) + s * r * sin(phi);
    vec3 nh = t1 * p1 + t2 * p2 + vh * sqrt(max(1.0 - p1 * p1 - p2 * p2, 0.0));
    return normalize(vec3(alpha * nh.x, alpha * nh.y, max(nh.z, 1e-7)));
}

float ward_half_pdf(float ax, float ay, vec3 h) {
    if (h.z <= 0.0) {
        return 0.0;
    }
    float c2 = h.z * h.z;
    float e = (h.x * h.x / (ax * ax) + h.y * h.y / (ay * ay)) / c2;
    return exp(-e) / (BSDF_PI * ax * ay * c2 * h.z);
}

vec3 ward_sample_half(float ax, float ay, vec2 u) {
    float phi = atan(ay / ax * tan(2.0 * BSDF_PI * u.y));
    if (u.y > 0.25 && u.y <= 0.75) {
        phi += BSDF_PI;
    } else if (u.y > 0.75) {
        phi += 2.0 * BSDF_PI;
    }
    float c = cos(phi);
    float s = sin(phi);
    float tan2 = -log(max(1.0 - u.x, 1e-30)) / (c * c / (ax * ax) + s * s / (ay * ay));
    float cos_t = 1.0 / sqrt(1.0 + tan2);
    float sin_t = sqrt(max(1.0 - cos_t * cos_t, 0.0));
    return vec3(sin_t * c, sin_t * s, cos_t);
}

bool bsdf_is_delta(Bsdf b) {
    return b.kind == BSDF_MIRROR || b.kind == BSDF_DIELECTRIC;
}

vec3 bsdf_eval(Bsdf b, vec3 wo, vec3 wi) {
    float co = wo.z;
    float ci = wi.z;
    if (!(co > 0.0 && ci > 0.0)) {
        return vec3(0.0);
    }
    if (b.kind == BSDF_LAMBERT) {
        return b.color / BSDF_PI;
    } else if (b.kind == BSDF_PHONG) {
        float n = b.params.x;
        return b.color * ((n + 2.0) / (2.0 * BSDF_PI) * pow(max(dot(bsdf_reflect(wo), wi), 1e-30), n));
    } else if (b.kind == BSDF_BLINN_PHONG) {
        float n = b.params.x;
        vec3 h = normalize(wo + wi);
        return b.color * ((n + 8.0) / (8.0 * BSDF_PI) * pow(max(h.z, 1e-30), n));
    } else if (b.kind == BSDF_WARD) {
        float ax = b.params.x;
        float ay = b.params.y;
        vec3 h = normalize(wo + wi);
        float e = (h.x * h.x / (ax * ax) + h.y * h.y / (ay * ay)) / (h.z * h.z);
        return b.color * (exp(-e) / (4.0 * BSDF_PI * ax * ay * sqrt(co * ci)));
    } else if (b.kind == BSDF_GGX) {
        float alpha = b.params.x;
        vec3 h = normalize(wo + wi);
        vec3 f = b.color + (1.0 - b.color) * pow(1.0 - clamp(dot(wo, h), 0.0, 1.0), 5.0);
        float g = 1.0 / (1.0 + ggx_lambda(alpha, wo) + ggx_lambda(alpha, wi));
        return f * (ggx_d(alpha, h) * g / (4.0 * co * ci));
    }
    return vec3(0.0);
}

float bsdf_pdf(Bsdf b, vec3 wo, vec3 wi) {
    if (wo.z <= 0.0) {
        return 0.0;
    }
    vec3 h;
    if (b.kind == BSDF_LAMBERT) {
        return max(wi.z, 0.0) / BSDF_PI;
    } else if (b.kind == BSDF_PHONG) {
        return power_cosine_pdf(b.params.x, dot(bsdf_reflect(wo), wi));
    } else if (b.kind == BSDF_BLINN_PHONG) {
        return half_up(wo, wi, h) ? power_cosine_pdf(b.params.x, h.z) / (4.0 * abs(dot(wo, h))) : 0.0;
    } else if (b.kind == BSDF_WARD) {
        return half_up(wo, wi, h) ? ward_half_pdf(b.params.x, b.params.y, h) / (4.0 * abs(dot(wo, h))) : 0.0;
    } else if (b.kind == BSDF_GGX) {
        if (!half_up(wo, wi, h) || dot(wo, h) <= 0.0) {
            return 0.0;
        }
        return ggx_g1(b.params.x, wo) * ggx_d(b.params.x, h) / (4.0 * wo.z);
    }
    return 0.0;
}

bool bsdf_weighted(Bsdf b, vec3 wo, vec3 wi, out BsdfSample s) {
    float pdf = bsdf_pdf(b, wo, wi);
    vec3 weight = (pdf > 0.0 && wi.z > 0.0) ? bsdf_eval(b, wo, wi) * wi.z / pdf : vec3(0.0);
    s = BsdfSample(wi, pdf, weight, false);
    return !(isinf(pdf) || isnan(pdf) || any(isinf(weight)) || any(isnan(weight)));
}

// A direction for wo (above the surface, but for the dielectric) from u and lobe in [0, 1).
bool bsdf_sample(Bsdf b, vec3 wo, vec2 u, float lobe, out BsdfSample s) {
    s = BsdfSample(vec3(0.0), 0.0, vec3(0.0), false);
    if (!(wo.z > 0.0 || b.kind == BSDF_DIELECTRIC) || any(isnan(wo))) {
        return false;
    }
    if (b.kind == BSDF_LAMBERT) {
        return bsdf_weighted(b, wo, cosine_hemisphere(u), s);
    } else if (b.kind == BSDF_PHONG) {
        return bsdf_weighted(b, wo, power_cosine(bsdf_reflect(wo), b.params.x, u), s);
    } else if (b.kind == BSDF_BLINN_PHONG || b.kind == BSDF_WARD || b.kind == BSDF_GGX) {
        vec3 h = b.kind == BSDF_BLINN_PHONG ? power_cosine(vec3(0.0, 0.0, 1.0), b.params.x, u)
               : b.kind == BSDF_WARD ? ward_sample_half(b.params.x, b.params.y, u)
               : ggx_sample_visible(b.params.x, wo, u);
        return bsdf_weighted(b, wo, 2.0 * dot(wo, h) * h - wo, s);
    } else if (b.kind == BSDF_MIRROR) {
        s = BsdfSample(bsdf_reflect(wo), 1.0, b.color, true);
        return true;
    }
    // The smooth dielectric.
    bool entering = wo.z > 0.0;
    float ior = b.params.x;
    float eta = entering ? 1.0 / ior : ior;
    float cos_i = abs(wo.z);
    float f = fresnel_dielectric_exact(cos_i, eta);
    if (lobe < f) {
        s = BsdfSample(bsdf_reflect(wo), f, vec3(1.0), true);
        return true;
    }
    float sin2_t = eta * eta * max(1.0 - cos_i * cos_i, 0.0);
    float cos_t = sqrt(max(1.0 - sin2_t, 0.0));
    vec3 n = entering ? vec3(0.0, 0.0, 1.0) : vec3(0.0, 0.0, -1.0);
    s = BsdfSample(normalize(-wo * eta + n * (eta * cos_i - cos_t)), 1.0 - f, vec3(eta * eta), true);
    return true;
}
#endif
