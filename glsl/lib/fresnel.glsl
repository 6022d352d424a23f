// Fresnel reflectance (SPEC §2).
#ifndef VKR_FRESNEL_GLSL
#define VKR_FRESNEL_GLSL

// Schlick: R(θ) = R0 + (1 - R0)(1 - cos θ)^5; cos θ clamped to [0,1] so pow never sees < 0.
vec3 F_schlick(vec3 f0, float cos_theta) {
    float m = 1.0 - clamp(cos_theta, 0.0, 1.0);
    float m2 = m * m;
    return f0 + (1.0 - f0) * (m2 * m2 * m);
}

#endif
