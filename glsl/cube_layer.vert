#version 460
#extension GL_GOOGLE_include_directive : require
#extension GL_ARB_shader_viewport_layer_array : require
// Cube map in one pass, method "vertex": each mesh is drawn once per face inside the one
// render pass, the face in a push constant; the vertex shader projects onto it and writes
// gl_Layer (shaderOutputLayer, Vulkan 1.2), so no geometry stage runs.
#include "lib/cube_views.glsl"
#include "lib/forward_vertex.glsl"

layout(push_constant) uniform CubeFace {
    uint face;
} pc;

void main() {
    gl_Position = cube.face_view_proj[pc.face] * forward_vertex();
    gl_Layer = int(pc.face);
}
