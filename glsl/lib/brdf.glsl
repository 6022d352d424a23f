// BRDF models and their terms (SPEC §2). Every brdf_* function returns f_r(l, v), without the
// cosine; n, l, v are unit vectors (l toward the light, v toward the eye). Diffuse and
// specular are summed as the lecture does: f_r = k_d/π + specular. Microfacet models clamp
// n·l and n·v to [1e-5, 1], so directions at or below the horizon give finite values.
#ifndef VKR_BRDF_GLSL
#define VKR_BRDF_GLSL

#include "fresnel.glsl"
#include "spec_ids.glsl"

const float PI = 3.14159265358979323846;
const float MIN_COS = 1e-5;
const float MIN_ALPHA = 1e-3;

// Lambert diffuse: f_d = k_d / π (view independent; 1/π conserves energy).
vec3 brdf_lambert(vec3 kd) {
    return kd / PI;
}

// Half vector h = (l + v) / |l + v|; zero when l = -v (no specular configuration exists).
vec3 half_vector(vec3 l, vec3 v) {
    vec3 h = l + v;
    float len2 = dot(h, h);
    return len2 > 1e-12 ? h * inversesqrt(len2) : vec3(0.0);
}

// Plain Phong: k_d/π + k_s (r·v)^s, r = 2(n·l)n - l the mirror direction of l (not normalised).
vec3 brdf_phong(vec3 kd, vec3 ks, float s, vec3 n, vec3 l, vec3 v) {
    float rv = clamp(dot(reflect(-l, n), v), 0.0, 1.0);
    return brdf_lambert(kd) + ks * pow(rv, s);
}

// Plain Blinn-Phong: k_d/π + k_s (n·h)^s (not normalised).
vec3 brdf_blinn_phong(vec3 kd, vec3 ks, float s, vec3 n, vec3 l, vec3 v) {
    float nh = clamp(dot(n, half_vector(l, v)), 0.0, 1.0);
    return brdf_lambert(kd) + ks * pow(nh, s);
}

// The lecture's normalisation of Blinn-Phong: k_n = (s+2)(s+4) / (8π (2^(-s/2) + s)).
float kn_blinn_phong(float s) {
    return (s + 2.0) * (s + 4.0) / (8.0 * PI * (exp2(-0.5 * s) + s));
}

// x^s for x in [0,1], s >= 0, flushed to 0 where it would be denormal (< 2^-126): lavapipe's
// compute threads keep denormals and are many times slower on them. Error < 1.2e-38.
float pow_unit(float x, float s) {
    float e = s * log2(x);
    return s == 0.0 ? 1.0 : (e > -126.0 ? exp2(e) : 0.0);
}

// A pass compiles in the Blinn-Phong exponent when every material it shades has the same
// integer one (0: not known, each material's s is used).
layout(constant_id = SPEC_CONST_SHININESS) const int CONST_SHININESS = 0;

// b^e for b in [0,1] and a compile-time integer e >= 1 (after inlining), by binary
// exponentiation: log2 e squarings instead of log2 and exp2. Bases below 2^(-126/e) give 0,
// as in pow_unit, and no intermediate power goes below b^e, so no denormal is ever made.
float unit_power_int(float b, int e) {
    b = b > exp2(-126.0 / float(e)) ? b : 0.0;
    float r = 1.0;
    // Bit k of e: multiply in b^(2^k); square b only while higher bits remain. Every
    // condition is a constant, so the compiler keeps just the multiplies e needs.
    for (int k = 0; k < 13; ++k) {
        if (((e >> k) & 1) != 0) {
            r *= b;
        }
        if ((e >> (k + 1)) != 0) {
            b *= b;
        }
    }
    return r;
}

// (n·h)^s: by unit_power_int when s is compiled in, else pow_unit.
float blinn_phong_power(float x, float s) {
    return CONST_SHININESS > 0 ? unit_power_int(x, CONST_SHININESS) : pow_unit(x, s);
}

// (n·h)^s from (n·h)² (no square root needed): (x²)^(s/2), by unit_power_int when s is
// compiled in and even, else pow_unit.
float blinn_phong_power_sq(float x2, float s) {
    return CONST_SHININESS > 0 && CONST_SHININESS % 2 == 0
        ? unit_power_int(x2, CONST_SHININESS / 2) : pow_unit(x2, 0.5 * s);
}

// The lecture's combined model from dot products alone, no half vector needed:
// v·h = √((1 + l·v)/2), n·h = (n·l + n·v) / (2 v·h); then k_d/π + k_n F(R0, v·h) (n·h)^s.
vec3 brdf_blinn_phong_normalized_dots(vec3 kd, vec3 f0, float s, float kn, float nl, float nv,
                                      float lv) {
    float vh2 = clamp(0.5 + 0.5 * lv, 1e-12, 1.0);
    float inv_vh = inversesqrt(vh2);  // one inverse square root gives v·h and 1/(2 v·h)
    float vh = vh2 * inv_vh;
    float nh = clamp((nl + nv) * 0.5 * inv_vh, 0.0, 1.0);
    return brdf_lambert(kd) + kn * F_schlick(f0, vh) * blinn_phong_power(nh, s);
}

// The lecture's model under a light at offset d from the point with 1/|d|² falloff:
// f_r(l, v) max(n·l, 0) / |d|², from unnormalised dot products. With a = 2|d|(|d| + d·v)
// = 4|d|²(v·h)² and b = |d|³: (v·h)² = (|d| + d·v)²/a, (n·h)² = (d·n + |d| n·v)²/a and
// max(n·l, 0)/|d|² = max(d·n, 0)/b, so one division (of a·b) and two square roots (|d|
// and v·h) serve a light where l, h and the falloff would take four (lavapipe computes
// inversesqrt as a square root and a division). kd_pi = k_d/π and nv = n·v are per-point
// constants the caller hoists.
vec3 blinn_phong_normalized_inverse_square(vec3 kd_pi, vec3 f0, float s, float kn, vec3 d,
                                           vec3 n, vec3 v, float nv) {
    // No clamp is spent where the maths stays finite: at d = 0 the floor on a·b keeps r
    // finite and the term 0; (n·h)² may exceed 1 by a rounding error, which the power
    // carries as such. The floor on |d| + d·v only serves l = -v (then n·l > 0 means the
    // point faces away from the eye).
    float d2 = dot(d, d);
    float dn = dot(d, n);
    float len = sqrt(d2);
    float lv1 = max(len + dot(d, v), 1e-20);  // |d|(1 + l·v) = 2|d|(v·h)²
    float a = 2.0 * len * lv1;
    float b = len * d2;
    float r = 1.0 / max(a * b, 1e-37);
    float inv_a = r * b;
    float vh = sqrt(lv1 * lv1 * inv_a);
    float t = max(dn + nv * len, 0.0);  // |d|(n·l + n·v) = 2|d|(v·h)(n·h), clamped at 0
    vec3 f = kd_pi + kn * F_schlick(f0, vh) * blinn_phong_power_sq(t * t * inv_a, s);
    return f * (max(dn, 0.0) * (r * a));
}

// The lecture's combined model: k_d/π + k_n F(R0, l, h) (n·h)^s, F Schlick at v·h.
vec3 brdf_blinn_phong_normalized(vec3 kd, vec3 f0, float s, vec3 n, vec3 l, vec3 v) {
    return brdf_blinn_phong_normalized_dots(kd, f0, s, kn_blinn_phong(s), dot(n, l), dot(n, v),
                                            dot(l, v));
}

// Normalised Blinn-Phong facet distribution: D = (s+2)/(2π) (n·h)^s, ∫ D (n·h) dω = 1.
float D_blinn_phong(float nh, float s) {
    return (s + 2.0) / (2.0 * PI) * pow(nh, s);
}

// Cook-Torrance V-cavity shadowing: G = min(1, 2(n·h)(n·v)/(v·h), 2(n·h)(n·l)/(v·h)).
float G_cook_torrance(float nh, float nv, float nl, float vh) {
    return min(1.0, 2.0 * nh * min(nv, nl) / vh);
}

// Cook-Torrance: k_d/π + F G D / (4 (n·l)(n·v)), D Blinn-Phong (normalised), F Schlick at v·h.
vec3 brdf_cook_torrance(vec3 kd, vec3 f0, float s, vec3 n, vec3 l, vec3 v) {
    vec3 h = half_vector(l, v);
    float nl = clamp(dot(n, l), MIN_COS, 1.0);
    float nv = clamp(dot(n, v), MIN_COS, 1.0);
    float nh = clamp(dot(n, h), 0.0, 1.0);
    float vh = clamp(dot(v, h), MIN_COS, 1.0);
    float dg = D_blinn_phong(nh, s) * G_cook_torrance(nh, nv, nl, vh);
    return brdf_lambert(kd) + F_schlick(f0, vh) * (dg / (4.0 * nl * nv));
}

// GGX roughness convention (glTF, Filament): α = roughness², at least MIN_ALPHA.
float ggx_alpha(float roughness) {
    return max(roughness * roughness, MIN_ALPHA);
}

// GGX / Trowbridge-Reitz: D = α² / (π ((n·h)²(α²-1) + 1)²), with 1 - (n·h)² as |n×h|².
float D_ggx(vec3 n, vec3 h, float alpha) {
    float a = clamp(dot(n, h), 0.0, 1.0) * alpha;
    vec3 nxh = cross(n, h);
    float k = alpha / max(dot(nxh, nxh) + a * a, 1e-12);
    return k * k / PI;
}

// Height-correlated Smith, as visibility V = G / (4 (n·l)(n·v))
//   = 0.5 / (n·l √((n·v)²(1-α²) + α²) + n·v √((n·l)²(1-α²) + α²)).
float V_smith_ggx(float nl, float nv, float alpha) {
    float a2 = alpha * alpha;
    float gv = nl * sqrt(nv * nv * (1.0 - a2) + a2);
    float gl = nv * sqrt(nl * nl * (1.0 - a2) + a2);
    return 0.5 / (gv + gl);
}

// Height-correlated Smith G = 1 / (1 + Λ(l) + Λ(v)) = 4 (n·l)(n·v) V.
float G_smith_ggx(float nl, float nv, float alpha) {
    return 4.0 * nl * nv * V_smith_ggx(nl, nv, alpha);
}

// GGX microfacet model: k_d/π + F(v·h) D V, D GGX, V height-correlated Smith, F Schlick.
vec3 brdf_ggx(vec3 kd, vec3 f0, float roughness, vec3 n, vec3 l, vec3 v) {
    float alpha = ggx_alpha(roughness);
    vec3 h = half_vector(l, v);
    float nl = clamp(dot(n, l), MIN_COS, 1.0);
    float nv = clamp(dot(n, v), MIN_COS, 1.0);
    float dv = D_ggx(n, h, alpha) * V_smith_ggx(nl, nv, alpha);
    return brdf_lambert(kd) + F_schlick(f0, dot(v, h)) * dv;
}

// Tangent when a mesh has none: t = normalize(Y × n), or X × n where |n_y| > 0.999 (the frame
// jumps there, at the poles of the Y axis).
vec3 tangent_from_normal(vec3 n) {
    vec3 axis = abs(n.y) > 0.999 ? vec3(1.0, 0.0, 0.0) : vec3(0.0, 1.0, 0.0);
    return normalize(cross(axis, n));
}

// Orthonormal frame (t', b, n): t' = t made orthogonal to n (Gram-Schmidt), b = n × t'.
mat3 tangent_frame(vec3 n, vec3 t) {
    vec3 tt = normalize(t - n * dot(n, t));
    return mat3(tt, cross(n, tt), n);
}

// Anisotropic roughness (Filament): α_x = α(1 + a), α_y = α(1 - a), α = roughness², each
// at least MIN_ALPHA; a in [-1, 1], a > 0 stretches the highlight along the tangent.
vec2 ggx_alpha_anisotropic(float roughness, float anisotropy) {
    float alpha = roughness * roughness;
    return max(alpha * vec2(1.0 + anisotropy, 1.0 - anisotropy), vec2(MIN_ALPHA));
}

// Anisotropic GGX (Burley 2012): D = 1 / (π α_x α_y ((t·h/α_x)² + (b·h/α_y)² + (n·h)²)²).
float D_ggx_anisotropic(mat3 frame, vec3 h, vec2 alpha) {
    vec3 d = vec3(dot(frame[0], h) / alpha.x, dot(frame[1], h) / alpha.y,
                  clamp(dot(frame[2], h), 0.0, 1.0));
    float k = dot(d, d);
    return 1.0 / max(PI * alpha.x * alpha.y * k * k, 1e-30);
}

// Anisotropic height-correlated Smith visibility:
//   V = 0.5 / (n·l √(α_x²(t·v)² + α_y²(b·v)² + (n·v)²) + n·v √(α_x²(t·l)² + α_y²(b·l)² + (n·l)²)).
float V_smith_ggx_anisotropic(mat3 frame, vec3 l, vec3 v, vec2 alpha) {
    float nl = clamp(dot(frame[2], l), MIN_COS, 1.0);
    float nv = clamp(dot(frame[2], v), MIN_COS, 1.0);
    vec3 wl = vec3(alpha.x * dot(frame[0], l), alpha.y * dot(frame[1], l), nl);
    vec3 wv = vec3(alpha.x * dot(frame[0], v), alpha.y * dot(frame[1], v), nv);
    return 0.5 / (nl * length(wv) + nv * length(wl));
}

// Anisotropic GGX model: k_d/π + F(v·h) D V in the frame of tangent t (beyond the lecture).
vec3 brdf_ggx_anisotropic(vec3 kd, vec3 f0, float roughness, float anisotropy, vec3 n, vec3 t,
                          vec3 l, vec3 v) {
    vec2 alpha = ggx_alpha_anisotropic(roughness, anisotropy);
    mat3 frame = tangent_frame(n, t);
    vec3 h = half_vector(l, v);
    float dv = D_ggx_anisotropic(frame, h, alpha) * V_smith_ggx_anisotropic(frame, l, v, alpha);
    return brdf_lambert(kd) + F_schlick(f0, dot(v, h)) * dv;
}

// glTF metallic-roughness: k_d = base (1 - metallic), F0 = mix(0.04, base, metallic), GGX.
vec3 brdf_metallic_roughness(vec3 base, float metallic, float roughness, vec3 n, vec3 l,
                             vec3 v) {
    vec3 kd = base * (1.0 - metallic);
    vec3 f0 = mix(vec3(0.04), base, metallic);
    return brdf_ggx(kd, f0, roughness, n, l, v);
}

#endif
