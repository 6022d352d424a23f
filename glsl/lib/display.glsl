// The display colour both techniques write (passes/display.py): the radiance clamped to
// [0, 1], sRGB-encoded by hand for a UNORM target (ENCODE_SRGB = 1), else left linear for
// a float target or an _SRGB one, which the hardware encodes.
#ifndef VKR_DISPLAY_GLSL
#define VKR_DISPLAY_GLSL

#include "color.glsl"
#include "spec_ids.glsl"

layout(constant_id = SPEC_ENCODE_SRGB) const int ENCODE_SRGB = 1;

vec4 display_color(vec3 L) {
    vec3 c = clamp(L, 0.0, 1.0);
    return vec4(ENCODE_SRGB == 1 ? linear_to_srgb(c) : c, 1.0);
}

#endif
