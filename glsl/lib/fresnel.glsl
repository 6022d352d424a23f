// Fresnel reflectance (SPEC §2): Schlick's approximation and the exact equations for a
// dielectric boundary. η = n_t / n_i is the relative index of refraction (η < 1: from the
// denser medium, where total internal reflection exists).
#ifndef VKR_FRESNEL_GLSL
#define VKR_FRESNEL_GLSL

// Schlick: R(θ) = R0 + (1 - R0)(1 - cos θ)^5; cos θ clamped to [0,1] so pow never sees < 0.
vec3 F_schlick(vec3 f0, float cos_theta) {
    float m = 1.0 - clamp(cos_theta, 0.0, 1.0);
    float m2 = m * m;
    return f0 + (1.0 - f0) * (m2 * m2 * m);
}

// Snell's law: cos θ_t = √(1 - sin²θ_t), sin²θ_t = (1 - cos²θ_i) / η²; -1 past the critical
// angle (total internal reflection).
float fresnel_cos_transmitted(float cos_i, float eta) {
    float sin2_t = (1.0 - cos_i) * (1.0 + cos_i) / (eta * eta);
    return sin2_t >= 1.0 ? -1.0 : sqrt(1.0 - sin2_t);
}

// s-polarised: R_s = ((cos θ_i - η cos θ_t) / (cos θ_i + η cos θ_t))²; 1 under TIR.
float F_dielectric_s(float cos_theta, float eta) {
    float ci = clamp(cos_theta, 0.0, 1.0);
    float ct = fresnel_cos_transmitted(ci, eta);
    if (ct < 0.0) {
        return 1.0;
    }
    float r = (ci - eta * ct) / (ci + eta * ct);
    return r * r;
}

// p-polarised: R_p = ((η cos θ_i - cos θ_t) / (η cos θ_i + cos θ_t))²; 1 under TIR, 0 at
// Brewster's angle (tan θ_B = η).
float F_dielectric_p(float cos_theta, float eta) {
    float ci = clamp(cos_theta, 0.0, 1.0);
    float ct = fresnel_cos_transmitted(ci, eta);
    if (ct < 0.0) {
        return 1.0;
    }
    float r = (eta * ci - ct) / (eta * ci + ct);
    return r * r;
}

// Unpolarised light: R = (R_s + R_p) / 2; ((η-1)/(η+1))² at normal incidence.
float F_dielectric(float cos_theta, float eta) {
    return 0.5 * (F_dielectric_s(cos_theta, eta) + F_dielectric_p(cos_theta, eta));
}

#endif
