#version 460
#extension GL_GOOGLE_include_directive : require
// The eye's-response slide's field (vkrender.figures). Columns [left, right) hold two ramps of
// STEPS patches: rows [linear_top, linear_bottom) equal steps of linear luminance k/(STEPS-1),
// rows [srgb_top, srgb_bottom) equal steps of the sRGB value k/(STEPS-1). The plot
// [plot_left, plot_right) x [plot_top, plot_bottom) shows CIE L*/100 and the sRGB encode
// against linear luminance 0..1, antialiased curves of half-width `half_width` pixels
// (coverage from the distance to the curve along its normal). The rest is the background.
#include "lib/colorimetry.glsl"

#define STEPS 16

layout(local_size_x = 8, local_size_y = 8) in;

layout(push_constant, std430) uniform Push {
    uint width;
    uint height;
    int left;
    int right;
    int linear_top;
    int linear_bottom;
    int srgb_top;
    int srgb_bottom;
    int plot_left;
    int plot_right;
    int plot_top;
    int plot_bottom;
    float half_width;       // curve half-width in pixels
    float background_r;     // linear colours: background, plot area, the two curves
    float background_g;
    float background_b;
    float plot_r;
    float plot_g;
    float plot_b;
    float lightness_r;
    float lightness_g;
    float lightness_b;
    float srgb_r;
    float srgb_g;
    float srgb_b;
} pc;

layout(set = 0, binding = 0, std430) writeonly buffer Pixels {
    uint pixels[];
};

// CIE 1976 L*/100 of relative luminance y, and its derivative.
vec2 lightness(float y) {
    const float eps = 216.0 / 24389.0;  // (6/29)^3
    const float kappa = 24389.0 / 27.0; // (29/3)^3
    if (y <= eps) {
        return vec2(kappa * y, kappa) / 100.0;
    }
    float r = pow(y, 1.0 / 3.0);
    return vec2(116.0 * r - 16.0, 116.0 / (3.0 * r * r)) / 100.0;
}

// The sRGB encode of y, and its derivative.
vec2 srgb_curve(float y) {
    if (y <= 0.0031308) {
        return vec2(12.92 * y, 12.92);
    }
    float r = pow(y, 1.0 / 2.4);
    return vec2(1.055 * r - 0.055, 1.055 / 2.4 * r / y);
}

// Coverage of a pixel at plot coordinates (u, v) by a curve with value and slope f.
float curve_coverage(vec2 f, float u_px, float v_px, float v) {
    float slope = f.y * v_px / u_px;  // in pixels per pixel
    float d = abs(f.x - v) * v_px / sqrt(1.0 + slope * slope);
    return clamp(pc.half_width + 0.5 - d, 0.0, 1.0);
}

void main() {
    uvec2 p = gl_GlobalInvocationID.xy;
    if (p.x >= pc.width || p.y >= pc.height) {
        return;
    }
    int x = int(p.x), y = int(p.y);
    vec3 c = vec3(pc.background_r, pc.background_g, pc.background_b);
    if (x >= pc.left && x < pc.right) {
        int k = ((x - pc.left) * STEPS) / (pc.right - pc.left);
        float level = float(k) / float(STEPS - 1);
        if (y >= pc.linear_top && y < pc.linear_bottom) {
            c = vec3(level);
        } else if (y >= pc.srgb_top && y < pc.srgb_bottom) {
            c = srgb_to_linear(vec3(level));
        }
    }
    if (x >= pc.plot_left && x < pc.plot_right && y >= pc.plot_top && y < pc.plot_bottom) {
        float u_px = float(pc.plot_right - pc.plot_left);
        float v_px = float(pc.plot_bottom - pc.plot_top);
        float u = (float(x - pc.plot_left) + 0.5) / u_px;
        float v = (float(pc.plot_bottom - y) - 0.5) / v_px;
        c = vec3(pc.plot_r, pc.plot_g, pc.plot_b);
        float a = curve_coverage(srgb_curve(u), u_px, v_px, v);
        c = mix(c, vec3(pc.srgb_r, pc.srgb_g, pc.srgb_b), a);
        float b = curve_coverage(lightness(u), u_px, v_px, v);
        c = mix(c, vec3(pc.lightness_r, pc.lightness_g, pc.lightness_b), b);
    }
    pixels[p.y * pc.width + p.x] = pack_srgb8(c);
}
