#version 460
#extension GL_GOOGLE_include_directive : require
// Depth pyramid, a level straight from level 0, second half (hiz_direct_rows.comp is the
// first): each texel the (min, max) over its footprint's level-0 rows of the per-row
// reductions, i.e. over exactly its level-0 footprint, into the min and the max pyramid.
#include "lib/hiz.glsl"
layout(local_size_x = 8, local_size_y = 8) in;
layout(set = 0, binding = 0, rg32f) uniform readonly image2D rows;
layout(set = 0, binding = 1, r32f) uniform writeonly image2D dst_min;
layout(set = 0, binding = 2, r32f) uniform writeonly image2D dst_max;
layout(push_constant) uniform Level {
    int column;  // the level's first column in `rows`
} level;

void main() {
    ivec2 p = ivec2(gl_GlobalInvocationID.xy);
    ivec2 size = imageSize(dst_min);
    if (any(greaterThanEqual(p, size))) {
        return;
    }
    ivec2 lo, hi;
    hiz_footprint(ivec2(0, p.y), ivec2(1, imageSize(rows).y), ivec2(1, size.y), lo, hi);
    int x = level.column + p.x;
    vec2 mm = imageLoad(rows, ivec2(x, lo.y)).rg;
    for (int y = lo.y + 1; y <= hi.y; y++) {
        mm = hiz_merge(mm, imageLoad(rows, ivec2(x, y)).rg);
    }
    imageStore(dst_min, p, vec4(mm.x));
    imageStore(dst_max, p, vec4(mm.y));
}
