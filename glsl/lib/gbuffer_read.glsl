// What the deferred lighting passes read back of the G-buffer that gbuffer.frag wrote: the
// surface a pixel shows (position from depth, decoded normal, material with its albedo).
#ifndef VKR_GBUFFER_READ_GLSL
#define VKR_GBUFFER_READ_GLSL

#include "deferred.glsl"
#include "normals.glsl"
#include "shading.glsl"

layout(set = 0, binding = 4) uniform sampler2D g_albedo;
layout(set = 0, binding = 5) uniform sampler2D g_normal;
layout(set = 0, binding = 6) uniform usampler2D g_instance;

struct Surface {
    vec3 x;  // world position
    vec3 n;  // unit normal
    vec3 v;  // unit vector toward the eye
    Material m;
};

// The surface at pixel p of depth d (< 1: the sky is never shaded).
Surface gbuffer_surface(ivec2 p, float d) {
    Surface s;
    s.x = world_from_depth(p, d);
    s.n = oct_decode(texelFetch(g_normal, p, 0).xy);
    s.v = normalize(view.eye.xyz - s.x);
    vec3 albedo = texelFetch(g_albedo, p, 0).rgb;
    s.m = shared_material(albedo);
    if (SHARED_MATERIAL == 0) {
        s.m = instances[texelFetch(g_instance, p, 0).r].material;
        s.m.albedo.rgb = albedo;
    }
    return s;
}

#endif
