#version 460
#extension GL_GOOGLE_include_directive : require
// Depth pyramid, later dispatches of the few-dispatch build (lib/hiz_spd.glsl): up to
// SPD_LEVELS levels below the source level `src`.
layout(set = 0, binding = 0, r32f) uniform readonly image2D src_min;
layout(set = 0, binding = 1, r32f) uniform readonly image2D src_max;
#define SPD_SOURCE_SIZE imageSize(src_min)
#define SPD_SOURCE(p) vec2(imageLoad(src_min, (p)).r, imageLoad(src_max, (p)).r)
#include "lib/hiz_spd.glsl"

void main() {
    spd_main();
}
