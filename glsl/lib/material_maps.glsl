// A material's texture maps (SPEC §5), as glTF defines them: albedo (sRGB colour, decoded by
// the sampler, multiplies k_d; its alpha is tested against the alpha cutoff), tangent-space
// normal (2 c - 1, OpenGL's +Y = +v), roughness (G) and metallic (B) factors, emissive
// colour (added to the radiance), ambient occlusion (R, scales the indirect light).
//
// lavapipe has no descriptor indexing (not even shaderSampledImageArrayDynamicIndexing), so
// each group of draws with one set of maps binds its own descriptor set (set 1, written per
// material, passes/material_maps.py); push constants say which maps the draw has (an absent
// map's binding holds a 1x1 placeholder and is not read) and carry the group's alpha cutoff
// and occlusion strength. MATERIAL_MAPS (a specialisation constant, bit i = slot i) compiles
// out the maps no material of the scene uses, ALPHA_MASK the alpha test where no material
// has a cutoff; scenes without any map use the untextured stages, which do not include this
// file.
#ifndef VKR_MATERIAL_MAPS_GLSL
#define VKR_MATERIAL_MAPS_GLSL

#include "material.glsl"
#include "spec_ids.glsl"
#include "texture_uv.glsl"

#define MAP_ALBEDO 0
#define MAP_NORMAL 1
#define MAP_ROUGHNESS_METALLIC 2
#define MAP_EMISSIVE 3
#define MAP_OCCLUSION 4

layout(constant_id = SPEC_MATERIAL_MAPS) const uint MATERIAL_MAPS = 0x1Fu;
// 1: some material of the scene has an alpha cutoff and an albedo map (the alpha test runs).
layout(constant_id = SPEC_ALPHA_MASK) const int ALPHA_MASK = 0;

layout(set = 1, binding = 0) uniform sampler2D albedo_map;
layout(set = 1, binding = 1) uniform sampler2D normal_map;
layout(set = 1, binding = 2) uniform sampler2D roughness_metallic_map;
layout(set = 1, binding = 3) uniform sampler2D emissive_map;
layout(set = 1, binding = 4) uniform sampler2D occlusion_map;

layout(push_constant) uniform DrawMaps {
    uint maps;                 // bit MAP_x: this draw's material has map x
    float alpha_cutoff;        // its fragments of albedo-map alpha below it are discarded
    float occlusion_strength;  // s of the occlusion factor 1 + s (ao - 1)
} draw_maps;

// Whether this draw reads map `slot` (a constant where no material of the scene has it).
bool has_map(int slot) {
    return (MATERIAL_MAPS & (1u << uint(slot))) != 0u && (draw_maps.maps & (1u << uint(slot))) != 0u;
}

// The material with its maps applied at texture coordinate uv (Vulkan's convention).
Material apply_material_maps(Material m, vec2 uv) {
    if (has_map(MAP_ALBEDO)) {
        m.albedo.rgb *= texture(albedo_map, uv).rgb;
    }
    if (has_map(MAP_ROUGHNESS_METALLIC)) {
        vec4 rm = texture(roughness_metallic_map, uv);
        m.params.x *= rm.g;
        m.params.y *= rm.b;
    }
    return m;
}

// The emissive radiance at uv (zero without an emissive map).
vec3 material_emission(vec2 uv) {
    return has_map(MAP_EMISSIVE) ? texture(emissive_map, uv).rgb : vec3(0.0);
}

// Alpha test (glTF's alphaMode MASK): whether the fragment at uv is cut out, its albedo
// map's alpha below the draw's cutoff (never without an albedo map, nor with cutoff 0).
// Callers discard after their last implicit-derivative sample, so that no quad neighbour
// of a sample has ended.
bool alpha_cut(vec2 uv) {
    return ALPHA_MASK != 0 && has_map(MAP_ALBEDO)
        && texture(albedo_map, uv).a < draw_maps.alpha_cutoff;
}

// Whether some material of the scene has an occlusion map (a constant).
bool scene_has_occlusion() {
    return (MATERIAL_MAPS & (1u << uint(MAP_OCCLUSION))) != 0u;
}

// The occlusion factor of the indirect light at uv: 1 + s (ao - 1), ao the map's R
// (linear), s the material's strength; 1 without an occlusion map.
float material_occlusion(vec2 uv) {
    return has_map(MAP_OCCLUSION)
        ? 1.0 + draw_maps.occlusion_strength * (texture(occlusion_map, uv).r - 1.0)
        : 1.0;
}

// Tangent-space normal mapping: n_t = 2 c - 1 from the map, in the frame (T, B, N) of the
// interpolated normal N and tangent t (xyz; w = handedness, B = w N x T), T re-orthogonalised
// against N (Gram-Schmidt). Without a normal map: normalize(N).
vec3 mapped_normal(vec3 n, vec4 t, vec2 uv) {
    vec3 N = normalize(n);
    if (!has_map(MAP_NORMAL)) {
        return N;
    }
    vec3 T = normalize(t.xyz - N * dot(N, t.xyz));
    vec3 B = t.w * cross(N, T);
    vec3 c = texture(normal_map, uv).xyz * 2.0 - 1.0;
    return normalize(c.x * T + c.y * B + c.z * N);
}

#endif
