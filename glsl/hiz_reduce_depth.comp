#version 460
#extension GL_GOOGLE_include_directive : require
// Depth pyramid, level 1 from the depth attachment (SPEC §7, level by level): each texel
// the (min, max) of its footprint of depths, read with texelFetch (no filtering; a min/max
// reduction sampler applies one operation to all channels), 3 wide on odd axes. Level 0
// is (d, d): each depth is stored by the level-1 texel that owns it as it is read (depth
// texel c belongs to level-1 texel min(c / 2, size1 - 1)), so the depth is read once.
#include "lib/hiz.glsl"
layout(local_size_x = 8, local_size_y = 8) in;
layout(set = 0, binding = 0) uniform sampler2D depth;
layout(set = 0, binding = 1, rg32f) uniform writeonly image2D dst0;
layout(set = 0, binding = 2, rg32f) uniform writeonly image2D dst1;

void main() {
    ivec2 p = ivec2(gl_GlobalInvocationID.xy);
    ivec2 size1 = imageSize(dst1);
    if (any(greaterThanEqual(p, size1))) {
        return;
    }
    ivec2 size0 = textureSize(depth, 0);
    ivec2 taps = hiz_taps(size0);
    bvec2 last = equal(p, size1 - 1);
    vec2 mm = vec2(1.0, 0.0);
    for (int y = 0; y < 3; y++) {
        for (int x = 0; x < 3; x++) {
            if (x < taps.x && y < taps.y) {
                ivec2 c = 2 * p + ivec2(x, y);
                float d = texelFetch(depth, c, 0).r;
                mm = (x == 0 && y == 0) ? vec2(d) : hiz_merge(mm, vec2(d));
                if ((x < 2 || last.x) && (y < 2 || last.y)) {
                    imageStore(dst0, c, vec4(d, d, 0.0, 0.0));
                }
            }
        }
    }
    imageStore(dst1, p, vec4(mm, 0.0, 0.0));
}
