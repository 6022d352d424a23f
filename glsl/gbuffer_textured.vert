#version 460
#extension GL_GOOGLE_include_directive : require
// G-buffer pass for scenes with texture maps but no normal map, vertex stage (the body:
// gbuffer_textured_vert.glsl; gbuffer_normal_mapped.vert adds the tangent).
#include "gbuffer_textured_vert.glsl"
