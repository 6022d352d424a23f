// Exponential height fog, single scattering (the lecture's air scattering over large
// distances; vkrender/scene/fog.py writes the integral down). Along the view ray from the
// eye to x, of length D: τ = σ_t(eye_y) D φ(k v_y D), φ(u) = (1 - e^{-u}) / u, the
// transmittance T = e^{-τ}, and the in-scattered radiance
// S = albedo (p_HG(cos θ) E_sun + ambient) (1 - T). fog_apply(L, x) = L T + S.
// FOG = 0 (a scene without fog) compiles every use out.
#ifndef VKR_FOG_GLSL
#define VKR_FOG_GLSL

#include "scene.glsl"
#include "spec_ids.glsl"

layout(constant_id = SPEC_FOG) const int FOG = 0;
layout(constant_id = SPEC_FOG_DENSITY) const float FOG_DENSITY = 0.0;
layout(constant_id = SPEC_FOG_FALLOFF) const float FOG_FALLOFF = 0.0;
layout(constant_id = SPEC_FOG_HEIGHT) const float FOG_HEIGHT = 0.0;
layout(constant_id = SPEC_FOG_G) const float FOG_G = 0.0;
layout(constant_id = SPEC_FOG_ALBEDO_R) const float FOG_ALBEDO_R = 0.0;
layout(constant_id = SPEC_FOG_ALBEDO_G) const float FOG_ALBEDO_G = 0.0;
layout(constant_id = SPEC_FOG_ALBEDO_B) const float FOG_ALBEDO_B = 0.0;
layout(constant_id = SPEC_FOG_SUN_X) const float FOG_SUN_X = 0.0;  // direction of travel
layout(constant_id = SPEC_FOG_SUN_Y) const float FOG_SUN_Y = 0.0;
layout(constant_id = SPEC_FOG_SUN_Z) const float FOG_SUN_Z = 0.0;
layout(constant_id = SPEC_FOG_SUN_E_R) const float FOG_SUN_E_R = 0.0;  // irradiance π L_i
layout(constant_id = SPEC_FOG_SUN_E_G) const float FOG_SUN_E_G = 0.0;
layout(constant_id = SPEC_FOG_SUN_E_B) const float FOG_SUN_E_B = 0.0;

#define FOG_PI 3.14159265358979

// φ(u) = (1 - e^{-u}) / u, by its series near 0 where the quotient loses its digits.
float fog_phi(float u) {
    if (abs(u) < 1e-3) {
        return 1.0 - u * (0.5 - u / 6.0);
    }
    return (1.0 - exp(-u)) / u;
}

// Henyey–Greenstein phase function, normalised over the sphere.
float fog_phase_hg(float cos_theta, float g) {
    float d = 1.0 + g * g - 2.0 * g * cos_theta;
    return (1.0 - g * g) / (4.0 * FOG_PI * d * sqrt(d));
}

// Optical depth from the eye e along unit v over the distance d.
float fog_optical_depth(vec3 e, vec3 v, float d) {
    float sigma_eye = FOG_DENSITY * exp(-FOG_FALLOFF * (e.y - FOG_HEIGHT));
    return sigma_eye * d * fog_phi(FOG_FALLOFF * v.y * d);
}

// The radiance L of the surface point x as the eye sees it through the fog.
vec3 fog_apply(vec3 L, vec3 x) {
    if (FOG == 0) {
        return L;
    }
    vec3 e = view.eye.xyz;
    vec3 r = x - e;
    float d = length(r);
    if (d <= 0.0) {
        return L;
    }
    vec3 v = r / d;
    float t = exp(-fog_optical_depth(e, v, d));
    vec3 sun_dir = vec3(FOG_SUN_X, FOG_SUN_Y, FOG_SUN_Z);
    vec3 sun_e = vec3(FOG_SUN_E_R, FOG_SUN_E_G, FOG_SUN_E_B);
    vec3 albedo = vec3(FOG_ALBEDO_R, FOG_ALBEDO_G, FOG_ALBEDO_B);
    vec3 lit = fog_phase_hg(dot(sun_dir, -v), FOG_G) * sun_e + frame.ambient.rgb;
    return L * t + albedo * lit * (1.0 - t);
}

#endif
