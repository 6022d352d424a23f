#version 460
#extension GL_GOOGLE_include_directive : require
// Depth pyramid, one level from the one above (SPEC §7, the lecture's level-by-level
// reduction): each texel the min and the max of its footprint (HIZ_TAPS_X × HIZ_TAPS_Y
// texels: 2×2, 3 wide on odd axes), in the min and the max pyramid.
#define HIZ_TAPS_SPEC
#include "lib/hiz.glsl"
layout(local_size_x = 8, local_size_y = 8) in;
layout(set = 0, binding = 0, r32f) uniform readonly image2D src_min;
layout(set = 0, binding = 1, r32f) uniform readonly image2D src_max;
layout(set = 0, binding = 2, r32f) uniform writeonly image2D dst_min;
layout(set = 0, binding = 3, r32f) uniform writeonly image2D dst_max;

void main() {
    ivec2 p = ivec2(gl_GlobalInvocationID.xy);
    if (any(greaterThanEqual(p, imageSize(dst_min)))) {
        return;
    }
    ivec2 base = 2 * p;
    float lo = imageLoad(src_min, base).r;
    float hi = imageLoad(src_max, base).r;
    for (int y = 0; y < HIZ_TAPS_Y; y++) {
        for (int x = 0; x < HIZ_TAPS_X; x++) {
            if (x + y > 0) {
                ivec2 s = base + ivec2(x, y);
                lo = min(lo, imageLoad(src_min, s).r);
                hi = max(hi, imageLoad(src_max, s).r);
            }
        }
    }
    imageStore(dst_min, p, vec4(lo));
    imageStore(dst_max, p, vec4(hi));
}
