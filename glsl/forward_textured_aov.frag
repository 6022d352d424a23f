#version 460
#extension GL_GOOGLE_include_directive : require
// forward_textured.frag writing the AOV targets too (lib/aov_outputs.glsl).
#define VKR_AOV
#include "forward_textured_frag.glsl"
