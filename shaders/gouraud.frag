#version 460
// Gouraud: the colour was lit per vertex and is only interpolated here.
layout(location = 5) in vec4 v_color;
layout(location = 0) out vec4 o_color;

void main() {
    o_color = v_color;
}
