#version 460
#extension GL_GOOGLE_include_directive : require
// G-buffer pass for scenes with normal maps, vertex stage: gbuffer_textured_vert.glsl with
// the tangent (VKR_NORMAL_MAPS).
#define VKR_NORMAL_MAPS
#include "gbuffer_textured_vert.glsl"
