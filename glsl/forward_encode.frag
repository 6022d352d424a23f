#version 460
#extension GL_GOOGLE_include_directive : require
// The display encode of a forward frame with transparent materials (SPEC §1, §5): the
// transparent draws blend into the linear radiance target in linear space, and this pass
// writes the display colour from it once, at the end (clamp, then sRGB: lib/display.glsl).
#include "lib/display.glsl"

layout(set = 0, binding = 0) uniform sampler2D linear_radiance;

layout(location = 0) out vec4 out_color;

void main() {
    out_color = display_color(texelFetch(linear_radiance, ivec2(gl_FragCoord.xy), 0).rgb);
}
