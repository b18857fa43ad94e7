// Fragment-shader texture helpers.
// Samples with a UV scale read from the material buffer. Gradients come from the
// interpolated UV and are scaled afterwards: lanes that only help a quad compute
// derivatives (at triangle edges) may not see buffer loads (llvmpipe reads them as 0),
// and a derivative of `uv * scale` would then pick a far too coarse mip level.
vec4 sample_scaled(sampler2D t, vec2 uv, vec2 scale) {
    return textureGrad(t, uv * scale, dFdx(uv) * scale, dFdy(uv) * scale);
}
