// Depth pyramid, several levels per dispatch (SPEC §7), in the manner of AMD's single-pass
// downsampler: a workgroup owns a SPD_TILE² block of the dispatch's last level and the
// blocks above it (twice as wide per level), reduces the first level from the source
// image and the next ones from shared memory. With odd sizes a texel's footprint reaches
// 2j+2, into the next block, so each level's region in shared memory carries an apron
// (computed again by the neighbour, stored by its owner only); region width w_{m-1} =
// 2 w_m + 1 on odd axes. The including stage defines SPD_SOURCE_SIZE and SPD_SOURCE(p)
// (the level the dispatch starts from) and, to write level 0 too, SPD_WRITE_LEVEL0.
#ifndef VKR_HIZ_SPD_GLSL
#define VKR_HIZ_SPD_GLSL

#include "hiz.glsl"
#include "spec_ids.glsl"

#define SPD_MAX_LEVELS 4
#define SPD_TILE 4
#define SPD_THREADS 256
#define SPD_W1 39  // widest first region: 2 (2 (2 SPD_TILE + 1) + 1) + 1
#define SPD_W2 19

layout(local_size_x = SPD_THREADS) in;
layout(constant_id = SPEC_SPD_LEVELS) const int SPD_LEVELS = SPD_MAX_LEVELS;
layout(set = 0, binding = 2, rg32f) uniform writeonly image2D dst1;
layout(set = 0, binding = 3, rg32f) uniform writeonly image2D dst2;
layout(set = 0, binding = 4, rg32f) uniform writeonly image2D dst3;
layout(set = 0, binding = 5, rg32f) uniform writeonly image2D dst4;

shared vec2 sh_a[SPD_W1 * SPD_W1];  // regions of levels 1 and 3
shared vec2 sh_b[SPD_W2 * SPD_W2];  // regions of levels 2 and 4

ivec2 spd_size(int m) {
    if (m == 0) return SPD_SOURCE_SIZE;
    if (m == 1) return imageSize(dst1);
    if (m == 2) return imageSize(dst2);
    if (m == 3) return imageSize(dst3);
    return imageSize(dst4);
}

void spd_store(int m, ivec2 p, vec2 v) {
    vec4 t = vec4(v, 0.0, 0.0);
    if (m == 1) imageStore(dst1, p, t);
    else if (m == 2) imageStore(dst2, p, t);
    else if (m == 3) imageStore(dst3, p, t);
    else imageStore(dst4, p, t);
}

vec2 spd_prev(int m, int i) {  // region of level m - 1 (m >= 2)
    return (m & 1) == 0 ? sh_a[i] : sh_b[i];
}

void spd_put(int m, int i, vec2 v) {  // region of level m
    if ((m & 1) == 1) sh_a[i] = v; else sh_b[i] = v;
}

void spd_main() {
    int t = int(gl_LocalInvocationIndex);
    ivec2 tile = ivec2(gl_WorkGroupID.xy);
    ivec2 n[SPD_MAX_LEVELS + 1];
    ivec2 w[SPD_MAX_LEVELS + 1];
    for (int m = 0; m <= SPD_LEVELS; m++) {
        n[m] = spd_size(m);
    }
    w[SPD_LEVELS] = ivec2(SPD_TILE);
    for (int m = SPD_LEVELS; m >= 1; m--) {
        w[m - 1] = 2 * w[m] + max(hiz_taps(n[m - 1]) - 2, ivec2(0));
    }
#ifdef SPD_WRITE_LEVEL0
    {
        ivec2 owned = ivec2(SPD_TILE << SPD_LEVELS);
        for (int i = t; i < owned.x * owned.y; i += SPD_THREADS) {
            ivec2 p = tile * owned + ivec2(i % owned.x, i / owned.x);
            if (all(lessThan(p, n[0]))) {
                imageStore(dst0, p, vec4(SPD_SOURCE(p), 0.0, 0.0));
            }
        }
    }
#endif
    for (int m = 1; m <= SPD_LEVELS; m++) {
        ivec2 owned = ivec2(SPD_TILE << (SPD_LEVELS - m));
        ivec2 origin = tile * owned;
        ivec2 taps = hiz_taps(n[m - 1]);
        ivec2 wm = w[m], wp = w[m - 1];
        for (int i = t; i < wm.x * wm.y; i += SPD_THREADS) {
            ivec2 q = ivec2(i % wm.x, i / wm.x);
            ivec2 p = min(origin + q, n[m] - 1);
            vec2 mm;
            if (m == 1) {
                ivec2 last = n[0] - 1;
                mm = SPD_SOURCE(min(2 * p, last));
                for (int y = 0; y < 3; y++) {
                    for (int x = 0; x < 3; x++) {
                        if (x < taps.x && y < taps.y) {
                            mm = hiz_merge(mm, SPD_SOURCE(min(2 * p + ivec2(x, y), last)));
                        }
                    }
                }
            } else {
                ivec2 last = wp - 1;
                ivec2 b = 2 * q;
                mm = spd_prev(m, min(b.y, last.y) * wp.x + min(b.x, last.x));
                for (int y = 0; y < 3; y++) {
                    for (int x = 0; x < 3; x++) {
                        if (x < taps.x && y < taps.y) {
                            ivec2 s = min(b + ivec2(x, y), last);
                            mm = hiz_merge(mm, spd_prev(m, s.y * wp.x + s.x));
                        }
                    }
                }
            }
            spd_put(m, i, mm);
            if (all(lessThan(q, owned)) && all(lessThan(origin + q, n[m]))) {
                spd_store(m, origin + q, mm);
            }
        }
        memoryBarrierShared();
        barrier();
    }
}

#endif
