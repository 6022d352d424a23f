// Omnidirectional shadows of point lights (SPEC §8, "Layered Rendering"): each shadow-casting
// light has a distance cube map, layers 6k..6k+5 of one cube-map array, rendered by
// shadow.vert/shadow.frag in the frame's first pass: the distance from the light to the
// nearest surface in each direction. A point is lit where it is no farther than that, less
// a slope-scaled bias; percentage-closer filtering averages SHADOW_TAPS such tests around
// the direction, so the edge is a soft band of about two texels.
#ifndef VKR_SHADOWS_GLSL
#define VKR_SHADOWS_GLSL

#include "lights.glsl"
#include "spec_ids.glsl"

// How many shadow cubes the scene has (0: shadows compile out) and their face size.
layout(constant_id = SPEC_SHADOWS) const int SHADOWS = 0;
layout(constant_id = SPEC_SHADOW_SIZE) const int SHADOW_SIZE = 1;

// Distance cubes, one per shadow-casting light (a 1-texel placeholder when there is none).
layout(set = 0, binding = 13) uniform samplerCubeArray shadow_maps;

#define SHADOW_TAPS 20
// Offsets of the PCF taps: the 20 directions to a cube's vertices and edge midpoints
// (every axis-aligned pair of them), scaled by the filter radius.
const vec3 SHADOW_OFFSETS[SHADOW_TAPS] = vec3[](
    vec3(1, 1, 1), vec3(1, -1, 1), vec3(-1, -1, 1), vec3(-1, 1, 1),
    vec3(1, 1, -1), vec3(1, -1, -1), vec3(-1, -1, -1), vec3(-1, 1, -1),
    vec3(1, 1, 0), vec3(1, -1, 0), vec3(-1, -1, 0), vec3(-1, 1, 0),
    vec3(1, 0, 1), vec3(-1, 0, 1), vec3(1, 0, -1), vec3(-1, 0, -1),
    vec3(0, 1, 1), vec3(0, -1, 1), vec3(0, -1, -1), vec3(0, 1, -1));

// The fraction of `light` that reaches x (normal n): 1 for a light without a shadow cube.
// Bias: a texel of the cube spans about 2d/SHADOW_SIZE at distance d, and a tap lands up
// to √3 filter radii from x; across that reach the surface recedes from the light by
// reach × tan θ (θ between n and l: the slope), which the bias must cover.
float shadow_visibility(Light light, vec3 x, vec3 n) {
    int slot = int(light.cos_inner_pad.y) - 1;
    if (SHADOWS == 0 || slot < 0) {
        return 1.0;
    }
    vec3 d = x - light.position_type.xyz;
    float dist = length(d);
    vec3 l = -d / dist;
    float nl = clamp(abs(dot(n, l)), 0.05, 1.0);
    float texel = 2.0 * dist / float(SHADOW_SIZE);
    float radius = 1.5 * texel;
    float reach = 1.75 * radius + texel;
    float bias = texel + reach * min(sqrt(1.0 - nl * nl) / nl, 8.0);
    float lit = 0.0;
    for (int i = 0; i < SHADOW_TAPS; ++i) {
        vec3 dir = d + SHADOW_OFFSETS[i] * radius;
        float nearest = texture(shadow_maps, vec4(dir, float(slot))).r;
        lit += dist - bias <= nearest ? 1.0 : 0.0;
    }
    return lit * (1.0 / float(SHADOW_TAPS));
}

#endif
