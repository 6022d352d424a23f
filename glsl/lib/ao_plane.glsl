// The depth-aware weight the AO blur (lib/ao_blur.glsl) and upsample (lib/ao_upsample.glsl)
// give a neighbouring AO pixel: how close its surface lies to the pixel's tangent plane.
#ifndef VKR_AO_PLANE_GLSL
#define VKR_AO_PLANE_GLSL

// The weight of a neighbour at world position y for a pixel at x with unit normal n: how
// close it lies to the pixel's tangent plane, relative to 5 % of the AO radius (scale:
// ao_plane_scale, 1 / (0.05 radius)).
float ao_plane_scale(float radius) {
    return 1.0 / (0.05 * radius);
}

float ao_plane_weight(vec3 y, vec3 x, vec3 n, float scale) {
    float plane = dot(y - x, n) * scale;
    return 1.0 / (1.0 + plane * plane);
}

#endif
