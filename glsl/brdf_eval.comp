#version 460
#extension GL_GOOGLE_include_directive : require
// GPU test kernel of vkrender.brdf: evaluates one BRDF model (through material_brdf, as the
// passes do) or one term of lib/brdf.glsl / lib/fresnel.glsl for every sample.
// Inputs are fields of one float array; a field is one value per sample, or one value for all
// (its bit in `broadcast`). FIELD_* and TERM_* are read by vkrender/brdf.py from this file.
#include "lib/brdf.glsl"
#include "lib/fresnel.glsl"
#include "lib/material.glsl"

#define FIELD_N 0           // vec3 normal
#define FIELD_L 1           // vec3 toward the light
#define FIELD_V 2           // vec3 toward the eye
#define FIELD_TANGENT 3     // vec3 tangent; (0,0,0): tangent_from_normal(n)
#define FIELD_KD 4          // rgb k_d / base colour
#define FIELD_F0 5          // rgb F0 / k_s
#define FIELD_SHININESS 6
#define FIELD_ROUGHNESS 7
#define FIELD_METALLIC 8
#define FIELD_ANISOTROPY 9
#define FIELD_COS_THETA 10
#define FIELD_ETA 11
#define FIELD_COUNT 12

#define TERM_D_GGX 0
#define TERM_G_SMITH_GGX 1
#define TERM_D_GGX_ANISOTROPIC 2
#define TERM_G_SMITH_GGX_ANISOTROPIC 3
#define TERM_F_SCHLICK 4
#define TERM_F_DIELECTRIC 5
#define TERM_F_DIELECTRIC_S 6
#define TERM_F_DIELECTRIC_P 7
#define TERM_BLINN_PHONG_INVERSE_SQUARE 8  // the field l holds the light's offset d

layout(local_size_x = 64) in;

layout(push_constant, std430) uniform Push {
    uint base;                  // first sample of this dispatch
    uint count;                 // number of samples
    int model;                  // BRDF_* id, or -1 to evaluate `term`
    int term;                   // TERM_* id when model < 0
    uint broadcast;             // bit f: field f holds one value for every sample
    uint offset[FIELD_COUNT];   // start of field f in `data`, in floats
} pc;

layout(set = 0, binding = 0, std430) readonly buffer Inputs {
    float data[];
};

layout(set = 0, binding = 1, std430) writeonly buffer Outputs {
    float result[];
};

// Field f of sample i: data[offset + i], or data[offset] when broadcast.
float scalar_field(int f, uint i) {
    uint k = (pc.broadcast & (1u << f)) != 0u ? 0u : i;
    return data[pc.offset[f] + k];
}

// Vector field f of sample i: data[offset + 3i ..], or data[offset ..] when broadcast.
vec3 vec3_field(int f, uint i) {
    uint k = pc.offset[f] + ((pc.broadcast & (1u << f)) != 0u ? 0u : 3u * i);
    return vec3(data[k], data[k + 1u], data[k + 2u]);
}

// One term: D and G at h = half_vector(l, v); F from cos θ (and η).
vec3 eval_term(int term, uint i, vec3 n, vec3 t, vec3 l, vec3 v) {
    float roughness = scalar_field(FIELD_ROUGHNESS, i);
    float nl = clamp(dot(n, l), MIN_COS, 1.0);
    float nv = clamp(dot(n, v), MIN_COS, 1.0);
    vec2 alpha2 = ggx_alpha_anisotropic(roughness, scalar_field(FIELD_ANISOTROPY, i));
    float cos_theta = scalar_field(FIELD_COS_THETA, i);
    float eta = scalar_field(FIELD_ETA, i);
    switch (term) {
    case TERM_D_GGX:
        return vec3(D_ggx(n, half_vector(l, v), ggx_alpha(roughness)));
    case TERM_G_SMITH_GGX:
        return vec3(G_smith_ggx(nl, nv, ggx_alpha(roughness)));
    case TERM_D_GGX_ANISOTROPIC:
        return vec3(D_ggx_anisotropic(tangent_frame(n, t), half_vector(l, v), alpha2));
    case TERM_G_SMITH_GGX_ANISOTROPIC:
        return vec3(4.0 * nl * nv * V_smith_ggx_anisotropic(tangent_frame(n, t), l, v, alpha2));
    case TERM_F_SCHLICK:
        return F_schlick(vec3_field(FIELD_F0, i), cos_theta);
    case TERM_F_DIELECTRIC:
        return vec3(F_dielectric(cos_theta, eta));
    case TERM_F_DIELECTRIC_S:
        return vec3(F_dielectric_s(cos_theta, eta));
    case TERM_BLINN_PHONG_INVERSE_SQUARE: {
        float s = scalar_field(FIELD_SHININESS, i);
        return blinn_phong_normalized_inverse_square(
            brdf_lambert(vec3_field(FIELD_KD, i)), vec3_field(FIELD_F0, i), s, kn_blinn_phong(s),
            l, n, v, dot(n, v));
    }
    case TERM_F_DIELECTRIC_P:
    default:
        return vec3(F_dielectric_p(cos_theta, eta));
    }
}

// f_r (or the term) of sample i into result[3i .. 3i+2].
void main() {
    uint i = pc.base + gl_GlobalInvocationID.x;
    if (i >= pc.count) {
        return;
    }
    vec3 n = vec3_field(FIELD_N, i);
    vec3 l = vec3_field(FIELD_L, i);
    vec3 v = vec3_field(FIELD_V, i);
    vec3 t = vec3_field(FIELD_TANGENT, i);
    if (dot(t, t) == 0.0) {
        t = tangent_from_normal(n);
    }
    vec3 r;
    if (pc.model >= 0) {
        Material m;
        m.albedo = vec4(vec3_field(FIELD_KD, i), 1.0);
        m.f0_shininess = vec4(vec3_field(FIELD_F0, i), scalar_field(FIELD_SHININESS, i));
        m.params = vec4(scalar_field(FIELD_ROUGHNESS, i), scalar_field(FIELD_METALLIC, i),
                        float(pc.model), scalar_field(FIELD_ANISOTROPY, i));
        r = material_brdf(m, n, t, l, v);
    } else {
        r = eval_term(pc.term, i, n, t, l, v);
    }
    result[3u * i] = r.x;
    result[3u * i + 1u] = r.y;
    result[3u * i + 2u] = r.z;
}
