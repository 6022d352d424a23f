// G-buffer pass for scenes with texture maps, vertex stage: gbuffer.vert's outputs plus the
// texture coordinate (Vulkan's convention), the world tangent and the vertex colour.
#include "lib/material_maps.glsl"
#include "lib/scene.glsl"
#include "lib/vertex_color.glsl"
#include "lib/vertex_input.glsl"
#ifdef VKR_NORMAL_MAPS
#include "lib/vertex_tangent.glsl"
#endif

layout(location = 10) in vec4 in_albedo;  // Instance.material.albedo

#define VKR_IO out
#include "gbuffer_textured_io.glsl"

void main() {
    io_normal = world_normal();
    io_instance = gl_InstanceIndex;
    io_albedo = in_albedo.rgb;
    io_uv = texture_uv(in_uv);
    io_color = vertex_color().rgb;
#ifdef VKR_NORMAL_MAPS
    io_tangent = world_tangent(in_model);
#endif
    gl_Position = view.view_proj * world_position();
}
