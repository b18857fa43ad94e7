#version 460
// variants: barycentric=BARYCENTRIC
// The wireframe overlay's colour. BARYCENTRIC: a fragment is kept within WIDTH pixels of an
// edge, measured by how fast each barycentric coordinate changes across a pixel: half a
// pixel on each side of an edge two triangles share, so about as wide as a 1-px line.
layout(constant_id = 1) const float RED = 0.0;
layout(constant_id = 2) const float GREEN = 0.0;
layout(constant_id = 3) const float BLUE = 0.0;
#ifdef BARYCENTRIC
layout(location = 0) in vec3 v_barycentric;
const float WIDTH = 0.5;
#endif
layout(location = 0) out vec4 o_color;

void main() {
#ifdef BARYCENTRIC
    vec3 pixels = v_barycentric / max(fwidth(v_barycentric), vec3(1e-9));
    if (min(pixels.x, min(pixels.y, pixels.z)) > WIDTH) {
        discard;
    }
#endif
    o_color = vec4(RED, GREEN, BLUE, 1.0);
}
