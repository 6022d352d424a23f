#version 460
#extension GL_GOOGLE_include_directive : require
// Ground-truth-based ambient occlusion (Jimenez, Wu, Pesce, Jarabo 2016, "Practical
// Realtime Strategies for Accurate Indirect Occlusion"): the cosine-weighted visible
// fraction of the hemisphere, integrated analytically per slice. A slice is the plane
// through the eye that holds the view vector V and one screen direction; the depth buffer is
// marched both ways along it for the highest horizon (max cos to V) of points within the
// radius; with the normal's angle n in the slice (projected length |n_p|) the visible arc
// between the horizons h1 < h2, clamped to the hemisphere, contributes
//   |n_p| · ¼ Σ_{h ∈ {h1, h2}} (−cos(2h − n) + cos n + 2h sin n),
// the exact integral of cos(θ − n)|sin θ| dθ. AO_GTAO_SLICES slices a pixel, rotated by the
// pixel's place in the 4×4 pattern, so the blur averages 16 evenly spread slices.
#include "lib/ao.glsl"

layout(local_size_x = 8, local_size_y = 8) in;

// How far behind a tap the depth buffer counts as solid, in radii.
#define AO_THICKNESS 1.0

// The highest elevation sin = H·N / |H| above the tangent plane (normal N) of the depth
// samples S within the radius (H = S − x) along direction dir (pixels) from pixel centre c;
// 0 where none. Measured from the tangent plane rather than as the angle to V, a tap on the
// surface's own plane that falls beside the slice (taps snap to pixel centres) never
// occludes; for a tap in the slice it is the same horizon.
// sin of the elevation of offset h above the tangent plane of normal N.
float elevation(vec3 h, vec3 N) {
    float l2 = dot(h, h);
    return l2 > 1e-12 ? dot(h, N) * inversesqrt(l2) : 0.0;
}

float horizon(vec2 c, vec2 dir, vec3 x, vec3 N, float r_px, int steps, float jitter) {
    float best = 0.0;
    float r2 = ao_params.radius * ao_params.radius;
    for (int j = 0; j < steps; ++j) {
        float t = (float(j) + jitter) / float(steps);
        // Evenly spread, ≥ one AO pixel (downsample frame pixels) apart.
        float offset = max(t * r_px, float((j + 1) * ao_params.downsample));
        if (offset > r_px + float(ao_params.downsample)) {
            break;
        }
        ivec2 q = ivec2(floor(c + dir * offset));
        if (!ao_inside(q)) {
            break;
        }
        vec3 S;
        if (!ao_surface_at(q, S)) {
            continue;
        }
        // Behind a tap the depth buffer is taken as solid (the heightfield assumption): the
        // part of its view ray beyond it that lies within the radius, a chord [t0, t1], is
        // the occluder, so the hidden back of a nearby object counts too; its highest
        // elevation is taken at its ends.
        vec3 u = normalize(S - view.eye.xyz);
        vec3 H = S - x;
        float b = -dot(H, u);  // the ray's point nearest x
        float disc = b * b - (dot(H, H) - r2);
        if (disc <= 0.0) {
            continue;
        }
        float root = sqrt(disc);
        float t1 = min(b + root, AO_THICKNESS * ao_params.radius);
        float t0 = max(b - root, 0.0);
        if (t1 <= t0) {
            continue;
        }
        best = max(best, elevation(H + u * t0, N));
        best = max(best, elevation(H + u * t1, N));
    }
    return best;
}

// ¼ (−cos(2h − n) + cos n + 2h sin n): one side's share of a slice's visible arc.
float arc(float h, float n) {
    return 0.25 * (-cos(2.0 * h - n) + cos(n) + 2.0 * h * sin(n));
}

void main() {
    ivec2 lp = ivec2(gl_GlobalInvocationID.xy);  // the low-resolution pixel written
    if (!ao_inside_low(lp)) {
        return;
    }
    ivec2 p = ao_full_pixel(lp);  // the frame's pixel it stands for
    vec4 centre = texelFetch(ao_position, lp, 0);
    if (centre.w < 0.0) {  // the sky
        imageStore(ao_out, lp, centre);
        return;
    }
    // In world space (a rotation of view space): the surface x, its normal N, toward the
    // eye V, and a basis (B1, B2) of the plane normal to V for the slice directions, so
    // that slices are spread evenly about V.
    vec3 x = centre.xyz;
    vec3 N = ao_normal(p);
    vec3 V = normalize(view.eye.xyz - x);
    mat4 m = view.world_to_view;
    vec3 up = vec3(m[0][1], m[1][1], m[2][1]);
    vec3 B1 = normalize(cross(up, V));
    vec3 B2 = cross(V, B1);
    float r_px = ao_radius_pixels(x);
    int steps = max(ao_params.samples / (2 * AO_GTAO_SLICES), 1);
    int k = ao_pattern(lp);
    float jitter = (float((k * 5 + 3) & 15) + 0.5) / 16.0;
    vec2 c = vec2(p) + 0.5;
    float w;
    vec2 here = ao_pixel(x, w);
    float visibility = 0.0;
    for (int s = 0; s < AO_GTAO_SLICES; ++s) {
        float phi = AO_PI * (float(s) + (float(k) + 0.5) / 16.0) / float(AO_GTAO_SLICES);
        vec3 T = cos(phi) * B1 + sin(phi) * B2;  // the slice: span(V, T), through the eye
        vec2 dir = normalize(ao_pixel(x + T * (0.01 * ao_params.radius), w) - here);
        vec3 A = cross(V, T);  // the slice plane's normal
        vec3 np = N - A * dot(N, A);
        float np_len = length(np);
        if (np_len < 1e-6) {
            continue;
        }
        float cos_n = clamp(dot(np, V) / np_len, -1.0, 1.0);
        float n = (dot(np, T) < 0.0 ? -1.0 : 1.0) * acos(cos_n);
        // A horizon of elevation e above the tangent plane lies at n ± acos(e / |n_p|).
        float e2 = horizon(c, dir, x, N, r_px, steps, jitter);
        float e1 = horizon(c, -dir, x, N, r_px, steps, jitter);
        float h2 = n + acos(min(e2 / np_len, 1.0));
        float h1 = n - acos(min(e1 / np_len, 1.0));
        visibility += np_len * (arc(h1, n) + arc(h2, n));
    }
    // Unclamped: one pixel's few slices may sum above 1 where the blur's mean over all the
    // pattern's slices is 1 (clamping here would bias open surfaces dark).
    imageStore(ao_out, lp, vec4(x, max(visibility / float(AO_GTAO_SLICES), 0.0)));
}
