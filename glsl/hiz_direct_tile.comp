#version 460
#extension GL_GOOGLE_include_directive : require
// Depth pyramid, a level straight from level 0 in one pass (SPEC §7), where its footprints
// are small enough for one invocation to read (vkrender.techniques.depth_pyramid): each
// texel loops over its footprint's level-0 rows, and in each row over the runs of
// HIZ_ROW_BLOCK depths inside the footprint (hiz_direct_blocks.comp, the first columns
// of `rows`), reading level 0 itself only at the footprint's ends. One invocation a texel
// of the level, instead of one a texel and level-0 row: lavapipe's cost is mostly per
// invocation.
#include "lib/hiz.glsl"
layout(local_size_x = 8, local_size_y = 8) in;
layout(set = 0, binding = 0, r32f) uniform readonly image2D base;  // level 0: the depths
layout(set = 0, binding = 1, rg32f) uniform readonly image2D rows;
layout(set = 0, binding = 2, r32f) uniform writeonly image2D dst_min;
layout(set = 0, binding = 3, r32f) uniform writeonly image2D dst_max;

void main() {
    ivec2 p = ivec2(gl_GlobalInvocationID.xy);
    ivec2 size = imageSize(dst_min);
    if (any(greaterThanEqual(p, size))) {
        return;
    }
    ivec2 lo, hi;
    hiz_footprint(p, imageSize(base), size, lo, hi);
    // Runs a .. b - 1 lie inside the footprint along x; the depths before and after it.
    int a = (lo.x + HIZ_ROW_BLOCK - 1) / HIZ_ROW_BLOCK;
    int b = (hi.x + 1) / HIZ_ROW_BLOCK;
    int head = a < b ? a * HIZ_ROW_BLOCK - 1 : hi.x;
    int tail = max(b * HIZ_ROW_BLOCK, head + 1);
    vec2 mm = vec2(imageLoad(base, lo).r);
    for (int y = lo.y; y <= hi.y; y++) {
        for (int x = lo.x; x <= head; x++) {
            mm = hiz_merge(mm, vec2(imageLoad(base, ivec2(x, y)).r));
        }
        for (int t = a; t < b; t++) {
            mm = hiz_merge(mm, imageLoad(rows, ivec2(t, y)).rg);
        }
        for (int x = tail; x <= hi.x; x++) {
            mm = hiz_merge(mm, vec2(imageLoad(base, ivec2(x, y)).r));
        }
    }
    imageStore(dst_min, p, vec4(mm.x));
    imageStore(dst_max, p, vec4(mm.y));
}
