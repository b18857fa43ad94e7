// Procedural textures: gradient noise, fBm, marble, wood, a filtered checkerboard.
// src/scene/procedural.rs is the same code in Rust; tests/procedural.rs checks they agree.
#include "ids.glsl"

// A lattice point's hash (integer only, so GPU and CPU agree exactly).
uint lattice_hash(ivec3 p) {
    uint h = uint(p.x) * 0x8da6b343u ^ uint(p.y) * 0xd8163841u ^ uint(p.z) * 0xcb1ab31fu;
    h ^= h >> 16;
    h *= 0x7feb352du;
    h ^= h >> 15;
    h *= 0x846ca68bu;
    h ^= h >> 16;
    return h;
}

// One of Perlin's 12 edge gradients.
vec3 lattice_gradient(uint h) {
    switch (h % 12u) {
        case 0u: return vec3(1, 1, 0);
        case 1u: return vec3(-1, 1, 0);
        case 2u: return vec3(1, -1, 0);
        case 3u: return vec3(-1, -1, 0);
        case 4u: return vec3(1, 0, 1);
        case 5u: return vec3(-1, 0, 1);
        case 6u: return vec3(1, 0, -1);
        case 7u: return vec3(-1, 0, -1);
        case 8u: return vec3(0, 1, 1);
        case 9u: return vec3(0, -1, 1);
        case 10u: return vec3(0, 1, -1);
        default: return vec3(0, -1, -1);
    }
}

// Perlin's improved gradient noise (quintic fade), about -1..1.
float gradient_noise(vec3 p) {
    vec3 fl = floor(p);
    ivec3 i = ivec3(fl);
    vec3 f = p - fl;
    vec3 u = f * f * f * (f * (f * 6.0 - 15.0) + 10.0);
    float n[8];
    for (int c = 0; c < 8; ++c) {
        ivec3 o = ivec3(c & 1, (c >> 1) & 1, (c >> 2) & 1);
        n[c] = dot(lattice_gradient(lattice_hash(i + o)), f - vec3(o));
    }
    float x00 = mix(n[0], n[1], u.x), x10 = mix(n[2], n[3], u.x);
    float x01 = mix(n[4], n[5], u.x), x11 = mix(n[6], n[7], u.x);
    return mix(mix(x00, x10, u.y), mix(x01, x11, u.y), u.z);
}

// Fractal sum of octaves: frequency x2, amplitude x0.5 each.
float fbm(vec3 p, int octaves) {
    float sum = 0.0, amplitude = 0.5, frequency = 1.0;
    for (int o = 0; o < octaves; ++o) {
        sum += amplitude * gradient_noise(p * frequency);
        frequency *= 2.0;
        amplitude *= 0.5;
    }
    return sum;
}

// The box-filtered 3D checkerboard over a footprint of width w (the integral of the
// square wave, so it fades to grey rather than aliasing where checks get small). Cells are
// centred on integers, so a plane through the origin is not on a cell boundary.
float filtered_checker(vec3 p, vec3 w) {
    p += 0.5;
    w = max(w, vec3(1e-6));
    vec3 i = 2.0 * (abs(fract((p - 0.5 * w) * 0.5) - 0.5) - abs(fract((p + 0.5 * w) * 0.5) - 0.5)) / w;
    return 0.5 - 0.5 * i.x * i.y * i.z;
}

// 0..1: which of the two colours, at object-space point p already scaled; `w` is the
// point's screen footprint (for the checker only).
float procedural_mix(uint kind, vec3 p, vec3 w, int octaves, float turbulence) {
    if (kind == PROC_CHECKER) {
        return filtered_checker(p, w);
    } else if (kind == PROC_NOISE) {
        return clamp(0.5 + 0.5 * fbm(p, octaves), 0.0, 1.0);
    } else if (kind == PROC_MARBLE) {
        return 0.5 + 0.5 * sin(p.x * 3.0 + turbulence * fbm(p, octaves) * 6.0);
    } else {
        float r = length(p.xy) * 4.0 + turbulence * fbm(p, octaves);
        return fract(r);
    }
}
