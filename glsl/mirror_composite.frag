#version 460
#extension GL_GOOGLE_include_directive : require
// A planar mirror's composite (techniques/mirror.py): where the stencil marks the mirror,
// the reflected view's linear radiance times the mirror's tint, written as the frame's
// linear radiance and display colour (lib/display.glsl); elsewhere the stencil test keeps
// the frame as the forward pass drew it.
#include "lib/display.glsl"
#include "lib/spec_ids.glsl"

layout(constant_id = SPEC_MIRROR_TINT_R) const float MIRROR_TINT_R = 1.0;
layout(constant_id = SPEC_MIRROR_TINT_G) const float MIRROR_TINT_G = 1.0;
layout(constant_id = SPEC_MIRROR_TINT_B) const float MIRROR_TINT_B = 1.0;

layout(set = 0, binding = 0) uniform sampler2D reflection;

layout(location = 0) out vec4 out_color;
layout(location = 1) out vec4 out_linear;

void main() {
    vec3 tint = vec3(MIRROR_TINT_R, MIRROR_TINT_G, MIRROR_TINT_B);
    vec3 L = tint * texelFetch(reflection, ivec2(gl_FragCoord.xy), 0).rgb;
    out_color = display_color(L);
    out_linear = vec4(L, 1.0);
}
