#version 460
#extension GL_GOOGLE_include_directive : require
// The display encode of a forward frame with transparent materials (SPEC §1, §5): the
// transparent draws blend into the linear radiance target in linear space, and this pass
// writes the display colour from it once, at the end (clamp, then sRGB: lib/display.glsl).
#include "lib/display.glsl"

layout(set = 0, binding = 0) uniform sampler2D linear_radiance;

layout(location = 0) out vec4 out_color;

void main() {
    // Blended "over" a transparent background (all 0) the radiance is premultiplied by
    // alpha; the display colour is straight (an opaque frame has alpha 1 exactly).
    vec4 L = texelFetch(linear_radiance, ivec2(gl_FragCoord.xy), 0);
    if (L.a > 0.0 && L.a < 1.0) {
        L.rgb /= L.a;
    }
    out_color = vec4(display_color(L.rgb).rgb, L.a);
}
