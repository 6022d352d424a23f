// Depth pyramid, several levels per dispatch (SPEC §7), in the manner of AMD's single-pass
// downsampler: a workgroup owns a SPD_TILE² block of the dispatch's last level and the
// blocks above it (twice as wide per level), reduces the first level from the source
// image and the next ones from shared memory. With odd sizes a texel's footprint reaches
// 2j+2, into the next block, so each level's region in shared memory carries an apron
// (computed again by the neighbour, stored by its owner only); region width w_{m-1} =
// 2 w_m + 1 on odd axes. The including stage defines SPD_SOURCE_SIZE and SPD_SOURCE(p)
// (the level the dispatch starts from, as (min, max)). Each level goes into the min and
// the max pyramid (two R32F images).
#ifndef VKR_HIZ_SPD_GLSL
#define VKR_HIZ_SPD_GLSL

#include "hiz.glsl"
#include "spec_ids.glsl"

#define SPD_MAX_LEVELS 4
#define SPD_TILE 4
#define SPD_SIDE 8  // a workgroup is SPD_SIDE × SPD_SIDE invocations
#define SPD_W1 39  // widest first region: 2 (2 (2 SPD_TILE + 1) + 1) + 1
#define SPD_W2 19

layout(local_size_x = SPD_SIDE, local_size_y = SPD_SIDE) in;
layout(constant_id = SPEC_SPD_LEVELS) const int SPD_LEVELS = SPD_MAX_LEVELS;
layout(set = 0, binding = 2, r32f) uniform writeonly image2D dst_min1;
layout(set = 0, binding = 3, r32f) uniform writeonly image2D dst_min2;
layout(set = 0, binding = 4, r32f) uniform writeonly image2D dst_min3;
layout(set = 0, binding = 5, r32f) uniform writeonly image2D dst_min4;
layout(set = 0, binding = 6, r32f) uniform writeonly image2D dst_max1;
layout(set = 0, binding = 7, r32f) uniform writeonly image2D dst_max2;
layout(set = 0, binding = 8, r32f) uniform writeonly image2D dst_max3;
layout(set = 0, binding = 9, r32f) uniform writeonly image2D dst_max4;

shared vec2 sh_a[SPD_W1 * SPD_W1];  // regions of levels 1 and 3
shared vec2 sh_b[SPD_W2 * SPD_W2];  // regions of levels 2 and 4

// Functions below are called with constant m, so after inlining every branch on m and
// every index into n[] and w[] folds away (lavapipe runs arrays indexed at run time from
// memory, and vector integer division lane by lane: neither is in the loops). Measured on
// lavapipe at 1080p: 8×8 invocations ran fastest (16×16: 1.3×, 32×32: 3× the time); so
// did reading the first level straight from the source (through shared memory: 2×).
ivec2 spd_size(int m) {
    if (m == 0) return SPD_SOURCE_SIZE;
    if (m == 1) return imageSize(dst_min1);
    if (m == 2) return imageSize(dst_min2);
    if (m == 3) return imageSize(dst_min3);
    return imageSize(dst_min4);
}

void spd_store(int m, ivec2 p, vec2 v) {
    vec4 lo = vec4(v.x), hi = vec4(v.y);
    if (m == 1) { imageStore(dst_min1, p, lo); imageStore(dst_max1, p, hi); }
    else if (m == 2) { imageStore(dst_min2, p, lo); imageStore(dst_max2, p, hi); }
    else if (m == 3) { imageStore(dst_min3, p, lo); imageStore(dst_max3, p, hi); }
    else { imageStore(dst_min4, p, lo); imageStore(dst_max4, p, hi); }
}

vec2 spd_prev(int m, int i) {  // region of level m - 1 (m >= 2)
    return (m & 1) == 0 ? sh_a[i] : sh_b[i];
}

void spd_put(int m, int i, vec2 v) {  // region of level m
    if ((m & 1) == 1) sh_a[i] = v; else sh_b[i] = v;
}

// (min, max) over texel `p`'s footprint (`taps` per axis) in the source level.
vec2 spd_from_source(ivec2 p, ivec2 taps, ivec2 last) {
    ivec2 b = 2 * p;
    vec2 mm = vec2(1.0, 0.0);
    for (int y = 0; y < 3; y++) {
        for (int x = 0; x < 3; x++) {
            if (x < max(taps.x, 2) && y < max(taps.y, 2)) {
                ivec2 s = min(b + ivec2(x, y), last);
                vec2 v = SPD_SOURCE(s);
                mm = (x == 0 && y == 0) ? v : hiz_merge(mm, v);
            }
        }
    }
    return mm;
}

// The same from the region of level m - 1 in shared memory, `wp` wide.
vec2 spd_from_shared(int m, ivec2 q, ivec2 taps, ivec2 wp) {
    ivec2 last = wp - 1;
    ivec2 b = 2 * q;
    vec2 mm = vec2(1.0, 0.0);
    for (int y = 0; y < 3; y++) {
        for (int x = 0; x < 3; x++) {
            if (x < max(taps.x, 2) && y < max(taps.y, 2)) {
                ivec2 s = min(b + ivec2(x, y), last);
                vec2 v = spd_prev(m, s.y * wp.x + s.x);
                mm = (x == 0 && y == 0) ? v : hiz_merge(mm, v);
            }
        }
    }
    return mm;
}

ivec2 n[SPD_MAX_LEVELS + 1];  // level sizes, from the dispatch's source level
ivec2 w[SPD_MAX_LEVELS + 1];  // region widths

// Level m of the dispatch: every texel of its region (owned ones and the apron), kept in
// shared memory, the owned ones stored.
void spd_level(int m) {
    ivec2 owned = ivec2(SPD_TILE << (SPD_LEVELS - m));
    ivec2 origin = ivec2(gl_WorkGroupID.xy) * owned;
    ivec2 taps = hiz_taps(n[m - 1]);
    ivec2 wm = w[m];
    for (int y = int(gl_LocalInvocationID.y); y < wm.y; y += SPD_SIDE) {
        for (int x = int(gl_LocalInvocationID.x); x < wm.x; x += SPD_SIDE) {
            ivec2 q = ivec2(x, y);
            ivec2 p = origin + q;
            bool mine = all(lessThan(q, owned)) && all(lessThan(p, n[m]));
            vec2 mm = m == 1 ? spd_from_source(min(p, n[1] - 1), taps, n[0] - 1)
                             : spd_from_shared(m, q, taps, w[m - 1]);
            spd_put(m, y * wm.x + x, mm);
            if (mine) {
                spd_store(m, p, mm);
            }
        }
    }
    memoryBarrierShared();
    barrier();
}

void spd_main() {
    n[0] = spd_size(0);
    n[1] = spd_size(1);
    n[2] = spd_size(2);
    n[3] = spd_size(3);
    n[4] = spd_size(4);
    w[SPD_LEVELS] = ivec2(SPD_TILE);
    for (int m = SPD_LEVELS; m >= 1; m--) {
        w[m - 1] = 2 * w[m] + max(hiz_taps(n[m - 1]) - 2, ivec2(0));
    }
    if (SPD_LEVELS >= 1) spd_level(1);
    if (SPD_LEVELS >= 2) spd_level(2);
    if (SPD_LEVELS >= 3) spd_level(3);
    if (SPD_LEVELS >= 4) spd_level(4);
}

#endif
