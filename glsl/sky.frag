#version 460
#extension GL_GOOGLE_include_directive : require
// The environment as the background (passes/sky.py): a full-screen triangle at depth 1,
// tested LESS_OR_EQUAL against the frame's depth so only pixels that show no surface (the
// cleared 1.0) run; each shows level 0 of the prefiltered cube (the environment itself)
// along its camera ray. Writes the display colour and the linear radiance.
#include "lib/display.glsl"
#include "lib/ibl.glsl"
#include "lib/view.glsl"

layout(location = 0) out vec4 out_color;
layout(location = 1) out vec4 out_linear;

void main() {
    // The ray through the pixel's centre (pixel_to_world maps pixel (x, y) to its centre).
    vec4 w = view.pixel_to_world * vec4(floor(gl_FragCoord.xy), 0.5, 1.0);
    vec3 dir = normalize(w.xyz / w.w - view.eye.xyz);
    vec3 L = textureLod(ibl_specular, dir, 0.0).rgb;
    out_color = display_color(L);
    out_linear = vec4(L, 1.0);
}
