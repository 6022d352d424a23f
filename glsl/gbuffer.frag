#version 460
#extension GL_GOOGLE_include_directive : require
// G-buffer pass (SPEC §6): writes the surface, not the lighting. Vertex stage: gbuffer.vert.
//   location 0 albedo    RGBA8_UNORM  linear k_d (the lecture's RGBA8 colour buffer)
//   location 1 normal    RG16_SNORM   world normal, octahedral
//   location 2 instance  R16_UINT     instance index: the lighting pass reads the exact
//                                     material (F0, shininess, model) from the instance buffer
// Depth (D32F) gives the position back through the inverse view-projection.
#include "lib/normals.glsl"

#define VKR_IO in
#include "gbuffer_io.glsl"

layout(location = 0) out vec4 out_albedo;
layout(location = 1) out vec2 out_normal;
layout(location = 2) out uint out_instance;

void main() {
    out_albedo = vec4(io_albedo, 1.0);
    out_normal = oct_encode(io_normal);  // oct_encode needs no unit vector
    out_instance = io_instance;
}
