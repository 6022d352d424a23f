// Omnidirectional shadows of point and spot lights (SPEC §8, "Layered Rendering"): each
// shadow-casting light has a distance cube map, layers 6k..6k+5 of one cube-map array,
// rendered by shadow.vert/shadow.frag in the frame's first pass: the distance from the light
// to the nearest surface in each direction. A shadow-casting directional light has a plane,
// a layer after the cubes of the same image (shadow_planes, a 2D-array view): an
// orthographic view along its direction over the sphere (SHADOW_CENTER, SHADOW_RADIUS)
// that holds the scene, storing the distance from a point SHADOW_FAR_RADII radii back
// along the light, so the test, bias and filter are the cubes' (the distance from so far
// differs from the planar depth by under 1/40 texel across a texel). A point is lit where it is no farther than that, less
// a slope-scaled bias; percentage-closer filtering averages SHADOW_TAPS such tests around
// the direction, so the edge is a soft band of about two texels.
#ifndef VKR_SHADOWS_GLSL
#define VKR_SHADOWS_GLSL

#include "lights.glsl"
#include "spec_ids.glsl"

// How many shadow cubes the scene has (0: shadows compile out) and their face size.
layout(constant_id = SPEC_SHADOWS) const int SHADOWS = 0;
layout(constant_id = SPEC_SHADOW_SIZE) const int SHADOW_SIZE = 1;

layout(constant_id = SPEC_SHADOW_PLANES) const int SHADOW_PLANES = 0;
layout(constant_id = SPEC_SHADOW_CENTER_X) const float SHADOW_CENTER_X = 0.0;
layout(constant_id = SPEC_SHADOW_CENTER_Y) const float SHADOW_CENTER_Y = 0.0;
layout(constant_id = SPEC_SHADOW_CENTER_Z) const float SHADOW_CENTER_Z = 0.0;
layout(constant_id = SPEC_SHADOW_RADIUS) const float SHADOW_RADIUS = 1.0;
#define SHADOW_FAR_RADII 20.0

// Distance cubes, one per shadow-casting light (a 1-texel placeholder when there is none),
// and the directional lights' planes.
layout(set = 0, binding = 13) uniform samplerCubeArray shadow_maps;
layout(set = 0, binding = 19) uniform sampler2DArray shadow_planes;

#define SHADOW_TAPS 20
// Offsets of the PCF taps: the 20 directions to a cube's vertices and edge midpoints
// (every axis-aligned pair of them), scaled by the filter radius.
const vec3 SHADOW_OFFSETS[SHADOW_TAPS] = vec3[](
    vec3(1, 1, 1), vec3(1, -1, 1), vec3(-1, -1, 1), vec3(-1, 1, 1),
    vec3(1, 1, -1), vec3(1, -1, -1), vec3(-1, -1, -1), vec3(-1, 1, -1),
    vec3(1, 1, 0), vec3(1, -1, 0), vec3(-1, -1, 0), vec3(-1, 1, 0),
    vec3(1, 0, 1), vec3(-1, 0, 1), vec3(1, 0, -1), vec3(-1, 0, -1),
    vec3(0, 1, 1), vec3(0, -1, 1), vec3(0, -1, -1), vec3(0, 1, -1));

// Bias: a texel of the cube spans about 2d/SHADOW_SIZE at distance d (a plane's texel:
// 2 SHADOW_RADIUS/SHADOW_SIZE), and a tap lands up to √3 filter radii from x; across that
// reach the surface recedes from the light by reach × tan θ (θ between n and l: the
// slope), which the bias must cover.
float shadow_bias(float texel, float radius, float nl) {
    float reach = 1.75 * radius + texel;
    return texel + reach * min(sqrt(1.0 - nl * nl) / nl, 8.0);
}

// A directional light's plane basis: its unit direction f, then right and up across it
// (vkrender.gpu_scene.shadows.plane_basis is the same construction).
mat3 shadow_plane_basis(vec3 direction) {
    vec3 f = normalize(direction);
    vec3 helper = abs(f.y) < 0.99 ? vec3(0.0, 1.0, 0.0) : vec3(1.0, 0.0, 0.0);
    vec3 r = normalize(cross(f, helper));
    return mat3(r, cross(r, f), f);
}

// The fraction of directional light `light` (its plane `plane`) that reaches x: the
// cubes' test and PCF taps, spread across the plane; lit outside the covered sphere.
float plane_visibility(Light light, vec3 x, vec3 n, int plane) {
    mat3 b = shadow_plane_basis(light.direction_cos_outer.xyz);
    vec3 c = vec3(SHADOW_CENTER_X, SHADOW_CENTER_Y, SHADOW_CENTER_Z);
    vec3 from = c - b[2] * (SHADOW_FAR_RADII * SHADOW_RADIUS);
    float dist = length(x - from);
    float nl = clamp(abs(dot(n, b[2])), 0.05, 1.0);
    float texel = 2.0 * SHADOW_RADIUS / float(SHADOW_SIZE);
    float radius = 1.5 * texel;
    float bias = shadow_bias(texel, radius, nl);
    float lit = 0.0;
    for (int i = 0; i < SHADOW_TAPS; ++i) {
        vec3 y = x - c + (b[0] * SHADOW_OFFSETS[i].x + b[1] * SHADOW_OFFSETS[i].y) * radius;
        vec2 uv = vec2(dot(y, b[0]), dot(y, b[1])) * (0.5 / SHADOW_RADIUS) + 0.5;
        bool inside = all(greaterThanEqual(uv, vec2(0.0))) && all(lessThanEqual(uv, vec2(1.0)));
        float nearest = inside ? texture(shadow_planes, vec3(uv, float(plane))).r : 3.0e38;
        lit += dist - bias <= nearest ? 1.0 : 0.0;
    }
    return lit * (1.0 / float(SHADOW_TAPS));
}

// The fraction of `light` that reaches x (normal n): 1 for a light without a shadow map.
float shadow_visibility(Light light, vec3 x, vec3 n) {
    int plane = int(light.cos_inner_pad.z) - 1;
    if (SHADOW_PLANES > 0 && plane >= 0) {
        return plane_visibility(light, x, n, plane);
    }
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
    float bias = shadow_bias(texel, radius, nl);
    float lit = 0.0;
    for (int i = 0; i < SHADOW_TAPS; ++i) {
        vec3 dir = d + SHADOW_OFFSETS[i] * radius;
        float nearest = texture(shadow_maps, vec4(dir, float(slot))).r;
        lit += dist - bias <= nearest ? 1.0 : 0.0;
    }
    return lit * (1.0 / float(SHADOW_TAPS));
}

#endif
