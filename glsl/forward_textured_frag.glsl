// Forward pass for scenes with texture maps, fragment stage: the instance's material with
// its maps applied and its albedo × the vertex colour, the mapped normal, every light (as forward.frag's Phong path), plus
// emission; with occlusion maps in the scene the indirect light scaled by the occlusion
// factor (lib/shading.glsl's shade_occluded), with an alpha cutoff the alpha test.
// Writes the display colour (location 0) and the linear radiance (location 1); with VKR_AOV
// also the AOV targets (lib/aov_outputs.glsl).
// TRANSPARENT = 1: the pipeline of transparent draws, whose linear radiance carries the
// opacity (the instance's, × the albedo map's alpha) as alpha and is blended "over" into the
// linear target (forward_encode.frag encodes the display colour once, at the end).
#include "lib/display.glsl"
#include "lib/material_maps.glsl"
#include "lib/shading.glsl"
#include "lib/spec_ids.glsl"
#include "lib/aov_outputs.glsl"

layout(constant_id = SPEC_TRANSPARENT) const int TRANSPARENT = 0;

#define VKR_IO in
#include "forward_textured_io.glsl"

layout(location = 0) out vec4 out_color;
layout(location = 1) out vec4 out_linear;

void main() {
    vec3 x = io_world;
    Material m = apply_material_maps(instance_material(io_instance), io_uv);
    m.albedo.rgb *= io_color.rgb;
#ifdef VKR_NORMAL_MAPS
    vec3 n = mapped_normal(io_normal, io_tangent, io_uv);
#else
    vec3 n = normalize(io_normal);
#endif
    vec3 v = normalize(view.eye.xyz - x);
    vec3 L = (scene_has_occlusion() ? shade_occluded(x, n, v, m, material_occlusion(io_uv))
                                    : shade(x, n, v, m))
        + material_emission(io_uv);
    float alpha = 1.0;
    if (TRANSPARENT == 1) {
        alpha = instances[io_instance].material.albedo.a * io_color.a;
        if (has_map(MAP_ALBEDO)) {
            alpha *= texture(albedo_map, io_uv).a;
        }
    }
    if (alpha_cut(io_uv)) {
        discard;
    }
    L = fog_apply(L, x);
    out_linear = vec4(L, alpha);
    out_color = display_color(L);
    write_aovs(n, io_instance);
}
