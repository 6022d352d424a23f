#version 460
#extension GL_GOOGLE_include_directive : require
// G-buffer pass for scenes with roughness-metallic or emissive maps but no normal map,
// fragment stage: gbuffer_textured_frag.glsl with the material targets (VKR_MATERIAL_TARGETS).
#define VKR_MATERIAL_TARGETS
#include "gbuffer_textured_frag.glsl"
