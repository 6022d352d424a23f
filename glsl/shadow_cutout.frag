#version 460
#extension GL_GOOGLE_include_directive : require
// Shadow cubes of scenes with alpha-cutoff materials, fragment stage: shadow.frag's distance,
// and the alpha test of lib/material_maps.glsl, so a cut-out texel casts no shadow (the
// draw's maps are bound as in the scene's own passes).
#include "lib/material_maps.glsl"

layout(location = 0) in vec3 io_to_light;
layout(location = 1) in vec2 io_uv;
layout(location = 0) out float out_distance;

void main() {
    out_distance = length(io_to_light);
    if (alpha_cut(io_uv)) {
        discard;
    }
}
