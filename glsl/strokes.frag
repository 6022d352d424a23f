#version 460
#extension GL_GOOGLE_include_directive : require
// Points and lines by colour alone (techniques/strokes.py): the colour is the radiance the
// stroke shows, written as linear radiance and as the display colour (lib/display.glsl),
// as the surfaces' passes write theirs.
#include "lib/display.glsl"

layout(location = 0) in vec3 v_color;  // along a line, between its endpoints

layout(location = 0) out vec4 out_color;
layout(location = 1) out vec4 out_linear;

void main() {
    out_color = display_color(v_color);
    out_linear = vec4(v_color, 1.0);
}
