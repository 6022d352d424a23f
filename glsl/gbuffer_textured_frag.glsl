// G-buffer pass for scenes with texture maps: the G-buffer takes the sampled albedo
// (k_d × albedo map) and the mapped normal; the layout is gbuffer.frag's. Roughness /
// metallic and emissive maps need G-buffer channels it does not have: deferred rejects them.
#include "lib/material_maps.glsl"
#include "lib/normals.glsl"

#define VKR_IO in
#include "gbuffer_textured_io.glsl"

layout(location = 0) out vec4 out_albedo;
layout(location = 1) out vec2 out_normal;
layout(location = 2) out uint out_instance;

void main() {
    vec3 albedo = io_albedo;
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
}
