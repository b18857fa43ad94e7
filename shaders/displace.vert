#version 460
// Displacement mapping, stage 1: passes the base mesh through in object space; the
// tessellation stages subdivide, displace and transform it.
layout(location = 0) in vec3 a_position;
layout(location = 1) in vec3 a_normal;
layout(location = 2) in vec2 a_uv;

layout(location = 0) out vec3 c_position;
layout(location = 1) out vec3 c_normal;
layout(location = 2) out vec2 c_uv;
layout(location = 3) flat out uint c_instance;

void main() {
    c_position = a_position;
    c_normal = a_normal;
    c_uv = a_uv;
    c_instance = gl_InstanceIndex;
}
