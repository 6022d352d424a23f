#version 460
#extension GL_GOOGLE_include_directive : require
// forward_normal_mapped.frag writing the AOV targets too (lib/aov_outputs.glsl).
#define VKR_AOV
#define VKR_NORMAL_MAPS
#include "forward_textured_frag.glsl"
