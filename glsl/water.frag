#version 460
#extension GL_GOOGLE_include_directive : require
// The water surface's colour (vkrender/scene/water.py has the formulas): the reflection
// (the reflected view's radiance at this pixel) and the refraction (the frame without the
// surface at this pixel, through e^{-σ d} over the path d to the depth buffer's point, plus
// the in-scattered S (1 - e^{-σ d})), mixed by the Fresnel reflectance F at cos θ = n·v.
#include "lib/display.glsl"
#include "lib/fresnel.glsl"
#include "lib/spec_ids.glsl"
#include "lib/view.glsl"

layout(constant_id = SPEC_WATER_IOR) const float WATER_IOR = 1.33;
layout(constant_id = SPEC_WATER_SCHLICK) const int WATER_SCHLICK = 0;
layout(constant_id = SPEC_WATER_SIGMA_R) const float WATER_SIGMA_R = 0.0;
layout(constant_id = SPEC_WATER_SIGMA_G) const float WATER_SIGMA_G = 0.0;
layout(constant_id = SPEC_WATER_SIGMA_B) const float WATER_SIGMA_B = 0.0;
layout(constant_id = SPEC_WATER_SCATTER_R) const float WATER_SCATTER_R = 0.0;
layout(constant_id = SPEC_WATER_SCATTER_G) const float WATER_SCATTER_G = 0.0;
layout(constant_id = SPEC_WATER_SCATTER_B) const float WATER_SCATTER_B = 0.0;

layout(set = 0, binding = 0) uniform sampler2D reflection;
layout(set = 0, binding = 1) uniform sampler2D refraction;
layout(set = 0, binding = 2) uniform sampler2D scene_depth;

layout(location = 0) in vec3 io_world;

layout(location = 0) out vec4 out_color;
layout(location = 1) out vec4 out_linear;

void main() {
    ivec2 p = ivec2(gl_FragCoord.xy);
    vec3 v = normalize(view.eye.xyz - io_world);
    float cos_theta = v.y;  // the flat surface's normal is +y
    float f0 = (WATER_IOR - 1.0) / (WATER_IOR + 1.0);
    float F = WATER_SCHLICK == 1 ? F_schlick(vec3(f0 * f0), cos_theta).r
                                 : F_dielectric(cos_theta, WATER_IOR);
    vec3 sigma = vec3(WATER_SIGMA_R, WATER_SIGMA_G, WATER_SIGMA_B);
    vec3 scatter = vec3(WATER_SCATTER_R, WATER_SCATTER_G, WATER_SCATTER_B);
    float depth = texelFetch(scene_depth, p, 0).r;
    vec3 t = vec3(0.0);  // nothing under the surface: all in-scattering
    if (depth < 1.0) {
        vec4 h = view.pixel_to_world * vec4(vec2(p), depth, 1.0);
        t = exp(-sigma * length(h.xyz / h.w - io_world));
    }
    vec3 refracted = texelFetch(refraction, p, 0).rgb * t + scatter * (1.0 - t);
    vec3 L = F * texelFetch(reflection, p, 0).rgb + (1.0 - F) * refracted;
    out_color = display_color(L);
    out_linear = vec4(L, 1.0);
}
