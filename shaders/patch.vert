#version 460
// Bicubic patches, stage 1: passes the 16 control points of each patch through in object
// space; the tessellation stages cut (patch.tesc) and evaluate (patch.tese) them.
layout(location = 0) in vec3 a_position;

layout(location = 0) out vec3 c_position;
layout(location = 1) flat out uint c_instance;

void main() {
    c_position = a_position;
    c_instance = gl_InstanceIndex;
}
