#version 460
#extension GL_GOOGLE_include_directive : require
// The surface AOVs from the multisampled forward pass's AOV targets, at sample 0.
#define AOV_SAMPLER sampler2DMS
#define AOV_USAMPLER usampler2DMS
#define AOV_FETCH_ARG 0
#include "lib/aov_surfaces.glsl"
