// Lights (SPEC §3), in the lecture's convention: a light's radiance L_i is the colour an
// ideal white diffuse surface facing it at distance 1 shows (L_i = π L_o; the π cancels).
#ifndef VKR_LIGHTS_GLSL
#define VKR_LIGHTS_GLSL

#include "spec_ids.glsl"

#define LIGHT_POINT 0
#define LIGHT_SPOT 1
#define LIGHT_DIRECTIONAL 2

// Which light features a pipeline compiles in (bits: 1 << LIGHT_* type, LIGHT_FEATURE_RANGE
// for a finite range). lavapipe evaluates both sides of a branch, so a scene of plain point
// lights pays for spot cones and range windows unless its pass sets this to what it uses.
#define LIGHT_FEATURE_RANGE 8u
layout(constant_id = SPEC_LIGHT_FEATURES) const uint LIGHT_FEATURES = 0xFFFFFFFFu;

bool light_feature(uint bit) {
    return (LIGHT_FEATURES & bit) != 0u;
}

struct Light {
    vec4 position_type;        // xyz position (world), w = LIGHT_* type
    vec4 radiance_range;       // rgb radiance L_i, w = range (0: unbounded)
    vec4 direction_cos_outer;  // xyz direction the light travels, w = cos of the outer cone
    vec4 cos_inner_pad;        // x = cos of the inner cone, y = 1 + shadow cube (0: none),
                               // z = 1 + shadow plane (directional; 0: none)
};

// Incoming direction l (unit, from x toward the light) and the radiance arriving at x.
struct LightSample {
    vec3 l;
    vec3 radiance;
};

// Inverse-square falloff, optionally windowed to reach 0 at `range`:
// att = clamp(1 - (d/r)^4, 0, 1)^2 / d².
float distance_attenuation(float d2, float range) {
    float att = 1.0 / max(d2, 1e-8);
    if (range > 0.0) {
        float q = d2 / (range * range);
        float w = clamp(1.0 - q * q, 0.0, 1.0);
        att *= w * w;
    }
    return att;
}

// Spot cone: t = clamp((cos θ - cos_outer) / (cos_inner - cos_outer), 0, 1), factor t².
float spot_factor(vec3 l, vec3 direction, float cos_outer, float cos_inner) {
    float c = dot(-l, normalize(direction));
    float t = clamp((c - cos_outer) / max(cos_inner - cos_outer, 1e-6), 0.0, 1.0);
    return t * t;
}

LightSample sample_light(Light light, vec3 x) {
    LightSample s;
    int type = int(light.position_type.w);
    if (light_feature(1u << LIGHT_DIRECTIONAL) && type == LIGHT_DIRECTIONAL) {
        s.l = -normalize(light.direction_cos_outer.xyz);
        s.radiance = light.radiance_range.rgb;
        return s;
    }
    vec3 d = light.position_type.xyz - x;
    float d2 = max(dot(d, d), 1e-16);
    float inv_d = inversesqrt(d2);
    s.l = d * inv_d;
    float att = light_feature(LIGHT_FEATURE_RANGE)
        ? distance_attenuation(d2, light.radiance_range.w) : inv_d * inv_d;
    if (light_feature(1u << LIGHT_SPOT) && type == LIGHT_SPOT) {
        att *= spot_factor(s.l, light.direction_cos_outer.xyz, light.direction_cos_outer.w,
                           light.cos_inner_pad.x);
    }
    s.radiance = light.radiance_range.rgb * att;
    return s;
}

#endif
