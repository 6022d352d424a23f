// Forward pass for scenes with texture maps, vertex stage (Phong shading): world position,
// normal and tangent, the texture coordinate in Vulkan's convention and the vertex colour. Scenes without
// maps use forward.vert.
#include "lib/material_maps.glsl"
#include "lib/scene.glsl"
#include "lib/vertex_color.glsl"
#include "lib/vertex_input.glsl"
#ifdef VKR_NORMAL_MAPS
#include "lib/vertex_tangent.glsl"
#endif

#define VKR_IO out
#include "forward_textured_io.glsl"

void main() {
    vec4 world = world_position();
    io_world = world.xyz;
    io_normal = world_normal();
    io_uv = texture_uv(in_uv);
    io_instance = gl_InstanceIndex;
    io_color = vertex_color();
#ifdef VKR_NORMAL_MAPS
    io_tangent = world_tangent(in_model);
#endif
    gl_Position = view.view_proj * world;
}
