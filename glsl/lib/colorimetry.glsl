// CIE XYZ -> linear sRGB and the colour figures' gamut mapping (vkrender.colorimetry is the
// numpy side; docs/colour.md says why this mapping).
#ifndef VKR_COLORIMETRY_GLSL
#define VKR_COLORIMETRY_GLSL

#include "color.glsl"

// IEC 61966-2-1 XYZ -> linear sRGB (D65), the printed four-decimal matrix; GLSL's mat3
// constructor takes columns.
const mat3 XYZ_TO_LINEAR_SRGB = mat3(
    3.2406, -0.9689, 0.0557,
    -1.5372, 1.8758, -0.2040,
    -0.4986, 0.0415, 1.0570);
// Y of linear sRGB (row 2 of the standard's RGB -> XYZ matrix); the weights sum to 1.
const vec3 SRGB_LUMINANCE = vec3(0.2126, 0.7152, 0.0722);

// XYZ of chromaticity xy at luminance Y = 1.
vec3 xy_to_XYZ(vec2 c) {
    return vec3(c.x / c.y, 1.0, (1.0 - c.x - c.y) / c.y);
}

// Move c straight toward the grey of its own luminance until no channel is negative:
// Y + t (c - Y), t = min(1, Y / (Y - min channel)). Keeps luminance and dominant
// wavelength; channels may exceed 1 (the caller normalises); Y <= 0 gives black.
vec3 desaturate_to_gamut(vec3 c) {
    float y = dot(c, SRGB_LUMINANCE);
    if (y <= 0.0) {
        return vec3(0.0);
    }
    float low = min(min(c.r, c.g), min(c.b, 0.0));
    float t = low < 0.0 ? clamp(y / (y - low), 0.0, 1.0) : 1.0;
    return max(vec3(y) + t * (c - vec3(y)), vec3(0.0));
}

// Linear colour (clamped to [0, 1]) as packed 8-bit sRGB RGBA, alpha 255: R in the low byte.
uint pack_srgb8(vec3 linear) {
    vec3 s = linear_to_srgb(clamp(linear, vec3(0.0), vec3(1.0)));
    uvec3 q = uvec3(floor(clamp(s, vec3(0.0), vec3(1.0)) * 255.0 + 0.5));
    return q.r | (q.g << 8) | (q.b << 16) | (255u << 24);
}

#endif
