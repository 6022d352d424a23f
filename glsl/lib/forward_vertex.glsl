// The forward pass's vertex work, shared by its vertex stages (forward.vert and the cube
// map's): world position and normal (normal matrix, renormalised), written to the
// varyings of forward_io.glsl with, in Gouraud mode, the lighting of the vertex (SPEC §4).
// Each stage projects the returned world position with its own view.
#ifndef VKR_FORWARD_VERTEX_GLSL
#define VKR_FORWARD_VERTEX_GLSL

#include "shading.glsl"
#include "spec_ids.glsl"
#include "vertex_input.glsl"

layout(constant_id = SPEC_SHADING) const int SHADING = SHADING_PHONG;

#define VKR_IO out
#define VKR_SUFFIX
#include "../forward_io.glsl"

vec4 forward_vertex() {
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
    return world;
}

#endif
