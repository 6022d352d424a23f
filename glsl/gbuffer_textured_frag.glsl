// G-buffer pass for scenes with texture maps: the G-buffer takes the sampled albedo
// (k_d × albedo map × vertex colour) and the mapped normal; the layout is gbuffer.frag's. With
// VKR_MATERIAL_TARGETS (scenes with roughness-metallic, emissive or occlusion maps) it also
// writes the material targets that lib/gbuffer_read.glsl reads: the instance's roughness
// and metallic × the map's G and B, the emissive map's radiance and the occlusion factor
// 1 + s (ao - 1) (locations whose target the scene does not use have no attachment: those
// writes are discarded). With an alpha cutoff the alpha test drops cut-out fragments.
#include "lib/material_maps.glsl"
#include "lib/normals.glsl"
#ifdef VKR_MATERIAL_TARGETS
#include "lib/scene.glsl"
#endif

#define VKR_IO in
#include "gbuffer_textured_io.glsl"

layout(location = 0) out vec4 out_albedo;
layout(location = 1) out vec2 out_normal;
layout(location = 2) out uint out_instance;
#ifdef VKR_MATERIAL_TARGETS
layout(location = 3) out vec2 out_roughness_metallic;
layout(location = 4) out vec4 out_emissive;
layout(location = 5) out float out_occlusion;
#endif

void main() {
    vec3 albedo = io_albedo * io_color;
    if (has_map(MAP_ALBEDO)) {
        albedo *= texture(albedo_map, io_uv).rgb;
    }
    out_albedo = vec4(albedo, 1.0);
#ifdef VKR_NORMAL_MAPS
    out_normal = oct_encode(mapped_normal(io_normal, io_tangent, io_uv));
#else
    out_normal = oct_encode(io_normal);
#endif
    out_instance = io_instance;
#ifdef VKR_MATERIAL_TARGETS
    if ((MATERIAL_MAPS & (1u << MAP_ROUGHNESS_METALLIC)) != 0u) {
        vec2 rm = instances[io_instance].material.params.xy;
        if (has_map(MAP_ROUGHNESS_METALLIC)) {
            rm *= texture(roughness_metallic_map, io_uv).gb;
        }
        out_roughness_metallic = rm;
    }
    out_emissive = vec4(material_emission(io_uv), 1.0);
    if (scene_has_occlusion()) {
        out_occlusion = material_occlusion(io_uv);
    }
#endif
    if (alpha_cut(io_uv)) {
        discard;
    }
}
