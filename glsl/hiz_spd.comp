#version 460
#extension GL_GOOGLE_include_directive : require
// Depth pyramid, later dispatches of the few-dispatch build (lib/hiz_spd.glsl): up to
// SPD_LEVELS levels below the source level `src`.
layout(set = 0, binding = 0, rg32f) uniform readonly image2D src;
#define SPD_SOURCE_SIZE imageSize(src)
#define SPD_SOURCE(p) imageLoad(src, (p)).rg
#include "lib/hiz_spd.glsl"

void main() {
    spd_main();
}
