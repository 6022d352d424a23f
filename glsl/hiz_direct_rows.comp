#version 460
#extension GL_GOOGLE_include_directive : require
// Depth pyramid, a level straight from level 0 (SPEC §7), first half: for every level-0
// row, the (min, max) over each of the level's texel footprints along x (hiz_footprint),
// into the level's columns of `rows` (one row per level-0 row; the direct levels side by
// side, after the runs of hiz_direct_blocks.comp). Read from level 0 (whole runs of
// HIZ_ROW_BLOCK depths from those runs, the ends from level 0 itself), or from an earlier
// direct level's columns whose footprints
// start and end where all of this level's do (vkrender.hiz.rows_sources): each texel is
// then an exact union of that level's, and reads a few texels instead of hundreds. The
// second half, hiz_direct_cols.comp, reduces the columns along y. Used for the levels where
// reducing the level above would take in more than the footprint: those below an odd
// level, such as levels 4-6, 8 and 9 of 1920×1080 (vkrender.hiz.level_plan). Two passes
// keep each invocation's loop short: llvmpipe ends a shader's loops after 65535 iterations.
#include "lib/hiz.glsl"
layout(local_size_x = 8, local_size_y = 8) in;
layout(set = 0, binding = 0, r32f) uniform readonly image2D base;  // level 0: the depths
layout(set = 0, binding = 1, rg32f) uniform image2D rows;
layout(push_constant) uniform Level {
    int width;       // the level's texels along x
    int src_width;   // the source's: the level-0 width, or an earlier direct level's
    int src_column;  // the source's first column in `rows`; -1: level 0 itself
    int column;      // this level's first column in `rows`
} level;

void main() {
    ivec2 p = ivec2(gl_GlobalInvocationID.xy);  // (texel column of the level, level-0 row)
    ivec2 size0 = imageSize(base);
    if (p.x >= level.width || p.y >= size0.y) {
        return;
    }
    ivec2 lo, hi;
    hiz_footprint(ivec2(p.x, 0), size0, ivec2(level.width, 1), lo, hi);
    vec2 mm;
    if (level.src_column < 0) {
        // Runs a .. b - 1 lie inside the footprint; the depths before and after, one by one.
        int a = (lo.x + HIZ_ROW_BLOCK - 1) / HIZ_ROW_BLOCK;
        int b = (hi.x + 1) / HIZ_ROW_BLOCK;
        int head = a < b ? a * HIZ_ROW_BLOCK - 1 : hi.x;
        mm = vec2(imageLoad(base, ivec2(lo.x, p.y)).r);
        for (int x = lo.x + 1; x <= head; x++) {
            mm = hiz_merge(mm, vec2(imageLoad(base, ivec2(x, p.y)).r));
        }
        for (int t = a; t < b; t++) {
            mm = hiz_merge(mm, imageLoad(rows, ivec2(t, p.y)).rg);
        }
        for (int x = max(b * HIZ_ROW_BLOCK, head + 1); x <= hi.x; x++) {
            mm = hiz_merge(mm, vec2(imageLoad(base, ivec2(x, p.y)).r));
        }
    } else {
        // The source texels whose footprints start at lo.x and end at hi.x:
        // floor(a n0 / n) = lo and ceil((b + 1) n0 / n) - 1 = hi, solved for a and b.
        int n = level.src_width;
        int a = hiz_div(lo.x * n + size0.x - 1, size0.x);
        int b = hiz_div((hi.x + 1) * n, size0.x) - 1;
        mm = imageLoad(rows, ivec2(level.src_column + a, p.y)).rg;
        for (int t = a + 1; t <= b; t++) {
            mm = hiz_merge(mm, imageLoad(rows, ivec2(level.src_column + t, p.y)).rg);
        }
    }
    imageStore(rows, ivec2(level.column + p.x, p.y), vec4(mm, 0.0, 0.0));
}
