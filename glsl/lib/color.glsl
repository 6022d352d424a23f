// Colour transfer functions (SPEC §1). Shading is linear; encoding happens last.
#ifndef VKR_COLOR_GLSL
#define VKR_COLOR_GLSL

// IEC 61966-2-1 sRGB encode: 12.92 c for c <= 0.0031308, else 1.055 c^(1/2.4) - 0.055.
vec3 linear_to_srgb(vec3 c) {
    vec3 lo = 12.92 * c;
    vec3 hi = 1.055 * pow(max(c, vec3(0.0031308)), vec3(1.0 / 2.4)) - 0.055;
    return mix(hi, lo, lessThanEqual(c, vec3(0.0031308)));
}

// Exact inverse: c/12.92 for c <= 0.04045, else ((c + 0.055)/1.055)^2.4.
vec3 srgb_to_linear(vec3 c) {
    vec3 lo = c / 12.92;
    vec3 hi = pow((max(c, vec3(0.04045)) + 0.055) / 1.055, vec3(2.4));
    return mix(hi, lo, lessThanEqual(c, vec3(0.04045)));
}

#endif
