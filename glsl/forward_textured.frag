#version 460
#extension GL_GOOGLE_include_directive : require
// Forward pass for scenes with texture maps but no normal map, fragment stage (the body:
// forward_textured_frag.glsl; forward_normal_mapped.frag adds normal mapping).
#include "forward_textured_frag.glsl"
