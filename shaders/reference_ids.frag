#version 460
// The reference comparison (harness/reference_raster.rs): the triangle id exact (flat, from
// the provoking vertex: a constant interpolated across a sliver in f32 can round to its
// neighbour's id), and clip z and w interpolated, whose quotient is the fragment's depth.
layout(location = 0) in vec3 v_color;
layout(location = 1) flat in vec2 v_uv;
layout(location = 0) out vec4 o_color;

void main() {
    o_color = vec4(v_uv.x, v_color.g, v_color.b, 1.0);
}
