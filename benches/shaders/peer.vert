#version 460
// The raw-ash peer's vertex shader, written the way a small hand-made renderer would:
// position and normal in, the model matrix pushed per draw, one light in a uniform.
layout(set = 0, binding = 0) uniform Frame {
    mat4 view_proj;
    vec4 light_dir;   // xyz: unit direction towards the light
    vec4 light_color; // rgb
    vec4 ambient;     // rgb
    vec4 eye;         // xyz: the eye, camera-relative (the origin)
} u;
layout(push_constant) uniform Push {
    mat4 model;
    vec4 color;    // rgb diffuse, w shininess
    vec4 specular;
} p;
layout(location = 0) in vec3 a_position;
layout(location = 1) in vec3 a_normal;
layout(location = 0) out vec3 v_position;
layout(location = 1) out vec3 v_normal;

void main() {
    vec4 world = p.model * vec4(a_position, 1.0);
    v_position = world.xyz;
    v_normal = mat3(p.model) * a_normal; // uniform scale only
    gl_Position = u.view_proj * world;
}
