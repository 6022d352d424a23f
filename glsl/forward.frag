#version 460
#extension GL_GOOGLE_include_directive : require
// Forward pass, fragment stage (the body: forward_frag.glsl).
#include "forward_frag.glsl"
