// Fragment-shader side of procedural textures: the object-space position from
// forward.procedural.vert and the pattern's colour. Needs scene.glsl.
#include "noise.glsl"
layout(location = 7) in vec3 v_object;

// The procedural pattern's colour. The footprint comes from the varying's derivative and is
// scaled afterwards (see sample_scaled).
vec3 procedural_color(Material m) {
    float scale = m.pattern_scale;
    vec3 w = fwidth(v_object) * scale;
    float t = procedural_mix(m.pattern, v_object * scale, w, m.pattern_octaves, m.pattern_turbulence);
    return mix(m.pattern_a, m.pattern_b, t);
}
