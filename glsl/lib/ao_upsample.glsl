// The depth-aware (joint bilateral) upsample of screen-space AO (docs/ambient_occlusion.md),
// shared by ao_upsample.comp (the frame's `ao` image) and the deferred lighting
// (lib/gbuffer_read.glsl), which upsamples as it shades so that no pass writes the
// frame-sized image unless it is read back. `g_ao` holds, at 1/f of the frame's width and
// height, each pixel's world position (xyz) and blurred visibility (w; −1 on the sky);
// its pixel q stands for the frame's pixel q·f + f/2 (lib/ao.glsl's ao_full_pixel).
#ifndef VKR_AO_UPSAMPLE_GLSL
#define VKR_AO_UPSAMPLE_GLSL

#include "ao_plane.glsl"

// The blurred low-resolution AO. A storage image, read with imageLoad: on lavapipe a load
// costs about half a texelFetch through a sampler, and the upsample's four a pixel were
// most of the AO's cost to the lighting (measured: +4.9 ms a 1080p frame with texelFetch,
// +2.4 ms with imageLoad).
layout(set = 0, binding = 18, rgba32f) uniform readonly image2D g_ao;

// The visibility at frame pixel p (surface point x, normal n): the four low-resolution
// pixels around it, each weighted bilinearly by where it lies and by ao_plane_weight, so
// that occlusion does not bleed across depth edges; where none of the four lies on the
// pixel's surface (a thin object between them) the one nearest the plane; 1 where all four
// are sky. At f = 1 the four collapse to pixel p itself.
float ao_upsampled(ivec2 p, vec3 x, vec3 n, int f, float radius) {
    vec2 t = vec2(p - f / 2) / float(f);
    ivec2 q0 = ivec2(floor(t));
    vec2 b = t - vec2(q0);
    ivec2 q1 = min(q0 + 1, imageSize(g_ao) - 1);
    q0 = max(q0, ivec2(0));
    vec4 t0 = imageLoad(g_ao, q0);
    vec4 t1 = imageLoad(g_ao, ivec2(q1.x, q0.y));
    vec4 t2 = imageLoad(g_ao, ivec2(q0.x, q1.y));
    vec4 t3 = imageLoad(g_ao, q1);
    vec4 ao = vec4(t0.w, t1.w, t2.w, t3.w);
    float scale = ao_plane_scale(radius);
    vec4 plane = step(0.0, ao) * vec4(
        ao_plane_weight(t0.xyz, x, n, scale),
        ao_plane_weight(t1.xyz, x, n, scale),
        ao_plane_weight(t2.xyz, x, n, scale),
        ao_plane_weight(t3.xyz, x, n, scale));
    vec4 w = plane * vec4((1.0 - b.x) * (1.0 - b.y), b.x * (1.0 - b.y), (1.0 - b.x) * b.y, b.x * b.y);
    float weights = w.x + w.y + w.z + w.w;
    float visibility = weights > 1e-3 ? dot(w, ao) / weights : 1.0;
    if (weights <= 1e-3) {  // an if, not a return: skipped where no pixel of the group needs it
        float m = max(max(plane.x, plane.y), max(plane.z, plane.w));
        if (m > 0.0) {
            visibility = m == plane.x ? ao.x : m == plane.y ? ao.y : m == plane.z ? ao.z : ao.w;
        }
    }
    return visibility;
}

#endif
