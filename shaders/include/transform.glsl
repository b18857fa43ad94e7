// Per-draw transform, set 0 binding 0. Mirrored by `demo::Transform` in Rust (std140:
// a single mat4, 64 bytes).
layout(set = 0, binding = 0) uniform Transform {
    mat4 clip_from_object;
} u_transform;
