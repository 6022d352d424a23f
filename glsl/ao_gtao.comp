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
        // elevation is taken at its ends. With u the ray's unit direction and b = −H·u, the
        // point H + t u lies √(H·H − 2tb + t²) from x and H·N + t u·N above the plane: both
        // ends' elevations from the same dot products.
        vec3 u = normalize(S - view.eye.xyz);
        vec3 H = S - x;
        float b = -dot(H, u);  // the ray's point nearest x
        float hh = dot(H, H);
        float disc = b * b - (hh - r2);
        if (disc <= 0.0) {
            continue;
        }
        float root = sqrt(disc);
        float t1 = min(b + root, AO_THICKNESS * ao_params.radius);
        float t0 = max(b - root, 0.0);
        if (t1 <= t0) {
            continue;
        }
        float hn = dot(H, N), un = dot(u, N);
        float l0 = hh + t0 * (t0 - 2.0 * b), l1 = hh + t1 * (t1 - 2.0 * b);
        best = max(best, l0 > 1e-12 ? (hn + t0 * un) * inversesqrt(l0) : 0.0);
        best = max(best, l1 > 1e-12 ? (hn + t1 * un) * inversesqrt(l1) : 0.0);
    }
    return best;
}

// A slice's visible arc: the sum over its two horizons h1 = n − a1 and h2 = n + a2 (a =
// acos c, c = e / |n_p| in [0, 1]: the horizon's angle from the normal's) of
// ¼ (−cos(2h − n) + cos n + 2h sin n), the cosines expanded so that none is evaluated:
// cos(n ± 2a) = cos n (2c² − 1) ∓ sin n · 2c √(1 − c²), and h1 + h2 = 2n + a2 − a1.
float visible_arc(float n, float cos_n, float sin_n, float c1, float c2) {
    float cos2 = 2.0 * (c1 * c1 + c2 * c2) - 2.0;  // cos 2a1 + cos 2a2
    float sin2 = 2.0 * (c2 * sqrt(1.0 - c2 * c2) - c1 * sqrt(1.0 - c1 * c1));  // sin 2a2 − sin 2a1
    float h_sum = 2.0 * n + acos(c2) - acos(c1);
    return 0.25 * (cos_n * (2.0 - cos2) + sin_n * (sin2 + 2.0 * h_sum));
}

// The visibility of the surface at world point x, seen at low-resolution pixel lp (frame
// pixel p).
float gtao_visibility(ivec2 lp, ivec2 p, vec3 x) {
    // In world space (a rotation of view space): the surface x, its normal N, toward the
    // eye V, and a basis (B1, B2) of the plane normal to V for the slice directions, so
    // that slices are spread evenly about V.
    vec3 N = ao_normal(p);
    vec3 V = normalize(view.eye.xyz - x);
    vec3 B1 = normalize(cross(ao_up(), V));
    vec3 B2 = cross(V, B1);
    vec4 clip = view.view_proj * vec4(x, 1.0);
    float r_px = ao_radius_pixels(clip);
    int steps = max(ao_params.samples / (2 * AO_GTAO_SLICES), 1);
    int k = ao_pattern(lp);
    float jitter = (float((k * 5 + 3) & 15) + 0.5) / 16.0;
    vec2 c = vec2(p) + 0.5;
    vec2 here = ao_screen(clip);
    float visibility = 0.0;
    for (int s = 0; s < AO_GTAO_SLICES; ++s) {
        float phi = AO_PI * (float(s) + (float(k) + 0.5) / 16.0) / float(AO_GTAO_SLICES);
        vec3 T = cos(phi) * B1 + sin(phi) * B2;  // the slice: span(V, T), through the eye
        vec4 step_clip = view.view_proj * vec4(T * (0.01 * ao_params.radius), 0.0);
        vec2 dir = normalize(ao_screen(clip + step_clip) - here);
        vec3 A = cross(V, T);  // the slice plane's normal
        vec3 np = N - A * dot(N, A);
        float np_len = length(np);
        if (np_len < 1e-6) {
            continue;
        }
        float cos_n = clamp(dot(np, V) / np_len, -1.0, 1.0);
        float side = dot(np, T) < 0.0 ? -1.0 : 1.0;
        float n = side * acos(cos_n);
        float sin_n = side * sqrt(1.0 - cos_n * cos_n);
        // A horizon of elevation e above the tangent plane lies at n ± acos(e / |n_p|).
        float e2 = horizon(c, dir, x, N, r_px, steps, jitter);
        float e1 = horizon(c, -dir, x, N, r_px, steps, jitter);
        visibility += np_len * visible_arc(n, cos_n, sin_n, min(e1 / np_len, 1.0),
                                           min(e2 / np_len, 1.0));
    }
    // Unclamped: one pixel's few slices may sum above 1 where the blur's mean over all the
    // pattern's slices is 1 (clamping here would bias open surfaces dark).
    return max(visibility / float(AO_GTAO_SLICES), 0.0);
}

void main() {
    ivec2 lp = ivec2(gl_GlobalInvocationID.xy);  // the low-resolution pixel written
    if (!ao_inside_low(lp)) {
        return;
    }
    vec4 centre = imageLoad(ao_position, lp);
    if (centre.w >= 0.0) {  // a surface (lib/ao.glsl: surfaces in an if); the sky keeps −1
        centre.w = gtao_visibility(lp, ao_full_pixel(lp), centre.xyz);
    }
    imageStore(ao_out, lp, centre);
}
