#version 460
#extension GL_GOOGLE_include_directive : require
// Depth pyramid, first dispatch of the few-dispatch build (lib/hiz_spd.glsl): level 0 =
// (d, d) of the depth attachment (texelFetch), and up to SPD_LEVELS levels below it.
layout(set = 0, binding = 0) uniform sampler2D depth;
layout(set = 0, binding = 1, rg32f) uniform writeonly image2D dst0;
#define SPD_SOURCE_SIZE textureSize(depth, 0)
#define SPD_SOURCE(p) vec2(texelFetch(depth, (p), 0).r)
#define SPD_WRITE_LEVEL0
#include "lib/hiz_spd.glsl"

void main() {
    spd_main();
}
