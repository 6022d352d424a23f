#version 460
#extension GL_GOOGLE_include_directive : require
// G-buffer pass (SPEC §6), vertex stage: the clip position, the world normal (normal
// matrix, renormalised, lib/vertex_input.glsl), the instance index and its albedo.
#include "lib/scene.glsl"
#include "lib/vertex_input.glsl"

// Per instance, beyond the shared inputs: the albedo (a flat varying: fetching it per
// fragment from the instance buffer cost ~6 ms a 1080p frame).
layout(location = 10) in vec4 in_albedo;  // Instance.material.albedo

#define VKR_IO out
#include "gbuffer_io.glsl"

void main() {
    io_normal = world_normal();
    io_instance = gl_InstanceIndex;
    io_albedo = in_albedo.rgb;
    gl_Position = view.view_proj * world_position();
}
