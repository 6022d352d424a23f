#version 460
#extension GL_GOOGLE_include_directive : require
// Depth pyramid, one level from the one above (SPEC §7, the lecture's level-by-level
// reduction): each texel the (min, max) of its 2×2 footprint, 3 wide on odd axes.
#include "lib/hiz.glsl"
layout(local_size_x = 8, local_size_y = 8) in;
layout(set = 0, binding = 0, rg32f) uniform readonly image2D src;
layout(set = 0, binding = 1, rg32f) uniform writeonly image2D dst;

void main() {
    ivec2 p = ivec2(gl_GlobalInvocationID.xy);
    if (any(greaterThanEqual(p, imageSize(dst)))) {
        return;
    }
    ivec2 taps = hiz_taps(imageSize(src));
    ivec2 base = 2 * p;
    vec2 mm = imageLoad(src, base).rg;
    for (int y = 0; y < 3; y++) {
        for (int x = 0; x < 3; x++) {
            if (x < taps.x && y < taps.y) {
                mm = hiz_merge(mm, imageLoad(src, base + ivec2(x, y)).rg);
            }
        }
    }
    imageStore(dst, p, vec4(mm, 0.0, 0.0));
}
