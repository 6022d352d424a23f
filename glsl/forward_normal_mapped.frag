#version 460
#extension GL_GOOGLE_include_directive : require
// Forward pass for scenes with normal maps, fragment stage: forward_textured_frag.glsl with
// tangent-space normal mapping (VKR_NORMAL_MAPS).
#define VKR_NORMAL_MAPS
#include "forward_textured_frag.glsl"
