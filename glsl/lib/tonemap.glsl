// Tone mapping (passes/display.py, vkrender/tonemap.py): the exposed radiance x = 2^EV L
// mapped into [0, 1] before the sRGB encode, per channel.
//   clamp    min(max(x, 0), 1)                       (the default: L above 1 saturates)
//   reinhard x / (1 + x)                             (Reinhard et al. 2002, eq. 3)
//   aces     x (2.51 x + 0.03) / (x (2.43 x + 0.59) + 0.14), clamped to [0, 1]
//            (Narkowicz 2015, "ACES Filmic Tone Mapping Curve": a fit of the ACES RRT+ODT)
#ifndef VKR_TONEMAP_GLSL
#define VKR_TONEMAP_GLSL

#define TONEMAP_CLAMP 0
#define TONEMAP_REINHARD 1
#define TONEMAP_ACES 2

vec3 tonemap(vec3 L, int curve, float exposure_scale) {
    vec3 x = max(L * exposure_scale, vec3(0.0));
    if (curve == TONEMAP_REINHARD) {
        return x / (1.0 + x);
    }
    if (curve == TONEMAP_ACES) {
        return clamp(x * (2.51 * x + 0.03) / (x * (2.43 * x + 0.59) + 0.14), 0.0, 1.0);
    }
    return min(x, vec3(1.0));
}

#endif
