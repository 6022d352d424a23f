#version 460
#extension GL_GOOGLE_include_directive : require
// Forward pass, vertex stage: world position and normal (normal matrix, renormalised);
// in Gouraud mode also the lighting of the vertex (SPEC §4).
#include "lib/shading.glsl"
#include "lib/spec_ids.glsl"

layout(constant_id = SPEC_SHADING) const int SHADING = SHADING_PHONG;

layout(location = 0) in vec3 in_position;
layout(location = 1) in vec3 in_normal;
layout(location = 2) in vec2 in_uv;
// Per instance (vertex binding 1 over the instance buffer): Instance.model and the first
// three columns of Instance.normal_matrix.
layout(location = 3) in mat4 in_model;
layout(location = 7) in vec4 in_normal_matrix[3];

#define VKR_IO out
#define VKR_SUFFIX
#include "forward_io.glsl"

void main() {
    vec4 world = in_model * vec4(in_position, 1.0);
    mat3 nm = mat3(in_normal_matrix[0].xyz, in_normal_matrix[1].xyz, in_normal_matrix[2].xyz);
    vec3 n = normalize(nm * in_normal);
    io_world = world.xyz;
    io_normal = n;
    io_instance = gl_InstanceIndex;
    io_flat = vec3(0.0);
    io_gouraud = SHADING == SHADING_GOURAUD
        ? shade(world.xyz, n, normalize(frame.eye.xyz - world.xyz),
                instance_material(gl_InstanceIndex))
        : vec3(0.0);
    gl_Position = frame.view_proj * world;
}
