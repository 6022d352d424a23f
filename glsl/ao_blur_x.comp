#version 460
#extension GL_GOOGLE_include_directive : require
// The AO blur along x (lib/ao_blur.glsl), the first of its two passes.
#define AO_BLUR_AXIS 0
#include "lib/ao_blur.glsl"
