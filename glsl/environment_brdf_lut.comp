#version 460
#extension GL_GOOGLE_include_directive : require
// Image-based lighting: the split-sum BRDF table (Karis 2013), computed once per device.
// Texel (x, y) holds, for n·v = (x + ½) / size and roughness y / (size − 1) (rows at both
// ends of 0..1, so the roughest and smoothest need no extrapolation), the scale A
// and bias B of F0 in ∫ f_spec(l, v) (n·l) dω = F0·A + B for lib/brdf.glsl's GGX model
// (D GGX, V height-correlated Smith, F Schlick, α = roughness²): with GGX-distributed half
// vectors (pdf D (n·h) / (4 v·h)) each sample weighs G_vis = 4 V (n·l)(v·h) / (n·h), and
// F_c = (1 − v·h)⁵ splits it into A += (1 − F_c) G_vis, B += F_c G_vis.
#include "lib/brdf.glsl"
#include "lib/ggx_sampling.glsl"

layout(local_size_x = 8, local_size_y = 8) in;
layout(set = 0, binding = 0) uniform writeonly image2D lut;  // RG: A, B

layout(push_constant) uniform Table {
    int size;
    int samples;
} pc;

void main() {
    ivec2 texel = ivec2(gl_GlobalInvocationID.xy);
    if (texel.x >= pc.size || texel.y >= pc.size) {
        return;
    }
    float nv = (float(texel.x) + 0.5) / float(pc.size);
    float alpha = ggx_alpha(float(texel.y) / float(pc.size - 1));
    vec3 n = vec3(0.0, 0.0, 1.0);
    vec3 v = vec3(sqrt(1.0 - nv * nv), 0.0, nv);
    float a = 0.0;
    float b = 0.0;
    uint count = uint(pc.samples);
    for (uint i = 0u; i < count; ++i) {
        vec3 h = ggx_sample_half(hammersley(i, count), n, alpha);
        float vh = dot(v, h);
        vec3 l = 2.0 * vh * h - v;
        float nl = l.z;
        if (nl > 0.0 && vh > 0.0) {
            float g = 4.0 * V_smith_ggx(nl, nv, alpha) * nl * vh / max(h.z, MIN_COS);
            float m = 1.0 - vh;
            float fc = m * m * m * m * m;
            a += (1.0 - fc) * g;
            b += fc * g;
        }
    }
    imageStore(lut, texel, vec4(a, b, 0.0, 0.0) / float(count));
}
