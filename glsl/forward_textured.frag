#version 460
#extension GL_GOOGLE_include_directive : require
// Forward pass for scenes with texture maps, fragment stage: the instance's material with
// its maps applied, the mapped normal, every light (as forward.frag's Phong path), plus
// emission. Writes the display colour (location 0) and the linear radiance (location 1).
#include "lib/display.glsl"
#include "lib/material_maps.glsl"
#include "lib/shading.glsl"

#define VKR_IO in
#include "forward_textured_io.glsl"

layout(location = 0) out vec4 out_color;
layout(location = 1) out vec4 out_linear;

void main() {
    vec3 x = io_world;
    Material m = apply_material_maps(instance_material(io_instance), io_uv);
    vec3 n = mapped_normal(io_normal, io_tangent, io_uv);
    vec3 L = shade(x, n, normalize(view.eye.xyz - x), m) + material_emission(io_uv);
    out_linear = vec4(L, 1.0);
    out_color = display_color(L);
}
