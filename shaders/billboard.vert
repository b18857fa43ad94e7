#version 460
// Billboards: a four-vertex triangle strip per instance, the quad built here. Positions are
// camera-relative (written each frame from f64 placement), so the eye is the origin.
#include "scene.glsl"

layout(std430, set = 0, binding = 7) readonly buffer Billboards { vec4 items[]; } b_billboards;
layout(push_constant) uniform Push {
    vec4 size_facing; // xy: width, height; z: 0 view-aligned, 1 upright about world y
    vec4 color;
} p_group;

layout(location = 0) out vec2 v_uv;

const vec2 CORNERS[4] = vec2[](vec2(0, 0), vec2(1, 0), vec2(0, 1), vec2(1, 1));

void main() {
    vec3 centre = b_billboards.items[gl_InstanceIndex].xyz;
    vec2 c = CORNERS[gl_VertexIndex];
    vec3 right;
    vec3 up;
    vec2 offset;
    if (p_group.size_facing.z < 0.5) {
        // The camera's right and up in the world: the rows of the view rotation.
        right = vec3(u_frame.view[0][0], u_frame.view[1][0], u_frame.view[2][0]);
        up = vec3(u_frame.view[0][1], u_frame.view[1][1], u_frame.view[2][1]);
        offset = c - 0.5;
    } else {
        up = vec3(0.0, 1.0, 0.0);
        // Facing the viewer: the eye in perspective, the view axis in an orthographic view.
        vec3 side = cross(up, u_frame.camera.w > 0.5 ? -u_frame.camera.xyz : -centre);
        // Straight above or below the eye any side will do.
        right = dot(side, side) > 1e-12 ? normalize(side) : vec3(1.0, 0.0, 0.0);
        offset = vec2(c.x - 0.5, c.y);
    }
    vec3 world = centre + right * offset.x * p_group.size_facing.x + up * offset.y * p_group.size_facing.y;
    gl_Position = u_frame.view_proj * vec4(world, 1.0);
    v_uv = vec2(c.x, 1.0 - c.y);
}
