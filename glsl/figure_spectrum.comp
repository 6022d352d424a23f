#version 460
#extension GL_GOOGLE_include_directive : require
// The visible-spectrum slide's field (vkrender.figures): a strip from nm_min to nm_max left to
// right, each column's wavelength at equal radiant power through the CIE table (linear
// interpolation between 1 nm rows), to linear sRGB, desaturated into gamut. Rows
// [top, middle): scaled by power_scale (one factor for the strip, so brightness follows
// y-bar); rows [middle, bottom): each column divided by its largest channel (hue alone).
// Everything else is the background.
#include "lib/colorimetry.glsl"

layout(local_size_x = 8, local_size_y = 8) in;

layout(push_constant, std430) uniform Push {
    uint width;
    uint height;
    int left;               // strip columns [left, right)
    int right;
    int top;                // equal-power rows [top, middle), hue rows [middle, bottom)
    int middle;
    int bottom;
    uint table_rows;        // rows of the table: x-bar, y-bar, z-bar per nm
    float table_first_nm;   // wavelength of row 0
    float nm_min;           // wavelength at the strip's left edge
    float nm_max;           // ... and at its right edge
    float power_scale;      // 1 / the strip's brightest mapped channel
    float background_r;     // linear background colour
    float background_g;
    float background_b;
} pc;

layout(set = 0, binding = 0, std430) readonly buffer Table {
    float cmf[];
};

layout(set = 0, binding = 1, std430) writeonly buffer Pixels {
    uint pixels[];
};

vec3 table_row(uint i) {
    return vec3(cmf[3u * i], cmf[3u * i + 1u], cmf[3u * i + 2u]);
}

// XYZ at wavelength nm: the rows either side, mixed linearly.
vec3 wavelength_to_xyz(float nm) {
    float f = clamp(nm - pc.table_first_nm, 0.0, float(pc.table_rows - 1u));
    uint i = min(uint(floor(f)), pc.table_rows - 2u);
    return mix(table_row(i), table_row(i + 1u), f - float(i));
}

void main() {
    uvec2 p = gl_GlobalInvocationID.xy;
    if (p.x >= pc.width || p.y >= pc.height) {
        return;
    }
    int x = int(p.x), y = int(p.y);
    vec3 c = vec3(pc.background_r, pc.background_g, pc.background_b);
    if (x >= pc.left && x < pc.right && y >= pc.top && y < pc.bottom) {
        float u = (float(x - pc.left) + 0.5) / float(pc.right - pc.left);
        float nm = pc.nm_min + u * (pc.nm_max - pc.nm_min);
        vec3 rgb = desaturate_to_gamut(XYZ_TO_LINEAR_SRGB * wavelength_to_xyz(nm));
        if (y < pc.middle) {
            c = rgb * pc.power_scale;
        } else {
            float peak = max(max(rgb.r, rgb.g), rgb.b);
            c = peak > 0.0 ? rgb / peak : vec3(0.0);
        }
    }
    pixels[p.y * pc.width + p.x] = pack_srgb8(c);
}
