#version 460
#extension GL_GOOGLE_include_directive : require
// Depth pyramid, a level straight from level 0 (SPEC §7), first half: for every level-0
// row, the (min, max) over each of the level's texel footprints along x (hiz_footprint),
// into `rows` (one row per level-0 row, one column per texel of the level). The second
// half, hiz_direct_cols.comp, reduces those along y. Used for the levels where reducing
// the level above would take in more than the footprint: those below an odd level, such as
// levels 4-6, 8 and 9 of 1920×1080 (vkrender.hiz.level_plan). Two passes keep each
// invocation's loop under ~16k iterations: llvmpipe stops a shader's loops after 65535.
#include "lib/hiz.glsl"
layout(local_size_x = 8, local_size_y = 8) in;
layout(set = 0, binding = 0, rg32f) uniform readonly image2D base;
layout(set = 0, binding = 1, rg32f) uniform writeonly image2D rows;
layout(push_constant) uniform Level {
    ivec2 size;  // the level's texels (x, y)
} level;

void main() {
    ivec2 p = ivec2(gl_GlobalInvocationID.xy);  // (texel column of the level, level-0 row)
    ivec2 size0 = imageSize(base);
    if (p.x >= level.size.x || p.y >= size0.y) {
        return;
    }
    ivec2 lo, hi;
    hiz_footprint(ivec2(p.x, 0), size0, level.size, lo, hi);
    vec2 mm = imageLoad(base, ivec2(lo.x, p.y)).rg;
    for (int x = lo.x + 1; x <= hi.x; x++) {
        mm = hiz_merge(mm, imageLoad(base, ivec2(x, p.y)).rg);
    }
    imageStore(rows, p, vec4(mm, 0.0, 0.0));
}
