#version 460
#extension GL_GOOGLE_include_directive : require
// The depth-aware (bilateral) blur of the raw AO: the mean over the 4×4 window that holds
// each rotation of the interleaved pattern once (offsets −2..1, moved inside the image at
// its borders so the window still holds all sixteen), each neighbour weighted by
// how close it lies to the pixel's tangent plane (relative to the radius) and how alike
// the normals are, so occlusion does not bleed across depth edges; then raised to the
// intensity. The sky stays 1.
#include "lib/ao.glsl"

layout(local_size_x = 8, local_size_y = 8) in;
layout(set = 0, binding = 24) uniform sampler2D ao_raw;

void main() {
    ivec2 p = ivec2(gl_GlobalInvocationID.xy);
    if (!ao_inside(p)) {
        return;
    }
    vec3 x;
    if (!ao_view_at(p, x)) {
        imageStore(ao_out, p, vec4(1.0));
        return;
    }
    vec3 n = ao_normal(p);
    vec3 n_view = mat3(view.world_to_view) * n;
    float scale = 1.0 / (0.05 * ao_params.radius);
    float sum = 0.0;
    float weights = 0.0;
    ivec2 first = clamp(p - 2, ivec2(0), max(ivec2(view.size.xy) - 4, ivec2(0)));
    for (int dy = 0; dy < 4; ++dy) {
        for (int dx = 0; dx < 4; ++dx) {
            ivec2 q = first + ivec2(dx, dy);
            vec3 y;
            if (!ao_inside(q) || !ao_view_at(q, y)) {
                continue;
            }
            float plane = abs(dot(y - x, n_view)) * scale;
            float alike = max(dot(n, ao_normal(q)), 0.0);
            alike *= alike;
            alike *= alike;
            float weight = alike * alike / (1.0 + plane * plane);
            sum += weight * texelFetch(ao_raw, q, 0).r;
            weights += weight;
        }
    }
    float ao = weights > 0.0 ? sum / weights : texelFetch(ao_raw, p, 0).r;
    imageStore(ao_out, p, vec4(pow(clamp(ao, 0.0, 1.0), ao_params.intensity)));
}
