#version 460
#extension GL_GOOGLE_include_directive : require
// Forward pass for scenes with normal maps, vertex stage: forward_textured_vert.glsl with
// the tangent (VKR_NORMAL_MAPS).
#define VKR_NORMAL_MAPS
#include "forward_textured_vert.glsl"
