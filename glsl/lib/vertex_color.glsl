// Per-vertex colours (glTF's COLOR_0, Mesh.colors): linear RGBA that multiplies the
// material's albedo and opacity. The textured stages always declare the attribute
// (location 12); SceneBuffers feeds it from the vertex buffer in scenes with vertex
// colours and, in the others, from the instance buffer (an unread stand-in), so that no
// vertex carries colours it does not have. VERTEX_COLORS = 0 compiles the read out.
#ifndef VKR_VERTEX_COLOR_GLSL
#define VKR_VERTEX_COLOR_GLSL

#include "spec_ids.glsl"

layout(constant_id = SPEC_VERTEX_COLORS) const int VERTEX_COLORS = 0;
layout(location = 12) in vec4 in_color;

// The vertex's colour factor: its colour in scenes with vertex colours, else white.
vec4 vertex_color() {
    return VERTEX_COLORS != 0 ? in_color : vec4(1.0);
}

#endif
