#version 460
#extension GL_GOOGLE_include_directive : require
// Depth pyramid, first dispatch of the few-dispatch build (lib/hiz_spd.glsl): up to
// SPD_LEVELS levels below level 0, read from the depth attachment (texelFetch).
layout(set = 0, binding = 0) uniform sampler2D depth;
#define SPD_SOURCE_SIZE textureSize(depth, 0)
#define SPD_SOURCE(p) vec2(texelFetch(depth, (p), 0).r)
#include "lib/hiz_spd.glsl"

void main() {
    spd_main();
}
