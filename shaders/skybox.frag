#version 460
layout(set = 0, binding = 6) uniform samplerCube u_environment;
layout(location = 0) in vec3 v_direction;
layout(location = 0) out vec4 o_color;

void main() {
    o_color = vec4(texture(u_environment, normalize(v_direction)).rgb, 1.0);
}
