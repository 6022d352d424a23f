#version 460
#extension GL_GOOGLE_include_directive : require
// Forward pass, fragment stage: per-fragment lighting in Phong mode, else the interpolated
// (Gouraud) or per-triangle (flat) colour. Writes the display colour (location 0) and the
// linear radiance (location 1).
#include "lib/color.glsl"
#include "lib/shading.glsl"
#include "lib/spec_ids.glsl"

layout(constant_id = SPEC_SHADING) const int SHADING = SHADING_PHONG;
// 1: encode sRGB by hand (UNORM target); 0: write linear (float or _SRGB target).
layout(constant_id = SPEC_ENCODE_SRGB) const int ENCODE_SRGB = 1;

#define VKR_IO in
#define VKR_SUFFIX
#include "forward_io.glsl"

layout(location = 0) out vec4 out_color;
layout(location = 1) out vec4 out_linear;

void main() {
    vec3 L;
    if (SHADING == SHADING_FLAT) {
        L = io_flat;
    } else if (SHADING == SHADING_GOURAUD) {
        L = io_gouraud;
    } else {
        vec3 x = io_world;
        L = shade(x, normalize(io_normal), normalize(frame.eye.xyz - x),
                  instance_material(io_instance));
    }
    out_linear = vec4(L, 1.0);
    vec3 c = clamp(L, 0.0, 1.0);
    out_color = vec4(ENCODE_SRGB == 1 ? linear_to_srgb(c) : c, 1.0);
}
