// Fragment-shader texture helpers.
// Samples with a UV scale read from the material buffer. Gradients come from the
// interpolated UV and are scaled afterwards: lanes that only help a quad compute
// derivatives (at triangle edges) may not see buffer loads (llvmpipe reads them as 0),
// and a derivative of `uv * scale` would then pick a far too coarse mip level.
vec4 sample_scaled(sampler2D t, vec2 uv, vec2 scale) {
    return textureGrad(t, uv * scale, dFdx(uv) * scale, dFdy(uv) * scale);
}

// A height and its screen-space slope (dh/dx, dh/dy), from three taps in this lane: the
// slope of a sampled value by dFdx would read the helper lanes' samples, taken at a UV
// scaled by a buffer value they may not see (see above).
vec3 height_and_slope(sampler2D t, vec2 uv, vec2 scale) {
    vec2 st = uv * scale;
    vec2 dx = dFdx(uv) * scale;
    vec2 dy = dFdy(uv) * scale;
    float h = textureGrad(t, st, dx, dy).r;
    return vec3(h, textureGrad(t, st + dx, dx, dy).r - h, textureGrad(t, st + dy, dx, dy).r - h);
}
