// Shadow cubes (lib/shadows.glsl), vertex stage: the scene drawn once per face of each
// shadow-casting light inside one render pass, the face's matrix and layer pushed before
// each round of draws; gl_Layer from the vertex shader (as the cube map's "vertex" method).
// VKR_CUTOUT (scenes with alpha-cutoff materials, shadow_cutout.vert): the texture
// coordinate too, for the fragment stage's alpha test; the face then lies after the draw's
// map constants (lib/material_maps.glsl's DrawMaps, which the fragment stage reads), at the
// offset the pass reads from this stage's SPIR-V.
#include "lib/vertex_input.glsl"
#ifdef VKR_CUTOUT
#include "lib/texture_uv.glsl"
#define VKR_FACE_OFFSET layout(offset = 16)
#else
#define VKR_FACE_OFFSET
#endif

layout(push_constant) uniform ShadowFace {
    VKR_FACE_OFFSET mat4 view_proj;  // world → clip of the face
    vec4 light;                      // xyz light position, w = layer (6 × shadow slot + face)
} pc;

layout(location = 0) out vec3 io_to_light;
#ifdef VKR_CUTOUT
layout(location = 1) out vec2 io_uv;
#endif

void main() {
    vec4 world = world_position();
    io_to_light = world.xyz - pc.light.xyz;
#ifdef VKR_CUTOUT
    io_uv = texture_uv(in_uv);
#endif
    gl_Position = pc.view_proj * world;
    gl_Layer = int(pc.light.w);
}
