#version 460
#extension GL_GOOGLE_include_directive : require
// The resolve of a multisampled forward frame (SPEC §1): the N samples of the linear
// radiance are averaged, L = (1/N) Σ L_i, in linear space (summed pairwise, so N equal
// samples give exactly their value: a fully covered pixel resolves to what one sample
// per pixel renders), and only then tone mapped and
// encoded for display (lib/display.glsl), so an edge pixel half covered by a white surface
// over black shows encode(0.5) = 188, not the mean of the encoded bytes (128). The depth
// kept is the nearest of the samples', min_i d_i (what the depth pyramid and a readback of
// depth see: a surface covering any sample of the pixel).
#include "lib/display.glsl"
#include "lib/spec_ids.glsl"

layout(constant_id = SPEC_MSAA_SAMPLES) const int MSAA_SAMPLES = 4;

layout(set = 0, binding = 0) uniform sampler2DMS linear_samples;
layout(set = 0, binding = 1) uniform sampler2DMS depth_samples;

layout(location = 0) out vec4 out_color;
layout(location = 1) out vec4 out_linear;

const int MAX_SAMPLES = 16;

void main() {
    ivec2 p = ivec2(gl_FragCoord.xy);
    vec4 s[MAX_SAMPLES];
    float depth = 1.0;
    for (int i = 0; i < MSAA_SAMPLES; ++i) {
        s[i] = texelFetch(linear_samples, p, i);
        depth = min(depth, texelFetch(depth_samples, p, i).r);
    }
    for (int width = MSAA_SAMPLES / 2; width >= 1; width /= 2) {  // N is a power of two
        for (int i = 0; i < width; ++i) {
            s[i] = s[2 * i] + s[2 * i + 1];
        }
    }
    vec4 L = s[0] / float(MSAA_SAMPLES);
    // A transparent background's samples are all 0: the mean is premultiplied by the
    // coverage L.a; the outputs hold straight alpha (an opaque frame has L.a = 1 exactly).
    if (L.a > 0.0 && L.a < 1.0) {
        L.rgb /= L.a;
    }
    out_linear = L;
    out_color = vec4(display_color(L.rgb).rgb, L.a);
    gl_FragDepth = depth;
}
