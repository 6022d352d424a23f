#version 460
#extension GL_GOOGLE_include_directive : require
// Forward pass for scenes with texture maps but no normal map, vertex stage (the body:
// forward_textured_vert.glsl; forward_normal_mapped.vert adds the tangent).
#include "forward_textured_vert.glsl"
