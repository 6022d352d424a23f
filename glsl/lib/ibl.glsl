// Image-based lighting from the scene's environment (vkrender.scene.environment), the
// split-sum form of glTF-Sample-Viewer and Karis 2013:
//   L_ibl = k_d · E(n)/π + prefiltered(r, roughness) · (F0·A + B),
// E(n)/π from nine spherical-harmonic coefficients (lib/sh9.glsl), the prefiltered cube's
// level roughness · (IBL_LEVELS − 1) along the mirror direction r, and (A, B) from the
// BRDF table at (n·v, roughness); k_d, F0 and the GGX roughness follow lib/brdf.glsl's
// conventions for the material's model (Blinn-Phong exponents map to the GGX roughness
// with the same lobe width, α = √(2 / (s + 2)); Lambert has no specular term). A scene
// without an environment compiles it out (IBL = 0) and binds 1-texel placeholders.
#ifndef VKR_IBL_GLSL
#define VKR_IBL_GLSL

#include "material.glsl"
#include "sh9.glsl"
#include "spec_ids.glsl"

layout(constant_id = SPEC_IBL) const int IBL = 0;
layout(constant_id = SPEC_IBL_LEVELS) const int IBL_LEVELS = 1;

layout(set = 0, binding = 20) uniform samplerCube ibl_specular;  // one level per roughness
layout(set = 0, binding = 21) uniform sampler2D ibl_brdf;        // RG: A, B
layout(set = 0, binding = 22, std140) uniform IblIrradianceBlock {
    vec4 coefficients[9];  // rgb: E(n)/π = Σ_k coefficients[k].rgb Y_k(n)
} ibl_irradiance;

// E(n)/π: the cosine-weighted mean radiance arriving about the unit normal n.
vec3 ibl_diffuse(vec3 n) {
    float y[9];
    sh9_basis(n, y);
    vec3 e = vec3(0.0);
    for (int k = 0; k < 9; ++k) {
        e += ibl_irradiance.coefficients[k].rgb * y[k];
    }
    return max(e, vec3(0.0));
}

// The GGX roughness of m: its own for the microfacet models, else from the exponent.
float ibl_roughness(Material m) {
    int model = int(m.params.z);
    if (model == BRDF_GGX || model == BRDF_GGX_ANISOTROPIC || model == BRDF_METALLIC_ROUGHNESS) {
        return clamp(m.params.x, 0.0, 1.0);
    }
    return clamp(sqrt(sqrt(2.0 / (m.f0_shininess.w + 2.0))), 0.0, 1.0);
}

// F0 of m: mix(0.04, base, metallic) for metallic_roughness, its F0 otherwise.
vec3 ibl_f0(Material m) {
    return int(m.params.z) == BRDF_METALLIC_ROUGHNESS
        ? mix(vec3(0.04), m.albedo.rgb, m.params.y) : m.f0_shininess.rgb;
}

// The environment's light reflected at a point of normal n toward v (both unit).
vec3 ibl_radiance(vec3 n, vec3 v, Material m) {
    if (IBL == 0) {
        return vec3(0.0);
    }
    vec3 diffuse = material_kd(m) * ibl_diffuse(n);
    if (brdf_model_enabled(BRDF_LAMBERT) && int(m.params.z) == BRDF_LAMBERT) {
        return diffuse;
    }
    float nv = clamp(dot(n, v), MIN_COS, 1.0);
    float roughness = ibl_roughness(m);
    float rows = float(textureSize(ibl_brdf, 0).y);  // row j: roughness j / (rows − 1)
    vec2 ab = textureLod(ibl_brdf, vec2(nv, (roughness * (rows - 1.0) + 0.5) / rows), 0.0).rg;
    vec3 prefiltered = textureLod(ibl_specular, reflect(-v, n),
                                  roughness * float(IBL_LEVELS - 1)).rgb;
    return diffuse + prefiltered * (ibl_f0(m) * ab.x + ab.y);
}

#endif
