#version 460
#extension GL_GOOGLE_include_directive : require
// The AO blur along y (lib/ao_blur.glsl), the second of its two passes: it also raises the visibility to the intensity.
#define AO_BLUR_AXIS 1
#include "lib/ao_blur.glsl"
