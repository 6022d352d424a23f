// Screen-space ambient occlusion from the G-buffer (docs/ambient_occlusion.md), shared by
// ao_position.comp, ao_ssao.comp, ao_gtao.comp, the blur (lib/ao_blur.glsl) and
// ao_upsample.comp: a pixel's surface back from the G-buffer's
// depth (lib/deferred.glsl) and octahedral normal (lib/normals.glsl), in world and view
// space; where a world point lands on the screen; the 4×4 interleaved pattern that rotates
// each pixel's samples (the blur's 4×4 window holds every rotation once); the parameters.
// AO here is visibility: 1 = nothing within the radius above the surface, 0 = all occluded.
#ifndef VKR_AO_GLSL
#define VKR_AO_GLSL

#include "ao_upsample.glsl"
#include "deferred.glsl"
#include "normals.glsl"

// The range of `samples` the passes take (vkrender.ao.AO checks it): depth taps a pixel.
#define AO_MIN_SAMPLES 4
#define AO_MAX_SAMPLES 64
// GTAO: slices a pixel (each marched on both sides: samples / (2 · slices) taps a side).
// One: the pass's cost is each slice's trigonometry more than its taps, and the blur's
// 4×4 window still averages 16 slice directions (docs/ambient_occlusion.md).
#define AO_GTAO_SLICES 1
// The resolution divisors the passes take (vkrender.ao.AO checks it): the method and the
// blur run at 1/downsample of the frame's width and height, the upsample at the frame's.
#define AO_MAX_DOWNSAMPLE 4
#define AO_PI 3.14159265358979

layout(set = 0, binding = 5) uniform sampler2D g_normal;
// The method's pass writes, for the blur, each low-resolution pixel's world position (xyz)
// and raw visibility (w; −1 on the sky), so a blur tap is one fetch; the blur writes the
// same with the blurred visibility, and the upsample the frame's visibility (R32F).
#ifdef VKR_AO_R32F_OUT
layout(set = 0, binding = 23, r32f) uniform writeonly image2D ao_out;
#else
layout(set = 0, binding = 23, rgba32f) uniform writeonly image2D ao_out;
#endif

layout(push_constant) uniform AoParams {
    float radius;     // world units: geometry farther than this does not occlude
    int samples;      // depth taps a pixel (AO_MIN_SAMPLES..AO_MAX_SAMPLES)
    float intensity;  // the blur raises the visibility to this power
    int downsample;   // the method and the blur run at 1/downsample of the frame's size
} ao_params;

// The methods' depth taps read the surface at their resolution (ao_position.comp writes
// it: each AO pixel's world position at its ao_full_pixel, w 1, or w −1 for the sky): 1/f²
// of the frame's depth stays in the CPU's caches, where taps spread over the frame's missed
// them, and a tap is one fetch with no reconstruction (taps were most of the methods' cost).
layout(set = 0, binding = 25) uniform sampler2D ao_position;

// The size of the low-resolution images the method and the blur write.
ivec2 ao_low_size() {
    int f = ao_params.downsample;
    return (ivec2(view.size.xy) + f - 1) / f;
}

// The frame's pixel that low-resolution pixel p stands for: the one at (f/2, f/2) of its
// f × f block (p itself at full resolution), inside the frame at its borders.
ivec2 ao_full_pixel(ivec2 p) {
    int f = ao_params.downsample;
    return min(p * f + f / 2, ivec2(view.size.xy) - 1);
}

// Whether low-resolution pixel p lies inside the low-resolution images.
bool ao_inside_low(ivec2 p) {
    return all(greaterThanEqual(p, ivec2(0))) && all(lessThan(p, ao_low_size()));
}

// Whether p lies inside the image.
bool ao_inside(ivec2 p) {
    return all(greaterThanEqual(p, ivec2(0))) && all(lessThan(uvec2(p), view.size.xy));
}

vec3 ao_to_view(vec3 world) {
    return (view.world_to_view * vec4(world, 1.0)).xyz;
}

// The unit world-space normal of pixel p.
vec3 ao_normal(ivec2 p) {
    return oct_decode(texelFetch(g_normal, p, 0).xy);
}

// The surface at the AO pixel of frame pixel q (its ao_full_pixel's) in world space, or
// false for the sky.
bool ao_surface_at(ivec2 q, out vec3 position) {
    vec4 s = texelFetch(ao_position, q >> findLSB(ao_params.downsample), 0);
    position = s.xyz;
    return s.w > 0.0;
}

// The continuous pixel coordinates of a world point (pixel p's centre is p + 0.5), and its
// clip w (≤ 0: behind the eye).
vec2 ao_pixel(vec3 world, out float w) {
    vec4 clip = view.view_proj * vec4(world, 1.0);
    w = clip.w;
    return (clip.xy / clip.w * 0.5 + 0.5) * vec2(view.size.xy);
}

// How many pixels the radius spans at world point x (along the camera's up axis).
float ao_radius_pixels(vec3 x) {
    mat4 m = view.world_to_view;
    vec3 up = vec3(m[0][1], m[1][1], m[2][1]);
    float w0, w1;
    vec2 a = ao_pixel(x, w0);
    vec2 b = ao_pixel(x + up * ao_params.radius, w1);
    return length(b - a);
}

// Pixel p's place in the 4×4 interleaved pattern, 0..15, spread as a Bayer matrix so that
// neighbours get distant rotations.
int ao_pattern(ivec2 p) {
    const int bayer[16] = int[16](0, 8, 2, 10, 12, 4, 14, 6, 3, 11, 1, 9, 15, 7, 13, 5);
    return bayer[(p.x & 3) + 4 * (p.y & 3)];
}

#endif
