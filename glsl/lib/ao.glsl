// Screen-space ambient occlusion from the G-buffer (docs/ambient_occlusion.md), shared by
// ao_position.comp, ao_ssao.comp, ao_gtao.comp, the blur (lib/ao_blur.glsl) and
// ao_upsample.comp: a pixel's surface back from the G-buffer's
// depth (lib/deferred.glsl) and octahedral normal (lib/normals.glsl), in world and view
// space; where a world point lands on the screen; the 4×4 interleaved pattern that rotates
// each pixel's samples (the blur's 4×4 window holds every rotation once); the parameters.
// AO here is visibility: 1 = nothing within the radius above the surface, 0 = all occluded.
//
// The passes do a surface's work inside `if (surface) { ... }` rather than after an early
// return for the sky: lavapipe runs a shader on 8 pixels at once and skips an if only when
// it holds none of them, but goes on through the code after a return while any of them
// remain (measured: 36 % of spheres-1080p is sky, and the GTAO pass took 8 % less).
#ifndef VKR_AO_GLSL
#define VKR_AO_GLSL

#include "ao_plane.glsl"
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
// A storage image, read with imageLoad (half a texelFetch's cost on lavapipe, measured);
// ao_position.comp, which writes it, defines AO_WRITES_POSITION and has no such binding.
#ifndef AO_WRITES_POSITION
layout(set = 0, binding = 25, rgba32f) uniform readonly image2D ao_position;
#endif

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

#ifndef AO_WRITES_POSITION
// The surface at the AO pixel of frame pixel q (its ao_full_pixel's) in world space, or
// false for the sky.
bool ao_surface_at(ivec2 q, out vec3 position) {
    vec4 s = imageLoad(ao_position, q >> findLSB(ao_params.downsample));
    position = s.xyz;
    return s.w > 0.0;
}
#endif

// The continuous pixel coordinates of clip-space point clip.
vec2 ao_screen(vec4 clip) {
    return (clip.xy / clip.w * 0.5 + 0.5) * vec2(view.size.xy);
}

// The continuous pixel coordinates of a world point (pixel p's centre is p + 0.5), and its
// clip w (≤ 0: behind the eye).
vec2 ao_pixel(vec3 world, out float w) {
    vec4 clip = view.view_proj * vec4(world, 1.0);
    w = clip.w;
    return ao_screen(clip);
}

// The camera's up axis in world space.
vec3 ao_up() {
    mat4 m = view.world_to_view;
    return vec3(m[0][1], m[1][1], m[2][1]);
}

// How many pixels the radius spans at the world point of clip-space position clip (along
// the camera's up axis): the clip position of a point offset by world vector o is
// clip + view_proj (o, 0).
float ao_radius_pixels(vec4 clip) {
    vec4 up = view.view_proj * vec4(ao_up() * ao_params.radius, 0.0);
    return length(ao_screen(clip + up) - ao_screen(clip));
}

// Pixel p's place in the 4×4 interleaved pattern, 0..15, spread as a Bayer matrix so that
// neighbours get distant rotations: rows 0 8 2 10 / 12 4 14 6 / 3 11 1 9 / 15 7 13 5, built
// from the 2×2 one, b(x, y) = 2 (x ⊕ y) + y, as 4 b(p mod 2) + b(⌊p / 2⌋ mod 2), with bit
// operations (an indexed constant array cost a per-lane lookup on lavapipe).
int ao_bayer2(ivec2 b) {
    return 2 * (b.x ^ b.y) + b.y;
}

int ao_pattern(ivec2 p) {
    return 4 * ao_bayer2(p & 1) + ao_bayer2((p >> 1) & 1);
}

#endif
