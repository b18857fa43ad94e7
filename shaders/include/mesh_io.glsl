// Interface between mesh.vert and the fragment shaders that follow it.
#ifdef VERTEX_SHADER
#define VARYING out
#else
#define VARYING in
#endif
layout(location = 0) VARYING vec3 v_color;
layout(location = 1) VARYING vec2 v_uv;
