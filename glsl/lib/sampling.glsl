// Random numbers and direction sampling for the path tracer (glsl/path_trace.comp).
// The generator is counter-based: a pixel's stream is a hash of (seed, pixel, sample), so
// an image depends on nothing but those (fixed seeds give identical images). Each sampler
// returns a unit direction and its probability density per solid angle.
#ifndef VKR_SAMPLING_GLSL
#define VKR_SAMPLING_GLSL

#include "brdf.glsl"

// PCG's output permutation of a 32-bit state (O'Neill 2014; Jarzynski & Olano 2020 as a hash).
uint pcg_hash(uint v) {
    uint state = v * 747796405u + 2891336453u;
    uint word = ((state >> ((state >> 28u) + 4u)) ^ state) * 277803737u;
    return (word >> 22u) ^ word;
}

// The stream of pixel `pixel`, sample `sample_index` under `seed`.
uint rng_seed(uint seed, uint pixel, uint sample_index) {
    return pcg_hash(pcg_hash(pcg_hash(seed) ^ pixel) + sample_index);
}

// A uniform float in [0, 1) (24 bits), advancing the stream.
float rng_next(inout uint state) {
    state = state * 747796405u + 2891336453u;
    uint word = ((state >> ((state >> 28u) + 4u)) ^ state) * 277803737u;
    return float(((word >> 22u) ^ word) >> 8u) * (1.0 / 16777216.0);
}

// An orthonormal frame (t, b, n) around unit n without a branch on the axis
// (Duff et al. 2017, "Building an Orthonormal Basis, Revisited").
mat3 frame_around(vec3 n) {
    float s = n.z >= 0.0 ? 1.0 : -1.0;
    float a = -1.0 / (s + n.z);
    float b = n.x * n.y * a;
    return mat3(vec3(1.0 + s * n.x * n.x * a, s * b, -s * n.x), vec3(b, s + n.y * n.y * a, -n.y),
                n);
}

// Cosine-weighted hemisphere around n (Malley's method): pdf = max(n·l, 0) / π.
vec3 sample_cosine(vec3 n, vec2 u) {
    float r = sqrt(u.x);
    float phi = 2.0 * PI * u.y;
    vec3 local = vec3(r * cos(phi), r * sin(phi), sqrt(max(0.0, 1.0 - u.x)));
    return frame_around(n) * local;
}

float pdf_cosine(vec3 n, vec3 l) {
    return max(dot(n, l), 0.0) / PI;
}

// A direction around axis a with density (e+1)/(2π) (a·l)^e: cos α = u^(1/(e+1)).
vec3 sample_power_lobe(vec3 a, float e, vec2 u) {
    float c = pow(u.x, 1.0 / (e + 1.0));
    float s = sqrt(max(0.0, 1.0 - c * c));
    float phi = 2.0 * PI * u.y;
    return frame_around(a) * vec3(s * cos(phi), s * sin(phi), c);
}

float pdf_power_lobe(vec3 a, float e, vec3 l) {
    return (e + 1.0) / (2.0 * PI) * pow_unit(clamp(dot(a, l), 0.0, 1.0), e);
}

// Blinn-Phong: the half vector h from the facet distribution D(h)(n·h) (exponent s + 1
// about n), l the mirror of v about h; pdf(l) = pdf(h) / (4 v·h).
vec3 sample_blinn_phong(vec3 n, vec3 v, float s, vec2 u) {
    vec3 h = sample_power_lobe(n, s + 1.0, u);
    return reflect(-v, h);
}

float pdf_blinn_phong(vec3 n, vec3 v, float s, vec3 l) {
    vec3 h = half_vector(l, v);
    float vh = dot(v, h);
    return vh > 0.0 ? pdf_power_lobe(n, s + 1.0, h) / (4.0 * vh) : 0.0;
}

// Phong: l about the mirror direction r of v with density (s+1)/(2π) (r·l)^s.
vec3 sample_phong(vec3 n, vec3 v, float s, vec2 u) {
    return sample_power_lobe(reflect(-v, n), s, u);
}

float pdf_phong(vec3 n, vec3 v, float s, vec3 l) {
    return pdf_power_lobe(reflect(-v, n), s, l);
}

// Smith's Λ of anisotropic GGX for a direction w in the frame (t, b, n) (local coordinates).
float lambda_ggx(vec3 w, vec2 alpha) {
    float z2 = max(w.z * w.z, 1e-12);
    float a2 = (alpha.x * alpha.x * w.x * w.x + alpha.y * alpha.y * w.y * w.y) / z2;
    return 0.5 * (-1.0 + sqrt(1.0 + a2));
}

// GGX: a half vector from the distribution of normals visible from v (Heitz 2018,
// "Sampling the GGX Distribution of Visible Normals"), l the mirror of v about it.
// frame = (t, b, n); pdf(l) = G1(v) D(h) / (4 n·v).
vec3 sample_ggx_vndf(mat3 frame, vec3 v, vec2 alpha, vec2 u) {
    vec3 vl = transpose(frame) * v;
    vec3 vh = normalize(vec3(alpha.x * vl.x, alpha.y * vl.y, max(vl.z, 1e-6)));
    float len2 = vh.x * vh.x + vh.y * vh.y;
    vec3 t1 = len2 > 0.0 ? vec3(-vh.y, vh.x, 0.0) * inversesqrt(len2) : vec3(1.0, 0.0, 0.0);
    vec3 t2 = cross(vh, t1);
    float r = sqrt(u.x);
    float phi = 2.0 * PI * u.y;
    float p1 = r * cos(phi);
    float p2 = r * sin(phi);
    float s = 0.5 * (1.0 + vh.z);
    p2 = (1.0 - s) * sqrt(max(0.0, 1.0 - p1 * p1)) + s * p2;
    vec3 nh = p1 * t1 + p2 * t2 + sqrt(max(0.0, 1.0 - p1 * p1 - p2 * p2)) * vh;
    vec3 hl = normalize(vec3(alpha.x * nh.x, alpha.y * nh.y, max(nh.z, 0.0)));
    return reflect(-v, frame * hl);
}

float pdf_ggx_vndf(mat3 frame, vec3 v, vec2 alpha, vec3 l) {
    vec3 h = half_vector(l, v);
    float nv = dot(frame[2], v);
    if (nv <= 0.0 || dot(frame[2], h) <= 0.0 || dot(v, h) <= 0.0) {
        return 0.0;
    }
    float g1 = 1.0 / (1.0 + lambda_ggx(transpose(frame) * v, alpha));
    return g1 * D_ggx_anisotropic(frame, h, alpha) / (4.0 * nv);
}

// A point of a triangle, uniform by area, from two uniform numbers: its barycentrics.
vec3 sample_triangle(vec2 u) {
    float su = sqrt(u.x);
    return vec3(1.0 - su, u.y * su, (1.0 - u.y) * su);
}

// The power heuristic (β = 2) weight of a sample of density a against one of density b.
float mis_power(float a, float b) {
    float a2 = a * a;
    return a2 > 0.0 ? a2 / (a2 + b * b) : 0.0;
}

#endif
