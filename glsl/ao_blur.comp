#version 460
#extension GL_GOOGLE_include_directive : require
// The depth-aware (bilateral) blur of the raw AO, at the method's (low) resolution: the
// mean over the 4×4 window that holds each rotation of the interleaved pattern once
// (offsets −2..1, moved inside the image at its borders so the window still holds all
// sixteen), each neighbour weighted by how close it lies to the pixel's tangent plane
// (relative to the radius), so occlusion does not bleed across depth edges or creases. The
// raw pass stored each pixel's position beside its AO: a tap is one fetch; the blur writes
// the same layout, the visibility raised to the intensity, for the upsample
// (lib/ao_upsample.glsl). The sky stays −1.
#include "lib/ao.glsl"

layout(local_size_x = 8, local_size_y = 8) in;
layout(set = 0, binding = 24) uniform sampler2D ao_raw;  // xyz world position, w raw AO

void main() {
    ivec2 p = ivec2(gl_GlobalInvocationID.xy);
    if (!ao_inside_low(p)) {
        return;
    }
    vec4 centre = texelFetch(ao_raw, p, 0);
    if (centre.w < 0.0) {  // the sky
        imageStore(ao_out, p, centre);
        return;
    }
    vec3 n = ao_normal(ao_full_pixel(p));
    float scale = ao_plane_scale(ao_params.radius);
    float sum = 0.0;
    float weights = 0.0;
    ivec2 first = clamp(p - 2, ivec2(0), max(ao_low_size() - 4, ivec2(0)));
    for (int dy = 0; dy < 4; ++dy) {
        for (int dx = 0; dx < 4; ++dx) {
            vec4 tap = texelFetch(ao_raw, first + ivec2(dx, dy), 0);
            // Sky taps (w = −1) weigh 0: no branch, so SIMD lanes stay together.
            float weight = step(0.0, tap.w) * ao_plane_weight(tap.xyz, centre.xyz, n, scale);
            sum += weight * tap.w;
            weights += weight;
        }
    }
    float ao = weights > 0.0 ? sum / weights : centre.w;
    imageStore(ao_out, p, vec4(centre.xyz, pow(clamp(ao, 0.0, 1.0), ao_params.intensity)));
}
