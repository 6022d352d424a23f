// The depth-aware (joint bilateral) upsample of screen-space AO (docs/ambient_occlusion.md),
// shared by ao_upsample.comp (the frame's `ao` image) and the deferred lighting
// (lib/gbuffer_read.glsl), which upsamples as it shades so that no pass writes the
// frame-sized image unless it is read back. `low` holds, at 1/f of the frame's width and
// height, each pixel's world position (xyz) and blurred visibility (w; −1 on the sky);
// its pixel q stands for the frame's pixel q·f + f/2 (lib/ao.glsl's ao_full_pixel).
#ifndef VKR_AO_UPSAMPLE_GLSL
#define VKR_AO_UPSAMPLE_GLSL

// The weight of a neighbour at world position y for a pixel at x with unit normal n: how
// close it lies to the pixel's tangent plane, relative to 5 % of the AO radius (scale:
// ao_plane_scale, 1 / (0.05 radius)).
float ao_plane_scale(float radius) {
    return 1.0 / (0.05 * radius);
}

float ao_plane_weight(vec3 y, vec3 x, vec3 n, float scale) {
    float plane = dot(y - x, n) * scale;
    return 1.0 / (1.0 + plane * plane);
}

// The visibility at frame pixel p (surface point x, normal n): the four low-resolution
// pixels around it, each weighted bilinearly by where it lies and by ao_plane_weight, so
// that occlusion does not bleed across depth edges; where none of the four lies on the
// pixel's surface (a thin object between them) the one nearest the plane; 1 where all four
// are sky. At f = 1 the four collapse to pixel p itself.
float ao_upsampled(sampler2D low, ivec2 p, vec3 x, vec3 n, int f, float radius) {
    vec2 t = vec2(p - f / 2) / float(f);
    ivec2 q0 = ivec2(floor(t));
    vec2 b = t - vec2(q0);
    ivec2 q1 = min(q0 + 1, textureSize(low, 0) - 1);
    q0 = max(q0, ivec2(0));
    vec4 t0 = texelFetch(low, q0, 0);
    vec4 t1 = texelFetch(low, ivec2(q1.x, q0.y), 0);
    vec4 t2 = texelFetch(low, ivec2(q0.x, q1.y), 0);
    vec4 t3 = texelFetch(low, q1, 0);
    vec4 ao = vec4(t0.w, t1.w, t2.w, t3.w);
    float scale = ao_plane_scale(radius);
    vec4 plane = step(0.0, ao) * vec4(
        ao_plane_weight(t0.xyz, x, n, scale),
        ao_plane_weight(t1.xyz, x, n, scale),
        ao_plane_weight(t2.xyz, x, n, scale),
        ao_plane_weight(t3.xyz, x, n, scale));
    vec4 w = plane * vec4((1.0 - b.x) * (1.0 - b.y), b.x * (1.0 - b.y), (1.0 - b.x) * b.y, b.x * b.y);
    float weights = w.x + w.y + w.z + w.w;
    if (weights > 1e-3) {
        return dot(w, ao) / weights;
    }
    float m = max(max(plane.x, plane.y), max(plane.z, plane.w));
    if (m <= 0.0) {
        return 1.0;
    }
    return m == plane.x ? ao.x : m == plane.y ? ao.y : m == plane.z ? ao.z : ao.w;
}

#endif
