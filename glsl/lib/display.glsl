// The display colour both techniques write (passes/display.py): the radiance exposed and
// tone mapped into [0, 1] (lib/tonemap.glsl; by default clamped), sRGB-encoded by hand for a
// UNORM target (ENCODE_SRGB = 1), else left linear for a float target or an _SRGB one,
// which the hardware encodes.
#ifndef VKR_DISPLAY_GLSL
#define VKR_DISPLAY_GLSL

#include "color.glsl"
#include "spec_ids.glsl"
#include "tonemap.glsl"

layout(constant_id = SPEC_ENCODE_SRGB) const int ENCODE_SRGB = 1;
layout(constant_id = SPEC_TONEMAP) const int TONEMAP = TONEMAP_CLAMP;
layout(constant_id = SPEC_EXPOSURE_SCALE) const float EXPOSURE_SCALE = 1.0;  // 2^EV

vec4 display_color(vec3 L) {
    vec3 c = tonemap(L, TONEMAP, EXPOSURE_SCALE);
    return vec4(ENCODE_SRGB == 1 ? linear_to_srgb(c) : c, 1.0);
}

#endif
