// BRDF models and their terms (SPEC §2). Every function returns f_r, without the cosine.
#ifndef VKR_BRDF_GLSL
#define VKR_BRDF_GLSL

#include "fresnel.glsl"

const float PI = 3.14159265358979323846;

// Lambert diffuse: f_d = k_d / π (view independent; 1/π conserves energy).
vec3 brdf_lambert(vec3 kd) {
    return kd / PI;
}

// The lecture's normalisation of Blinn-Phong: k_n = (s+2)(s+4) / (8π (2^(-s/2) + s)).
float kn_blinn_phong(float s) {
    return (s + 2.0) * (s + 4.0) / (8.0 * PI * (exp2(-0.5 * s) + s));
}

// Half vector of l and v; zero when l = -v (no specular configuration exists).
vec3 half_vector(vec3 l, vec3 v) {
    vec3 h = l + v;
    float len2 = dot(h, h);
    return len2 > 1e-12 ? h * inversesqrt(len2) : vec3(0.0);
}

// The lecture's combined model: k_d/π + k_n F(R0, l, h) (n·h)^s, F Schlick at v·h.
vec3 brdf_blinn_phong_normalized(vec3 kd, vec3 f0, float s, vec3 n, vec3 l, vec3 v) {
    vec3 h = half_vector(l, v);
    float nh = clamp(dot(n, h), 0.0, 1.0);
    float vh = clamp(dot(v, h), 0.0, 1.0);
    return brdf_lambert(kd) + kn_blinn_phong(s) * F_schlick(f0, vh) * pow(nh, s);
}

#endif
