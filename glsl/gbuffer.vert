#version 460
#extension GL_GOOGLE_include_directive : require
// G-buffer pass (SPEC §6), vertex stage: the clip position, the world normal (normal
// matrix, renormalised, as forward.vert), the instance index and its albedo.
#include "lib/scene.glsl"

layout(location = 0) in vec3 in_position;
layout(location = 1) in vec3 in_normal;
layout(location = 2) in vec2 in_uv;  // part of the shared vertex layout; unused here
// Per instance (vertex binding 1 over the instance buffer): Instance.model, the first
// three columns of Instance.normal_matrix and the albedo (a flat varying: fetching it per
// fragment from the instance buffer cost ~6 ms a 1080p frame).
layout(location = 3) in mat4 in_model;
layout(location = 7) in vec4 in_normal_matrix[3];
layout(location = 10) in vec4 in_albedo;  // Instance.material.albedo

#define VKR_IO out
#include "gbuffer_io.glsl"

void main() {
    mat3 nm = mat3(in_normal_matrix[0].xyz, in_normal_matrix[1].xyz, in_normal_matrix[2].xyz);
    io_normal = normalize(nm * in_normal);
    io_instance = gl_InstanceIndex;
    io_albedo = in_albedo.rgb;
    gl_Position = frame.view_proj * (in_model * vec4(in_position, 1.0));
}
