#version 460
#extension GL_GOOGLE_include_directive : require
#extension GL_ARB_shader_viewport_layer_array : require
// Shadow cubes (lib/shadows.glsl), vertex stage: the scene drawn once per face of each
// shadow-casting light inside one render pass, the face's matrix and layer pushed before
// each round of draws; gl_Layer from the vertex shader (as the cube map's "vertex" method).
#include "lib/vertex_input.glsl"

layout(push_constant) uniform ShadowFace {
    mat4 view_proj;  // world → clip of the face
    vec4 light;      // xyz light position, w = layer (6 × shadow slot + face)
} pc;

layout(location = 0) out vec3 io_to_light;

void main() {
    vec4 world = world_position();
    io_to_light = world.xyz - pc.light.xyz;
    gl_Position = pc.view_proj * world;
    gl_Layer = int(pc.light.w);
}
