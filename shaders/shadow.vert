#version 460
// Depth from a light's point of view. The light's clip-from-world matrix is pushed.
#include "scene.glsl"

layout(push_constant) uniform Push {
    mat4 light_view_proj;
} p_light;

layout(location = 0) in vec3 a_position;

void main() {
    Instance inst = b_instances.items[gl_InstanceIndex];
    gl_Position = p_light.light_view_proj * vec4(instance_point(inst, a_position), 1.0);
}
