// A material's texture maps (SPEC §5), as glTF defines them: albedo (sRGB colour, decoded by
// the sampler, multiplies k_d), tangent-space normal (2 c - 1, OpenGL's +Y = +v), roughness
// (G) and metallic (B) factors, emissive colour (added to the radiance).
//
// lavapipe has no descriptor indexing (not even shaderSampledImageArrayDynamicIndexing), so
// each group of draws with one set of maps binds its own descriptor set (set 1, written per
// material, passes/material_maps.py); push constants say which maps the draw has (an absent
// map's binding holds a 1x1 placeholder and is not read). MATERIAL_MAPS (a specialisation
// constant, bit i = slot i) compiles out the maps no material of the scene uses; scenes
// without any map use the untextured stages, which do not include this file.
#ifndef VKR_MATERIAL_MAPS_GLSL
#define VKR_MATERIAL_MAPS_GLSL

#include "material.glsl"
#include "spec_ids.glsl"

#define MAP_ALBEDO 0
#define MAP_NORMAL 1
#define MAP_ROUGHNESS_METALLIC 2
#define MAP_EMISSIVE 3

layout(constant_id = SPEC_MATERIAL_MAPS) const uint MATERIAL_MAPS = 0xFu;

layout(set = 1, binding = 0) uniform sampler2D albedo_map;
layout(set = 1, binding = 1) uniform sampler2D normal_map;
layout(set = 1, binding = 2) uniform sampler2D roughness_metallic_map;
layout(set = 1, binding = 3) uniform sampler2D emissive_map;

layout(push_constant) uniform DrawMaps {
    uint maps;  // bit MAP_x: this draw's material has map x
} draw_maps;

// Whether this draw reads map `slot` (a constant where no material of the scene has it).
bool has_map(int slot) {
    return (MATERIAL_MAPS & (1u << uint(slot))) != 0u && (draw_maps.maps & (1u << uint(slot))) != 0u;
}

// Mesh texture coordinates (OpenGL: v up) → Vulkan's (v = 0 the first row of the image):
// the one place the convention is converted, so image files show upright.
vec2 texture_uv(vec2 mesh_uv) {
    return vec2(mesh_uv.x, 1.0 - mesh_uv.y);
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
