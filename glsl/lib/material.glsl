// Materials as the passes and the BRDF test kernel see them, and the BRDF each one selects.
// The BRDF_* ids are declared here only: vkrender reads them from this file
// (vkrender.glsl_constants), as it reads binding numbers from the SPIR-V.
#ifndef VKR_MATERIAL_GLSL
#define VKR_MATERIAL_GLSL

#include "brdf.glsl"
#include "spec_ids.glsl"

#define BRDF_BLINN_PHONG_NORMALIZED 0  // the lecture's model: the default (all-zero params)
#define BRDF_LAMBERT 1
#define BRDF_PHONG 2
#define BRDF_BLINN_PHONG 3
#define BRDF_COOK_TORRANCE 4
#define BRDF_GGX 5
#define BRDF_GGX_ANISOTROPIC 6
#define BRDF_METALLIC_ROUGHNESS 7

struct Material {
    vec4 albedo;         // rgb k_d (linear; base colour for metallic_roughness), a unused
    vec4 f0_shininess;   // rgb F0 (k_s for phong, blinn_phong), w = shininess s
    vec4 params;         // x roughness, y metallic, z model id (BRDF_*), w anisotropy
};

// A pass whose scene's materials differ only in albedo (spheres-1080p's do) compiles the
// shared rest in (SHARED_MATERIAL = 1): a pixel then reads its albedo alone, not the
// 12 floats of an instance's material, which lavapipe gathers lane by lane.
layout(constant_id = SPEC_SHARED_MATERIAL) const int SHARED_MATERIAL = 0;
layout(constant_id = SPEC_SHARED_F0_R) const float shared_f0_r = 0.0;
layout(constant_id = SPEC_SHARED_F0_G) const float shared_f0_g = 0.0;
layout(constant_id = SPEC_SHARED_F0_B) const float shared_f0_b = 0.0;
layout(constant_id = SPEC_SHARED_SHININESS) const float shared_shininess = 0.0;
layout(constant_id = SPEC_SHARED_ROUGHNESS) const float shared_roughness = 0.0;
layout(constant_id = SPEC_SHARED_METALLIC) const float shared_metallic = 0.0;
layout(constant_id = SPEC_SHARED_MODEL) const float shared_model = 0.0;
layout(constant_id = SPEC_SHARED_ANISOTROPY) const float shared_anisotropy = 0.0;

// The shared material (SHARED_MATERIAL = 1) with albedo k_d.
Material shared_material(vec3 albedo) {
    return Material(vec4(albedo, 1.0),
                    vec4(shared_f0_r, shared_f0_g, shared_f0_b, shared_shininess),
                    vec4(shared_roughness, shared_metallic, shared_model, shared_anisotropy));
}

// The diffuse albedo k_d (also the ambient factor k_a = k_d): base (1 - metallic) for
// metallic_roughness, the albedo otherwise.
vec3 material_kd(Material m) {
    int model = int(m.params.z);
    return model == BRDF_METALLIC_ROUGHNESS ? m.albedo.rgb * (1.0 - m.params.y) : m.albedo.rgb;
}

// Bit (1 << BRDF_x): this pipeline may meet materials of model x. lavapipe evaluates every
// branch a pixel could take (masked), so a pass sets this specialisation constant to the models
// of its scene and the others compile out; a material whose bit is clear renders as the
// default model. All bits by default.
layout(constant_id = SPEC_BRDF_MODEL_MASK) const uint BRDF_MODEL_MASK = 0xFFFFFFFFu;

// Whether `model` can occur in this pipeline (folds to a constant at pipeline creation).
bool brdf_model_enabled(int model) {
    return (BRDF_MODEL_MASK & (1u << uint(model))) != 0u;
}

// Whether the pipeline can only meet the default model (then passes take its fast path alone).
bool brdf_default_only() {
    return BRDF_MODEL_MASK == (1u << uint(BRDF_BLINN_PHONG_NORMALIZED));
}

// f_r(l, v) of BRDF `model` with m's parameters (without the cosine); t is the tangent of
// anisotropic GGX. Models outside BRDF_MODEL_MASK fall through to the default model.
vec3 brdf_of_model(int model, Material m, vec3 n, vec3 t, vec3 l, vec3 v) {
    vec3 kd = m.albedo.rgb;
    vec3 f0 = m.f0_shininess.rgb;
    float s = m.f0_shininess.w;
    float roughness = m.params.x;
    if (brdf_model_enabled(BRDF_LAMBERT) && model == BRDF_LAMBERT) {
        return brdf_lambert(kd);
    }
    if (brdf_model_enabled(BRDF_PHONG) && model == BRDF_PHONG) {
        return brdf_phong(kd, f0, s, n, l, v);
    }
    if (brdf_model_enabled(BRDF_BLINN_PHONG) && model == BRDF_BLINN_PHONG) {
        return brdf_blinn_phong(kd, f0, s, n, l, v);
    }
    if (brdf_model_enabled(BRDF_COOK_TORRANCE) && model == BRDF_COOK_TORRANCE) {
        return brdf_cook_torrance(kd, f0, s, n, l, v);
    }
    if (brdf_model_enabled(BRDF_GGX) && model == BRDF_GGX) {
        return brdf_ggx(kd, f0, roughness, n, l, v);
    }
    if (brdf_model_enabled(BRDF_GGX_ANISOTROPIC) && model == BRDF_GGX_ANISOTROPIC) {
        return brdf_ggx_anisotropic(kd, f0, roughness, m.params.w, n, t, l, v);
    }
    if (brdf_model_enabled(BRDF_METALLIC_ROUGHNESS) && model == BRDF_METALLIC_ROUGHNESS) {
        return brdf_metallic_roughness(kd, m.params.y, roughness, n, l, v);
    }
    return brdf_blinn_phong_normalized(kd, f0, s, n, l, v);
}

// f_r(l, v) of the material's own model (params.z).
vec3 material_brdf(Material m, vec3 n, vec3 t, vec3 l, vec3 v) {
    return brdf_of_model(int(m.params.z), m, n, t, l, v);
}

#endif
