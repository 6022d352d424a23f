#version 460
#extension GL_GOOGLE_include_directive : require
#extension GL_EXT_multiview : require
// Cube map in one pass, method "multiview" (VK_KHR_multiview, view mask 0b111111): each
// draw is broadcast to the six layers, gl_ViewIndex picking the face's matrix.
#include "lib/cube_views.glsl"
#include "lib/forward_vertex.glsl"

void main() {
    gl_Position = cube.face_view_proj[gl_ViewIndex] * forward_vertex();
}
