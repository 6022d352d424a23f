#version 460
#extension GL_GOOGLE_include_directive : require
#extension GL_ARB_shader_viewport_layer_array : require
// Shadow cubes, vertex stage (the body: shadow_vert.glsl).
#include "shadow_vert.glsl"
