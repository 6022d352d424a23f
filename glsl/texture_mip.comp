#version 460
#extension GL_GOOGLE_include_directive : require
// Mip generation (SPEC §5): level k+1 from level k, for any size. Each texel of the smaller
// level is the area-weighted mean of the texels of the level above that its footprint
// covers: along an axis of n → m = max(1, n / 2) texels, texel x covers [x s, (x + 1) s) with
// s = n / m, so an even axis averages pairs and an odd one (s > 2) takes three texels, each
// weighted by its overlap / s (weights sum to 1): the image's mean is kept. sRGB textures are read
// and written through UNORM views and averaged in linear space (decode, mean, encode), not
// in gamma-encoded bytes.
#include "lib/color.glsl"

layout(local_size_x = 8, local_size_y = 8) in;

layout(push_constant) uniform Mip {
    int srgb;  // 1: the texels are sRGB-encoded (alpha linear)
} mip;

layout(set = 0, binding = 0) uniform sampler2D src;              // level k
layout(set = 0, binding = 1) uniform writeonly image2D dst;      // level k + 1

// The source texels [first, first + count) covering destination texel x, and their weights.
void footprint(int x, int n, int m, out int first, out int count, out float w[3]) {
    float s = float(n) / float(m);
    float lo = float(x) * s, hi = float(x + 1) * s;
    first = int(floor(lo));
    count = min(int(ceil(hi)) - first, 3);
    for (int i = 0; i < 3; ++i) {
        float a = float(first + i);
        w[i] = i < count ? max(min(hi, a + 1.0) - max(lo, a), 0.0) / s : 0.0;
    }
}

void main() {
    ivec2 n = textureSize(src, 0);
    ivec2 m = imageSize(dst);
    ivec2 p = ivec2(gl_GlobalInvocationID.xy);
    if (any(greaterThanEqual(p, m))) {
        return;
    }
    vec4 sum = vec4(0.0);
    if (n == 2 * m) {
        // Both axes even (every level of a power-of-two texture): the 2×2 mean, the same
        // weights as the general footprint below, without its loops (~4× faster on lavapipe).
        ivec2 q = 2 * p;
        vec4 t[4] = vec4[4](texelFetch(src, q, 0), texelFetch(src, q + ivec2(1, 0), 0),
                            texelFetch(src, q + ivec2(0, 1), 0), texelFetch(src, q + ivec2(1), 0));
        for (int i = 0; i < 4; ++i) {
            if (mip.srgb == 1) {
                t[i].rgb = srgb_to_linear(t[i].rgb);
            }
            sum += 0.25 * t[i];
        }
    } else {
        int fx, cx, fy, cy;
        float wx[3], wy[3];
        footprint(p.x, n.x, m.x, fx, cx, wx);
        footprint(p.y, n.y, m.y, fy, cy, wy);
        for (int j = 0; j < cy; ++j) {
            for (int i = 0; i < cx; ++i) {
                vec4 t = texelFetch(src, ivec2(fx + i, fy + j), 0);
                if (mip.srgb == 1) {
                    t.rgb = srgb_to_linear(t.rgb);
                }
                sum += (wx[i] * wy[j]) * t;
            }
        }
    }
    if (mip.srgb == 1) {
        sum.rgb = linear_to_srgb(clamp(sum.rgb, 0.0, 1.0));
    }
    imageStore(dst, p, sum);
}
