#version 460
#extension GL_GOOGLE_include_directive : require
// G-buffer pass for scenes with normal maps and roughness-metallic or emissive maps,
// fragment stage: gbuffer_textured_frag.glsl with normal mapping and the material targets.
#define VKR_NORMAL_MAPS
#define VKR_MATERIAL_TARGETS
#include "gbuffer_textured_frag.glsl"
