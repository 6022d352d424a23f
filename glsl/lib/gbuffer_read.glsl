// What the deferred lighting passes read back of the G-buffer that gbuffer.frag wrote: the
// surface a pixel shows (position from depth, decoded normal, material with its albedo, and
// in scenes with such maps its mapped roughness / metallic and its emission).
#ifndef VKR_GBUFFER_READ_GLSL
#define VKR_GBUFFER_READ_GLSL

#include "ao_bounce.glsl"
#include "ao_upsample.glsl"
#include "deferred.glsl"
#include "normals.glsl"
#include "shading.glsl"
#include "spec_ids.glsl"

layout(set = 0, binding = 4) uniform sampler2D g_albedo;
layout(set = 0, binding = 5) uniform sampler2D g_normal;
layout(set = 0, binding = 6) uniform usampler2D g_instance;

// The G-buffer's material targets, present when the scene has the material maps that need
// them (bits as lib/material_maps.glsl numbers the maps): roughness × G, metallic × B of the
// roughness-metallic map (RG16_UNORM), the emissive map's radiance (RGBA16F), the occlusion
// factor of the indirect light 1 + s (ao - 1) (R8_UNORM). Without them the bindings hold a
// stand-in that is never read.
#define GBUFFER_ROUGHNESS_METALLIC 4u
#define GBUFFER_EMISSIVE 8u
#define GBUFFER_OCCLUSION 16u
layout(constant_id = SPEC_GBUFFER_MAPS) const uint GBUFFER_MAPS = 0u;
layout(set = 0, binding = 15) uniform sampler2D g_roughness_metallic;
layout(set = 0, binding = 16) uniform sampler2D g_emissive;
layout(set = 0, binding = 17) uniform sampler2D g_occlusion;

// Whether the G-buffer has the occlusion target (a constant): then the lighting scales the
// indirect light by Surface.ao (lib/shading.glsl's shade_occluded).
bool gbuffer_occlusion() {
    return (GBUFFER_MAPS & GBUFFER_OCCLUSION) != 0u;
}

// Screen-space ambient occlusion (vkrender.techniques.ambient_occlusion): AO_NONE compiles
// it out (the binding then holds a stand-in never read); AO_IMAGE scales the indirect light
// by the AO, AO_MULTI_BOUNCE by the multi-bounce fit of it (lib/ao_bounce.glsl). g_ao is
// the blurred AO at 1/AO_DOWNSAMPLE of the frame's size, upsampled here as the pixel is
// shaded (lib/ao_upsample.glsl, with the radius AO_RADIUS).
#define AO_NONE 0
#define AO_IMAGE 1
#define AO_MULTI_BOUNCE 2
layout(constant_id = SPEC_AO) const int AO = AO_NONE;
layout(constant_id = SPEC_AO_DOWNSAMPLE) const int AO_DOWNSAMPLE = 1;
layout(constant_id = SPEC_AO_RADIUS) const float AO_RADIUS = 1.0;

// Whether the indirect light is occluded (a constant): by an occlusion target, or by AO.
bool indirect_occluded() {
    return gbuffer_occlusion() || AO != AO_NONE;
}

struct Surface {
    vec3 x;  // world position
    vec3 n;  // unit normal
    vec3 v;  // unit vector toward the eye
    Material m;
    vec3 e;  // emitted radiance (added to the lit radiance)
    float ao;  // occlusion factor of the indirect light (1 without the occlusion target)
    vec3 ssao;  // screen-space AO of the ambient and diffuse environment light (1 without)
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
    if ((GBUFFER_MAPS & GBUFFER_ROUGHNESS_METALLIC) != 0u) {
        s.m.params.xy = texelFetch(g_roughness_metallic, p, 0).rg;
    }
    s.e = (GBUFFER_MAPS & GBUFFER_EMISSIVE) != 0u ? texelFetch(g_emissive, p, 0).rgb : vec3(0.0);
    s.ao = gbuffer_occlusion() ? texelFetch(g_occlusion, p, 0).r : 1.0;
    s.ssao = vec3(1.0);
    if (AO != AO_NONE) {
        float visibility = ao_upsampled(p, s.x, s.n, AO_DOWNSAMPLE, AO_RADIUS);
        s.ssao = AO == AO_MULTI_BOUNCE ? ao_multi_bounce(visibility, albedo) : vec3(visibility);
    }
    return s;
}

// The environment's light at s (lib/ibl.glsl) × the occlusion factor, its diffuse part
// (k_d E(n)/π) also × the screen-space AO, which leaves the specular part as it is.
vec3 surface_ibl(Surface s) {
    vec3 L = ibl_radiance(s.n, s.v, s.m);
    if (AO != AO_NONE) {
        L += material_kd(s.m) * ibl_diffuse(s.n) * (s.ssao - 1.0);
    }
    return L * s.ao;
}

// lib/shading.glsl's shade() with the indirect light occluded: the ambient term × the
// occlusion factor and the AO, the environment by surface_ibl, the direct light as it is.
vec3 shade_surface_occluded(Surface s) {
    vec3 L = shade_ambient(s.m) * (s.ssao * s.ao) + shade_lights(s.x, s.n, s.v, s.m);
    return IBL == 0 ? L : L + surface_ibl(s);
}

#endif
