#version 460
layout(set = 0, binding = 0) uniform Frame {
    mat4 view_proj;
    vec4 light_dir;
    vec4 light_color;
    vec4 ambient;
    vec4 eye;
} u;
layout(push_constant) uniform Push {
    mat4 model;
    vec4 color;    // rgb diffuse, w shininess
    vec4 specular;
} p;
layout(location = 0) in vec3 v_position;
layout(location = 1) in vec3 v_normal;
layout(location = 0) out vec4 o_color;

void main() {
    vec3 n = normalize(v_normal);
    n = gl_FrontFacing ? n : -n;
    // u.ambient is already the material's ambient colour times the ambient light.
    vec3 c = u.ambient.rgb + p.color.rgb * u.light_color.rgb * max(dot(n, u.light_dir.xyz), 0.0);
    o_color = vec4(c, 1.0);
}
