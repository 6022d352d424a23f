#version 460
#extension GL_GOOGLE_include_directive : require
// sRGB test pass (SPEC §1): each pixel writes one linear value two ways — encoded by hand
// with linear_to_srgb into a UNORM target (location 0), and linear into an _SRGB target
// (location 1), where the hardware encodes it (OpenGL's GL_FRAMEBUFFER_SRGB).
#include "lib/color.glsl"

layout(set = 0, binding = 0, std430) readonly buffer Values {
    float values[];  // row-major, one per pixel
};

layout(push_constant, std430) uniform Push {
    uint width;
} pc;

layout(location = 0) out vec4 out_manual;
layout(location = 1) out vec4 out_hardware;

void main() {
    ivec2 p = ivec2(gl_FragCoord.xy);
    vec3 c = vec3(values[uint(p.y) * pc.width + uint(p.x)]);
    out_manual = vec4(linear_to_srgb(c), 1.0);
    out_hardware = vec4(c, 1.0);
}
