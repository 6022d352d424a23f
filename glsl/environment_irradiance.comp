#version 460
#extension GL_GOOGLE_include_directive : require
// Image-based lighting, step 3: diffuse irradiance as nine spherical-harmonic coefficients
// (lib/sh9.glsl). One workgroup: each invocation sums L · Y_k · dω over a share of the
// texels of one level of the environment cube (its face size `size`), shared memory adds
// the shares, and invocation 0 writes the coefficients scaled by the cosine lobe's
// Â_l / π and by 4π / Σ dω (the texel solid angles' sum, so a constant is exact).
#include "lib/cube_texel.glsl"
#include "lib/sh9.glsl"

#define GROUP 64
layout(local_size_x = GROUP) in;
layout(set = 0, binding = 0) uniform samplerCube environment;
layout(set = 0, binding = 1, std430) writeonly buffer IrradianceSH {
    vec4 coefficients[9];  // rgb: E(n)/π = Σ_k coefficients[k].rgb Y_k(n)
};

layout(push_constant) uniform Projection {
    int size;    // face size of the level read
    float lod;   // that level
} pc;

shared vec3 s_sum[GROUP][9];
shared float s_weight[GROUP];

void main() {
    uint me = gl_LocalInvocationIndex;
    vec3 sum[9];
    for (int k = 0; k < 9; ++k) {
        sum[k] = vec3(0.0);
    }
    float weight = 0.0;
    int size = pc.size;
    int texels = 6 * size * size;
    for (int i = int(me); i < texels; i += GROUP) {
        int face = i / (size * size);
        int rest = i - face * size * size;
        ivec2 texel = ivec2(rest % size, rest / size);
        vec3 d = cube_texel_direction(texel, face, size);
        float dw = cube_texel_solid_angle(texel, size);
        vec3 L = textureLod(environment, d, pc.lod).rgb * dw;
        float y[9];
        sh9_basis(d, y);
        for (int k = 0; k < 9; ++k) {
            sum[k] += L * y[k];
        }
        weight += dw;
    }
    for (int k = 0; k < 9; ++k) {
        s_sum[me][k] = sum[k];
    }
    s_weight[me] = weight;
    barrier();
    if (me == 0u) {
        float total = 0.0;
        for (int j = 0; j < GROUP; ++j) {
            total += s_weight[j];
        }
        float scale = 4.0 * 3.14159265358979323846 / total;
        for (int k = 0; k < 9; ++k) {
            vec3 c = vec3(0.0);
            for (int j = 0; j < GROUP; ++j) {
                c += s_sum[j][k];
            }
            coefficients[k] = vec4(c * (scale * sh9_cosine_band(k)), 0.0);
        }
    }
}
