#version 460
#extension GL_GOOGLE_include_directive : require
// The surface AOVs from one-sample targets: the G-buffer's, or the forward pass's.
#define AOV_SAMPLER sampler2D
#define AOV_USAMPLER usampler2D
#define AOV_FETCH_ARG 0
#include "lib/aov_surfaces.glsl"
