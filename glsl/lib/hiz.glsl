// The hierarchical depth buffer (SPEC §7): the footprint of a reduction step, and the
// conservative occlusion test over the pyramid (vkrender/hiz.py is the host twin).
// Level k+1 of an axis of n texels has max(1, n / 2) texels. A texel holds the (min, max)
// of exactly the level-0 texels whose area overlaps its own in [0, 1]² (hiz_footprint);
// where the level above gives that (vkrender.hiz.level_plan), texel j reduces its texels
// 2j, 2j+1, and 2j+2 too when n is odd (hiz_taps), else it reduces level 0 directly.
#ifndef VKR_HIZ_GLSL
#define VKR_HIZ_GLSL

// Texel ranges of the occlusion test are widened by 1 / HIZ_RANGE_EPS_INV texels, so
// float rounding cannot drop a covered texel.
#define HIZ_RANGE_EPS_INV 128

// The direct levels' rows (hiz_direct_rows.comp) read level 0 through the (min, max) of
// each run of HIZ_ROW_BLOCK depths of a row (hiz_direct_blocks.comp, the first
// HIZ_ROW_BLOCK-th of the rows image's columns), level 0 itself only at a footprint's ends.
#define HIZ_ROW_BLOCK 8

// hiz_reduce*.comp: the taps (hiz_taps of the source level) as specialisation constants,
// so the footprint loops unroll to exactly the texels they read: lavapipe runs a branch on
// a value it cannot see is uniform for every lane, fetches included (3×3 fetches for 2×2).
#ifdef HIZ_TAPS_SPEC
#include "spec_ids.glsl"
layout(constant_id = SPEC_HIZ_TAPS_X) const int HIZ_TAPS_X = 2;
layout(constant_id = SPEC_HIZ_TAPS_Y) const int HIZ_TAPS_Y = 2;
#endif

// How many level-k texels per axis one level-(k+1) texel reduces: 1, 2 or 3.
ivec2 hiz_taps(ivec2 src_size) {
    return ivec2(src_size.x == 1 ? 1 : 2 + (src_size.x & 1),
                 src_size.y == 1 ? 1 : 2 + (src_size.y & 1));
}

// floor(a / b) for 0 <= a < 2^31, 0 < b, a / b < 2^22 (the pyramid's are below 16384),
// exactly: the float quotient, then one step up or down where it rounded across an
// integer. lavapipe divides integer vectors lane by lane (the direct levels' row passes
// spent most of their time in four such divisions); float division and integer
// multiplication run on all lanes at once.
ivec2 hiz_div(ivec2 a, ivec2 b) {
    ivec2 q = ivec2(vec2(a) / vec2(b));
    q -= ivec2(greaterThan(q * b, a));
    q += ivec2(lessThanEqual((q + 1) * b, a));
    return q;
}

int hiz_div(int a, int b) {
    return hiz_div(ivec2(a), ivec2(b)).x;
}

// The level-0 texels under texel p of a level of `size` texels, base level `size0`:
// floor(p n0 / n) .. ceil((p+1) n0 / n) - 1 per axis, inclusive (exact in integers: sizes
// are at most 16384, so p n0 < 2^31).
void hiz_footprint(ivec2 p, ivec2 size0, ivec2 size, out ivec2 lo, out ivec2 hi) {
    lo = hiz_div(p * size0, size);
    hi = hiz_div((p + 1) * size0 + size - 1, size) - 1;
}

// (min, max) of two (min, max) pairs.
vec2 hiz_merge(vec2 a, vec2 b) {
    return vec2(min(a.x, b.x), max(a.y, b.y));
}

// Whether an object whose nearest depth is `depth` and whose screen footprint lies in the
// pixel rectangle `rect` (x0, y0, x1, y1; level-0 pixels, row 0 at the top) is hidden:
// true only if every level-0 depth under `rect` is nearer than `depth`. Takes the finest
// level where `rect` covers at most 2×2 texels. An off-screen rectangle is hidden.
// `pyramid`: the max pyramid (R32F, one mip a level; vkrender.techniques.depth_pyramid).
bool hiz_is_occluded(sampler2D pyramid, vec4 rect, float depth) {
    ivec2 base = textureSize(pyramid, 0);
    rect.xy = max(rect.xy, vec2(0.0));
    rect.zw = min(rect.zw, vec2(base));
    if (!(rect.z > rect.x && rect.w > rect.y)) {
        return true;
    }
    float eps = 1.0 / float(HIZ_RANGE_EPS_INV);
    // Sizes from the base, by the mip rule: lavapipe's textureQueryLevels and textureSize
    // at lod > 0 gave other values on this pyramid (measured).
    int levels = findMSB(max(base.x, base.y)) + 1;
    for (int k = 0; k < levels; k++) {
        ivec2 size = max(base >> k, ivec2(1));  // floor halving, as Vulkan sizes mips
        vec2 s = vec2(size) / vec2(base);
        ivec2 lo = max(ivec2(floor(rect.xy * s - eps)), ivec2(0));
        ivec2 hi = min(ivec2(ceil(rect.zw * s + eps)) - 1, size - 1);
        if (all(lessThanEqual(hi - lo, ivec2(1)))) {
            float far = max(max(texelFetch(pyramid, lo, k).r,
                                texelFetch(pyramid, ivec2(hi.x, lo.y), k).r),
                            max(texelFetch(pyramid, ivec2(lo.x, hi.y), k).r,
                                texelFetch(pyramid, hi, k).r));
            return depth > far;
        }
    }
    return false;  // not reached: the 1×1 level covers every rectangle
}

#endif
