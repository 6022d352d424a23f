#version 460
#extension GL_GOOGLE_include_directive : require
// Points and lines (techniques/strokes.py): world-space vertices through the view, each
// with its colour and, drawn as a point list, its size in pixels (gl_PointSize: a square
// of that side, as GL_POINTS rasterise; a line list ignores it).
#include "lib/view.glsl"

layout(location = 0) in vec3 in_position;
layout(location = 1) in float in_point_size;
layout(location = 2) in vec3 in_color;

layout(location = 0) out vec3 v_color;

void main() {
    gl_Position = view.view_proj * vec4(in_position, 1.0);
    gl_PointSize = in_point_size;
    v_color = in_color;
}
