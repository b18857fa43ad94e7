#version 460
// Lines are unlit: their colour as given (smooth lines blend by the coverage in alpha).
layout(location = 0) in vec4 v_color;
layout(location = 0) out vec4 o_color;

void main() {
    o_color = v_color;
}
