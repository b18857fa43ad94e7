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
    vec4 color;   // rgb diffuse, w shininess
    vec4 specular;
} p;
layout(location = 0) in vec3 v_position;
layout(location = 1) in vec3 v_normal;
layout(location = 0) out vec4 o_color;

void main() {
    vec3 n = normalize(v_normal);
    n = gl_FrontFacing ? n : -n;
    vec3 v = normalize(u.eye.xyz - v_position);
    vec3 l = u.light_dir.xyz;
    float nl = dot(n, l);
    vec3 c = u.ambient.rgb; // the material's ambient colour times the ambient light

    if (nl > 0.0) {
        vec3 h = normalize(l + v);
        c += u.light_color.rgb * nl * (p.color.rgb + p.specular.rgb * pow(max(dot(n, h), 1e-30), p.color.w));
    }
    o_color = vec4(c, 1.0);
}
