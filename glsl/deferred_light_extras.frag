#version 460
#extension GL_GOOGLE_include_directive : require
// Deferred lighting, full-screen fragment pass, with the linear radiance and the light count
// (lib/deferred_light_frag.glsl).
#define VKR_WRITE_EXTRAS
#include "lib/deferred_light_frag.glsl"
