// Shading a point with every light of the scene (SPEC §3):
// L = k_d·ambient + Σ_i f_r(l_i, v) max(n·l_i, 0) π L_i att_i.
//
// Speed: lavapipe executes both sides of a branch that varies per pixel (masked), so a
// per-light dispatch on the model costs every model the pipeline enables. `shade` branches
// once, outside the light loop: the default (lecture) model runs its own loop, every other
// model the dispatching loop. A pass that sets BRDF_MODEL_MASK (material.glsl) to its scene's
// models pays only for those; with the default model alone the dispatch compiles out.
#ifndef VKR_SHADING_GLSL
#define VKR_SHADING_GLSL

#include "baked_lights.glsl"
#include "brdf.glsl"
#include "fog.glsl"
#include "ibl.glsl"
#include "material.glsl"
#include "scene.glsl"
#include "shadows.glsl"

#define SHADING_FLAT 0
#define SHADING_GOURAUD 1
#define SHADING_PHONG 2

// Ambient term L_a = k_a · ambient with k_a = k_d (the lecture's stand-in for indirect light).
vec3 shade_ambient(Material m) {
    return material_kd(m) * frame.ambient.rgb;
}

// One light: f_r(l, v) max(n·l, 0) π L_i att, f_r by m's model; anisotropic GGX gets its
// tangent from tangent_from_normal(n).
vec3 shade_light(Light light, vec3 x, vec3 n, vec3 v, Material m) {
    LightSample ls = sample_light(light, x);
    float nl = dot(n, ls.l);
    if (nl <= 0.0) {
        return vec3(0.0);
    }
    int model = int(m.params.z);
    bool anisotropic = brdf_model_enabled(BRDF_GGX_ANISOTROPIC) && model == BRDF_GGX_ANISOTROPIC;
    vec3 t = anisotropic ? tangent_from_normal(n) : n;  // other models ignore t
    return brdf_of_model(model, m, n, t, ls.l, v) * (nl * PI * shadow_visibility(light, x, n))
        * ls.radiance;
}

// Whether every light of the pass is a plain point light (no spot cone, no range window),
// known when the pipeline is built: then the lecture loop takes the inverse-square term.
const bool POINT_LIGHTS_ONLY = (LIGHT_FEATURES & ~(1u << LIGHT_POINT)) == 0u;

// One light through the lecture's model (the default), without the model dispatch and
// without a branch (lavapipe would run both sides). nv = n·v, kn = kn_blinn_phong(s) and
// kd_pi = k_d/π are per-point constants the caller hoists.
vec3 shade_light_lecture(Light light, vec3 x, vec3 n, vec3 v, float nv, float kn, vec3 kd_pi,
                         Material m) {
    if (POINT_LIGHTS_ONLY) {
        vec3 L = blinn_phong_normalized_inverse_square(
                     kd_pi, m.f0_shininess.rgb, m.f0_shininess.w, kn,
                     light.position_type.xyz - x, n, v, nv)
            * (PI * light.radiance_range.rgb);
        return SHADOWS == 0 ? L : L * shadow_visibility(light, x, n);
    }
    LightSample ls = sample_light(light, x);
    float nl = dot(n, ls.l);
    vec3 f = brdf_blinn_phong_normalized_dots(m.albedo.rgb, m.f0_shininess.rgb, m.f0_shininess.w,
                                              kn, nl, nv, dot(ls.l, v));
    return f * (max(nl, 0.0) * PI * shadow_visibility(light, x, n)) * ls.radiance;
}

// Whether m takes the lecture model's loop; passes branch on it outside their light loops.
bool shade_as_lecture(Material m) {
    return brdf_default_only() || int(m.params.z) == BRDF_BLINN_PHONG_NORMALIZED;
}

// Σ over the scene's lights of the lecture model's term (no ambient): from the baked lights
// (lib/baked_lights.glsl) when the pipeline has them, else from the light uniform buffer.
vec3 shade_lights_lecture(vec3 x, vec3 n, vec3 v, Material m) {
    float nv = dot(n, v);
    float kn = kn_blinn_phong(m.f0_shininess.w);
    vec3 kd_pi = brdf_lambert(m.albedo.rgb);
    vec3 L = vec3(0.0);
    if (BAKED_LIGHTS > 0) {
#define VKR_STEP(i) if (i < BAKED_LIGHTS) { \
            L += shade_light_lecture(baked_light_##i(), x, n, v, nv, kn, kd_pi, m); }
        VKR_BAKED_UNROLL(VKR_STEP)
#undef VKR_STEP
    } else {
        for (uint i = 0u; i < light_count; ++i) {
            L += shade_light_lecture(lights[i], x, n, v, nv, kn, kd_pi, m);
        }
    }
    return L;
}

// Σ over the scene's lights of m's model's term (no ambient), from the light buffer: baking
// serves the lecture model only (32 unrolled copies of every model would make each pipeline
// compile several times slower).
vec3 shade_lights_any(vec3 x, vec3 n, vec3 v, Material m) {
    vec3 L = vec3(0.0);
    for (uint i = 0u; i < light_count; ++i) {
        L += shade_light(lights[i], x, n, v, m);
    }
    return L;
}

// Σ over the scene's lights, by m's model (no ambient): the lecture loop or the dispatching one.
vec3 shade_lights(vec3 x, vec3 n, vec3 v, Material m) {
    return shade_as_lecture(m) ? shade_lights_lecture(x, n, v, m) : shade_lights_any(x, n, v, m);
}

// Outgoing radiance at x (normal n, toward the eye v) under every light, by m's model, and
// under the environment (lib/ibl.glsl; nothing without one).
// The environment's term is added last and only where there is one, so that a scene
// without it compiles to the same arithmetic as before IBL existed.
vec3 shade(vec3 x, vec3 n, vec3 v, Material m) {
    vec3 L = shade_ambient(m) + shade_lights(x, n, v, m);
    return IBL == 0 ? L : L + ibl_radiance(n, v, m);
}

// `shade` with ambient occlusion (glTF's occlusionTexture): the indirect light, the ambient
// term and the environment's, scaled by the occlusion factor ao = 1 + strength (map - 1);
// the direct light as it is. Passes call it only in scenes with occlusion maps, so the
// others keep `shade`'s arithmetic.
vec3 shade_occluded(vec3 x, vec3 n, vec3 v, Material m, float ao) {
    vec3 L = shade_ambient(m) * ao + shade_lights(x, n, v, m);
    return IBL == 0 ? L : L + ibl_radiance(n, v, m) * ao;
}

#endif
