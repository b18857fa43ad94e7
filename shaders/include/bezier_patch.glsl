// Bicubic Bezier patches: the Bernstein basis and its derivatives, and a patch's point and
// unit normal (with the limit at degenerate corners), for the tessellation evaluation shaders.
// Mirrored by scene::patches in Rust.

vec4 bernstein(float t) {
    float s = 1.0 - t;
    return vec4(s * s * s, 3.0 * s * s * t, 3.0 * s * t * t, t * t * t);
}

vec4 bernstein_derivative(float t) {
    float s = 1.0 - t;
    return vec4(-3.0 * s * s, 3.0 * s * s - 6.0 * s * t, 6.0 * s * t - 3.0 * t * t, 3.0 * t * t);
}

// Control points row by row: cp[4 i + j] at u = j / 3, v = i / 3.
vec3 combine(vec3 cp[16], vec4 bu, vec4 bv) {
    vec3 p = vec3(0.0);
    for (int i = 0; i < 4; i++) {
        vec3 row = cp[4 * i] * bu.x + cp[4 * i + 1] * bu.y + cp[4 * i + 2] * bu.z + cp[4 * i + 3] * bu.w;
        p += row * bv[i];
    }
    return p;
}

vec3 patch_point(vec3 cp[16], float u, float v) {
    return combine(cp, bernstein(u), bernstein(v));
}

vec3 unit_cross(vec3 cp[16], float u, float v) {
    vec3 n = cross(combine(cp, bernstein_derivative(u), bernstein(v)), combine(cp, bernstein(u), bernstein_derivative(v)));
    return dot(n, n) > 0.0 ? normalize(n) : vec3(0.0);
}

// The unit normal from dp/du x dp/dv (pu, pv given); where that vanishes, the limit
// 2 n(h) - n(2h) from inside the patch along v, else u, else the diagonal.
vec3 patch_normal(vec3 cp[16], float u, float v, vec3 pu, vec3 pv) {
    vec3 n = cross(pu, pv);
    float scale = max(max(length(pu), length(pv)), 1.0);
    if (length(n) > 1e-5 * scale * scale) {
        return normalize(n);
    }
    float h = 1.0 / 1024.0;
    float sv = v + 2.0 * h <= 1.0 ? h : -h;
    float su = u + 2.0 * h <= 1.0 ? h : -h;
    vec3 a = unit_cross(cp, u, v + sv), b = unit_cross(cp, u, v + 2.0 * sv);
    if (dot(a, a) == 0.0 || dot(b, b) == 0.0) {
        a = unit_cross(cp, u + su, v);
        b = unit_cross(cp, u + 2.0 * su, v);
    }
    if (dot(a, a) == 0.0 || dot(b, b) == 0.0) {
        a = unit_cross(cp, u + su, v + sv);
        b = unit_cross(cp, u + 2.0 * su, v + 2.0 * sv);
    }
    vec3 limit = 2.0 * a - b;
    return dot(limit, limit) > 0.0 ? normalize(limit) : vec3(0.0, 1.0, 0.0);
}

