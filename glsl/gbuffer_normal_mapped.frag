#version 460
#extension GL_GOOGLE_include_directive : require
// G-buffer pass for scenes with normal maps, fragment stage: gbuffer_textured_frag.glsl with
// tangent-space normal mapping (VKR_NORMAL_MAPS).
#define VKR_NORMAL_MAPS
#include "gbuffer_textured_frag.glsl"
