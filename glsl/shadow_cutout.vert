#version 460
#extension GL_GOOGLE_include_directive : require
#extension GL_ARB_shader_viewport_layer_array : require
// Shadow cubes of scenes with alpha-cutoff materials, vertex stage: shadow_vert.glsl with
// the texture coordinate (VKR_CUTOUT).
#define VKR_CUTOUT
#include "shadow_vert.glsl"
