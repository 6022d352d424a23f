// Importance sampling of the GGX distribution (Karis 2013, "Real Shading in Unreal Engine
// 4"), shared by the environment prefilter and the split-sum BRDF table: Hammersley points,
// and the half vector h with density D(h) (n·h) about the normal n.
#ifndef VKR_GGX_SAMPLING_GLSL
#define VKR_GGX_SAMPLING_GLSL

#include "brdf.glsl"

// Point i of an n-point Hammersley set: (i / n, radical inverse of i in base 2).
vec2 hammersley(uint i, uint n) {
    return vec2(float(i) / float(n), float(bitfieldReverse(i)) * 2.3283064365386963e-10);
}

// The GGX half vector for the unit square point xi, about n, roughness α (α = ggx_alpha):
// cos²θ_h = (1 − ξ₂) / (1 + (α² − 1) ξ₂), φ = 2π ξ₁.
vec3 ggx_sample_half(vec2 xi, vec3 n, float alpha) {
    float a2 = alpha * alpha;
    float phi = 2.0 * PI * xi.x;
    float cos_t = sqrt((1.0 - xi.y) / (1.0 + (a2 - 1.0) * xi.y));
    float sin_t = sqrt(max(1.0 - cos_t * cos_t, 0.0));
    vec3 up = abs(n.z) < 0.999 ? vec3(0.0, 0.0, 1.0) : vec3(1.0, 0.0, 0.0);
    vec3 tx = normalize(cross(up, n));
    vec3 ty = cross(n, tx);
    return normalize(tx * (sin_t * cos(phi)) + ty * (sin_t * sin(phi)) + n * cos_t);
}

#endif
