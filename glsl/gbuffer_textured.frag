#version 460
#extension GL_GOOGLE_include_directive : require
// G-buffer pass for scenes with texture maps but no normal map, fragment stage (the body:
// gbuffer_textured_frag.glsl; gbuffer_normal_mapped.frag adds normal mapping).
#include "gbuffer_textured_frag.glsl"
