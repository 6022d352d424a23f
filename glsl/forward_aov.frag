#version 460
#extension GL_GOOGLE_include_directive : require
// Forward pass writing the AOV targets too (lib/aov_outputs.glsl), fragment stage.
#define VKR_AOV
#include "forward_frag.glsl"
