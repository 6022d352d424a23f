#version 460
#extension GL_GOOGLE_include_directive : require
// Deferred lighting, full-screen fragment pass, display colour only (lib/deferred_light_frag.glsl).
#include "lib/deferred_light_frag.glsl"
