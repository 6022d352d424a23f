// Shading a point with every light of the scene (SPEC §3):
// L = k_d·ambient + Σ_i f_r(l_i, v) max(n·l_i, 0) π L_i att_i.
#ifndef VKR_SHADING_GLSL
#define VKR_SHADING_GLSL

#include "brdf.glsl"
#include "scene.glsl"

#define SHADING_FLAT 0
#define SHADING_GOURAUD 1
#define SHADING_PHONG 2

vec3 shade(vec3 x, vec3 n, vec3 v, Material m) {
    vec3 kd = m.albedo.rgb;
    vec3 L = kd * frame.ambient.rgb;
    for (uint i = 0u; i < frame.counts.x; ++i) {
        LightSample ls = sample_light(lights[i], x);
        float nl = dot(n, ls.l);
        if (nl <= 0.0) {
            continue;
        }
        vec3 f = brdf_blinn_phong_normalized(kd, m.f0_shininess.rgb, m.f0_shininess.w, n,
                                             ls.l, v);
        L += f * nl * PI * ls.radiance;
    }
    return L;
}

#endif
