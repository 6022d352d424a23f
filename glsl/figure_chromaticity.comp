#version 460
#extension GL_GOOGLE_include_directive : require
// The CIE 1931 xy diagram's field (vkrender.figures). Pixel centre (i + 0.5, j + 0.5) is
// chromaticity (x0 + (i + 0.5) step, y_top - (j + 0.5) step). Inside the spectral locus
// (the polygon of `locus`, closed by the line of purples) the pixel is its chromaticity at
// the brightest luminance in gamut: XYZ(x, y, Y = 1) to linear sRGB, desaturated into
// gamut (outside the sRGB triangle), divided by its largest channel. The locus edge is
// antialiased: coverage = clamp(0.5 + signed distance in pixels), mixed in linear light.
// The polygon is star-shaped around D65 with its vertices' angles falling strictly: the
// edge the ray from D65 crosses is found by bisection, inside is the side of that edge, and
// the distance is measured to the `window` edges either side of it.
#include "lib/colorimetry.glsl"

const float PI = 3.14159265358979;

layout(local_size_x = 8, local_size_y = 8) in;

layout(push_constant, std430) uniform Push {
    uint width;
    uint height;
    uint locus_count;   // vertices of the locus polygon
    uint window;        // edges either side of the crossed one measured for the distance
    float white_x;      // D65
    float white_y;
    float x0;           // x at the image's left edge
    float y_top;        // y at the image's top edge
    float step;         // chromaticity units per pixel (x and y alike)
    float background_r; // linear background colour
    float background_g;
    float background_b;
} pc;

layout(set = 0, binding = 0, std430) readonly buffer Locus {
    vec4 locus[];   // locus_count + 1: xy, angle around D65; the last closes the polygon
};

layout(set = 0, binding = 1, std430) writeonly buffer Pixels {
    uint pixels[];
};

float cross2(vec2 a, vec2 b) {
    return a.x * b.y - a.y * b.x;
}

// Distance from c to the polygon's boundary, negative outside.
float signed_distance(vec2 c) {
    uint n = pc.locus_count;
    vec2 white = vec2(pc.white_x, pc.white_y);
    vec2 d = c - white;
    float a0 = locus[0].z;
    float theta = a0 - mod(a0 - atan(d.y, d.x), 2.0 * PI);
    uint lo = 0u, hi = n;  // locus[lo].z >= theta > locus[hi].z
    while (hi - lo > 1u) {
        uint mid = (lo + hi) / 2u;
        if (locus[mid].z >= theta) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    vec2 a = locus[lo].xy, ab = locus[lo + 1u].xy - a;
    bool inside = cross2(ab, c - a) * cross2(ab, white - a) > 0.0;
    float d2 = 1e30;
    for (uint j = 0u; j <= 2u * pc.window; ++j) {
        uint k = (lo + n + j - pc.window) % n;
        vec2 p = locus[k].xy, q = locus[k + 1u].xy - p;
        float t = clamp(dot(c - p, q) / dot(q, q), 0.0, 1.0);
        vec2 e = c - (p + t * q);
        d2 = min(d2, dot(e, e));
    }
    return inside ? sqrt(d2) : -sqrt(d2);
}

void main() {
    uvec2 p = gl_GlobalInvocationID.xy;
    if (p.x >= pc.width || p.y >= pc.height) {
        return;
    }
    vec2 c = vec2(pc.x0 + (float(p.x) + 0.5) * pc.step, pc.y_top - (float(p.y) + 0.5) * pc.step);
    vec3 background = vec3(pc.background_r, pc.background_g, pc.background_b);
    float coverage = clamp(0.5 + signed_distance(c) / pc.step, 0.0, 1.0);
    vec3 colour = background;
    if (coverage > 0.0) {
        vec3 rgb = desaturate_to_gamut(XYZ_TO_LINEAR_SRGB * xy_to_XYZ(vec2(c.x, max(c.y, 1e-4))));
        float peak = max(max(rgb.r, rgb.g), rgb.b);
        rgb = peak > 0.0 ? rgb / peak : vec3(0.0);
        colour = mix(background, rgb, coverage);
    }
    pixels[p.y * pc.width + p.x] = pack_srgb8(colour);
}
