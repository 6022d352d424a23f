#version 460
#extension GL_GOOGLE_include_directive : require
// Forward pass, vertex stage: world position and normal (normal matrix, renormalised);
// in Gouraud mode also the lighting of the vertex (SPEC §4).
#include "lib/shading.glsl"
#include "lib/spec_ids.glsl"
#include "lib/vertex_input.glsl"

layout(constant_id = SPEC_SHADING) const int SHADING = SHADING_PHONG;


#define VKR_IO out
#define VKR_SUFFIX
#include "forward_io.glsl"

void main() {
    vec4 world = world_position();
    vec3 n = world_normal();
    io_world = world.xyz;
    io_normal = n;
    io_instance = gl_InstanceIndex;
    io_flat = vec3(0.0);
    io_gouraud = SHADING == SHADING_GOURAUD
        ? shade(world.xyz, n, normalize(view.eye.xyz - world.xyz),
                instance_material(gl_InstanceIndex))
        : vec3(0.0);
    gl_Position = view.view_proj * world;
}
