#version 460
#extension GL_GOOGLE_include_directive : require
// Depth pyramid, level 1 from the depth attachment (SPEC §7, level by level): each texel
// the min and the max of its footprint of depths (HIZ_TAPS_X × HIZ_TAPS_Y of them: 3 wide
// on odd axes), read with texelFetch (no filtering; a min/max reduction sampler applies one
// operation to all channels). Level 0 is the depth itself in both images, copied
// (vkrender.techniques.depth_pyramid).
#define HIZ_TAPS_SPEC
#include "lib/hiz.glsl"
layout(local_size_x = 8, local_size_y = 8) in;
layout(set = 0, binding = 0) uniform sampler2D depth;
layout(set = 0, binding = 1, r32f) uniform writeonly image2D dst_min;
layout(set = 0, binding = 2, r32f) uniform writeonly image2D dst_max;

void main() {
    ivec2 p = ivec2(gl_GlobalInvocationID.xy);
    if (any(greaterThanEqual(p, imageSize(dst_min)))) {
        return;
    }
    ivec2 c = 2 * p;
    float lo = texelFetch(depth, c, 0).r;
    float hi = lo;
    for (int y = 0; y < HIZ_TAPS_Y; y++) {
        for (int x = 0; x < HIZ_TAPS_X; x++) {
            if (x + y > 0) {
                float d = texelFetch(depth, c + ivec2(x, y), 0).r;
                lo = min(lo, d);
                hi = max(hi, d);
            }
        }
    }
    imageStore(dst_min, p, vec4(lo));
    imageStore(dst_max, p, vec4(hi));
}
