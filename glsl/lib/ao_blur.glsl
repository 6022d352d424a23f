// The depth-aware (bilateral) blur of the raw AO, at the method's (low) resolution, in two
// passes (ao_blur_x.comp, then ao_blur_y.comp: AO_BLUR_AXIS 0, then 1, defined before this
// is included): the mean over the 4×4 window that holds each rotation of the interleaved
// pattern once, as the mean along y of four means along x (offsets −2..1, moved inside the
// image at its borders so the window still holds all sixteen); each neighbour weighted by how close it lies to the pixel's
// tangent plane (relative to the radius), so occlusion does not bleed across depth edges
// or creases. Eight taps a pixel instead of sixteen. Each pass reads and writes position
// (xyz) and visibility (w; −1 on the sky) so that a tap is one fetch; the second raises
// the visibility to the intensity, for the upsample (lib/ao_upsample.glsl).
#ifndef VKR_AO_BLUR_GLSL
#define VKR_AO_BLUR_GLSL

#include "ao.glsl"

layout(local_size_x = 8, local_size_y = 8) in;
// xyz world position, w AO; a storage image (lib/ao.glsl: imageLoad, not texelFetch)
layout(set = 0, binding = 24, rgba32f) uniform readonly image2D ao_raw;

// The blurred visibility of low-resolution pixel p, whose raw texel (a surface's) is centre.
float blurred(ivec2 p, vec4 centre) {
    vec3 n = ao_normal(ao_full_pixel(p));
    float scale = ao_plane_scale(ao_params.radius);
    // A preprocessor constant, not a specialisation one: lavapipe (Mesa 22.3) mis-evaluated
    // a vector selected by a specialisation constant here, and the taps left the row.
#if AO_BLUR_AXIS == 0
    const ivec2 step_ = ivec2(1, 0);
    ivec2 first = ivec2(clamp(p.x - 2, 0, max(ao_low_size().x - 4, 0)), p.y);
#else
    const ivec2 step_ = ivec2(0, 1);
    ivec2 first = ivec2(p.x, clamp(p.y - 2, 0, max(ao_low_size().y - 4, 0)));
#endif
    float sum = 0.0;
    float weights = 0.0;
    for (int i = 0; i < 4; ++i) {
        ivec2 q = first + i * step_;
        vec4 tap = imageLoad(ao_raw, q);
        if (AO_BLUR_AXIS == 1 && tap.w < 0.0) {
            // A sky tap: the one four rows further toward the centre's side holds the
            // same rotations of the pattern, so the window still holds all of them (along
            // y only: along x it cost more than it moved the accuracy figures).
            ivec2 r = q + (i < 2 ? 4 : -4) * step_;
            if (all(lessThan(uvec2(r), uvec2(ao_low_size())))) {
                tap = imageLoad(ao_raw, r);
            }
        }
        // Sky taps (w = −1) weigh 0: no branch, so SIMD lanes stay together.
        float weight = step(0.0, tap.w) * ao_plane_weight(tap.xyz, centre.xyz, n, scale);
        sum += weight * tap.w;
        weights += weight;
    }
    float ao = weights > 0.0 ? sum / weights : centre.w;
    // Clamped only once the window holds every rotation: the row's mean
    // of the pixels' few slices may exceed 1 where the window's is 1 (clamping it there
    // biased open surfaces dark).
    if (AO_BLUR_AXIS == 1) {
        ao = clamp(ao, 0.0, 1.0);
        if (ao_params.intensity != 1.0) {  // the same for every pixel: skipped at 1
            ao = pow(ao, ao_params.intensity);
        }
    }
    return ao;
}

void main() {
    ivec2 p = ivec2(gl_GlobalInvocationID.xy);
    if (!ao_inside_low(p)) {
        return;
    }
    vec4 centre = imageLoad(ao_raw, p);
    if (centre.w >= 0.0) {  // a surface (lib/ao.glsl: surfaces in an if); the sky keeps −1
        centre.w = blurred(p, centre);
    }
    imageStore(ao_out, p, centre);
}

#endif
