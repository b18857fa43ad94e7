#version 460
// variants: barycentric=BARYCENTRIC
// The wireframe overlay: every opaque triangle's edges over the picture, placed as
// forward.vert places them (the pipeline's slope-scaled depth bias pulls them towards the eye
// so that they win the depth test against their own surface and lose it to what is in front).
// LINES (no define): polygon mode LINE draws the edges. BARYCENTRIC: for devices without
// fillModeNonSolid the triangles are drawn filled, non-indexed, each vertex pulled from the
// scene's vertex and index buffers (bound as storage buffers) and given its corner of the
// barycentric coordinates; the fragment shader keeps what lies near an edge.
#include "scene.glsl"

#ifdef BARYCENTRIC
layout(std430, set = 0, binding = 9) readonly buffer Vertices { float f[]; } b_vertices;
layout(std430, set = 0, binding = 10) readonly buffer Indices { uint i[]; } b_indices;
layout(push_constant) uniform Draw { int vertex_offset; } u_draw;
layout(location = 0) out vec3 v_barycentric;
// MeshVertex: position, normal, uv: 8 floats.
const int VERTEX_FLOATS = 8;
#else
layout(location = 0) in vec3 a_position;
#endif

layout(location = 8) in vec4 i_row0;
layout(location = 9) in vec4 i_row1;
layout(location = 10) in vec4 i_row2;

void main() {
    Instance inst;
    inst.rows[0] = i_row0;
    inst.rows[1] = i_row1;
    inst.rows[2] = i_row2;
    inst.info = uvec4(0u);
#ifdef BARYCENTRIC
    int v = (int(b_indices.i[gl_VertexIndex]) + u_draw.vertex_offset) * VERTEX_FLOATS;
    vec3 position = vec3(b_vertices.f[v], b_vertices.f[v + 1], b_vertices.f[v + 2]);
    int corner = gl_VertexIndex % 3;
    v_barycentric = vec3(corner == 0, corner == 1, corner == 2);
#else
    vec3 position = a_position;
#endif
    gl_Position = u_frame.view_proj * vec4(instance_point(inst, position), 1.0);
}
