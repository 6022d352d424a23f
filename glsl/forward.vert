#version 460
#extension GL_GOOGLE_include_directive : require
// Forward pass, vertex stage: lib/forward_vertex.glsl, projected with the view's camera.
#include "lib/forward_vertex.glsl"

void main() {
    gl_Position = view.view_proj * forward_vertex();
}
