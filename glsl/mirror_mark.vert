#version 460
#extension GL_GOOGLE_include_directive : require
// A planar mirror's stencil pass, step 2, vertex stage: the mirror's vertices projected as
// the forward pass projects them (the same arithmetic, so the same depths).
#include "lib/vertex_input.glsl"
#include "lib/view.glsl"

void main() {
    gl_Position = view.view_proj * world_position();
}
