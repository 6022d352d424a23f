#version 460
#extension GL_GOOGLE_include_directive : require
// Image-based lighting, step 2: one level of the prefiltered specular cube (Karis 2013),
// roughness r: for each texel's direction n (taken as normal, view and mirror direction
// alike), the GGX-weighted mean of the environment, estimated from `samples` GGX half
// vectors (Hammersley points) as Σ L(l) (n·l) / Σ (n·l). Filtered importance sampling
// (Colbert & Křivánek 2007): each sample reads the environment's mip level whose texel
// covers the sample's share of the lobe's solid angle, 1 / (samples · pdf), pdf = D / 4
// (without their +1 level bias, which blurred a 12° sun 15 % too bright at roughness 1).
// One sample at roughness 0: the mirror reads the environment itself.
#include "lib/brdf.glsl"
#include "lib/cube_texel.glsl"
#include "lib/ggx_sampling.glsl"

layout(local_size_x = 8, local_size_y = 8) in;
layout(set = 0, binding = 0) uniform samplerCube environment;      // every level
layout(set = 0, binding = 1) uniform writeonly image2DArray level; // the level written

layout(push_constant) uniform Prefilter {
    float roughness;
    int size;          // this level's face size
    int samples;
    int source_size;   // the environment's level-0 face size
} pc;

void main() {
    ivec2 texel = ivec2(gl_GlobalInvocationID.xy);
    int face = int(gl_GlobalInvocationID.z);
    if (texel.x >= pc.size || texel.y >= pc.size) {
        return;
    }
    vec3 n = cube_texel_direction(texel, face, pc.size);
    if (pc.samples <= 1) {
        imageStore(level, ivec3(texel, face), vec4(textureLod(environment, n, 0.0).rgb, 1.0));
        return;
    }
    float alpha = ggx_alpha(pc.roughness);
    float texel_solid_angle = 4.0 * PI / (6.0 * float(pc.source_size * pc.source_size));
    vec3 sum = vec3(0.0);
    float weight = 0.0;
    uint count = uint(pc.samples);
    for (uint i = 0u; i < count; ++i) {
        vec3 h = ggx_sample_half(hammersley(i, count), n, alpha);
        vec3 l = 2.0 * dot(n, h) * h - n;
        float nl = dot(n, l);
        if (nl > 0.0) {
            float pdf = D_ggx(n, h, alpha) * 0.25;
            float sample_solid_angle = 1.0 / (float(count) * pdf);
            float lod = max(0.5 * log2(sample_solid_angle / texel_solid_angle), 0.0);
            sum += textureLod(environment, l, lod).rgb * nl;
            weight += nl;
        }
    }
    imageStore(level, ivec3(texel, face), vec4(sum / max(weight, 1e-12), 1.0));
}
