#version 460
#extension GL_GOOGLE_include_directive : require
// The surface AOVs (lib/aov_surfaces.glsl).
#include "lib/aov_surfaces.glsl"
