#version 460
#extension GL_GOOGLE_include_directive : require
// Monte Carlo path tracing of a Scene (vkrender.techniques.path_tracing): one sample a pixel a
// dispatch, accumulated into a running mean and second moment (Welford) per pixel.
//
// Radiance follows the lecture: a punctual light's radiance L_i gives a surface
// f_r(l, v) (n·l) π L_i att (next-event estimation with a shadow ray; the π makes a direct
// -only image equal the rasteriser's); an emissive surface (Material.emission) is an area
// light of radiance L_e, sampled by area and by the BRDF with the power heuristic; rays
// that leave the scene take the environment's radiance (none: black). f_r is the
// rasteriser's own (lib/material.glsl) and each model is importance-sampled
// (lib/sampling.glsl): cosine for the diffuse part, the Phong / Blinn-Phong lobe, GGX's
// visible normals; a material picks its lobe by the weight of each part.
#include "lib/brdf.glsl"
#include "lib/bvh.glsl"
#include "lib/lights.glsl"
#include "lib/material.glsl"
#include "lib/sampling.glsl"

layout(local_size_x = 8, local_size_y = 8) in;

// Per triangle (leaf order): world normals at the vertices; n0.w the instance,
// n1.w the density per area with which area-light sampling picks a point of it (0: not
// emissive).
struct TriangleShading {
    vec4 n0;
    vec4 n1;
    vec4 n2;
};

struct PathInstance {
    Material material;
    vec4 emission;  // rgb radiance L_e of its front faces
};

// An entry of the emitters' cumulative distribution: triangles by power (area × L_e).
struct Emitter {
    float cdf;
    uint triangle;
};

layout(set = 0, binding = 2, std430) readonly buffer Shading {
    TriangleShading shading[];
};

layout(set = 0, binding = 3, std430) readonly buffer PathInstances {
    PathInstance path_instances[];
};

layout(set = 0, binding = 4, std430) readonly buffer Emitters {
    Emitter emitters[];
};

layout(set = 0, binding = 5, std430) readonly buffer PathLights {
    Light path_lights[];
};

// The frame's constants, written by the host before each run.
layout(set = 0, binding = 6, std430) readonly buffer PathParams {
    mat4 inv_view_proj;
    uvec4 size_seed;     // width, height, seed, samples accumulated before this run
    uvec4 counts;        // bounces, lights, emitters, first bounce of Russian roulette
    uvec4 options;       // x: environment kind (0 none, 1 constant, 2 sky), y: it is the
                         // background, z: lights sampled all at once up to this count
    vec4 background;     // radiance of camera rays that leave the scene without environment
    vec4 env_radiance;   // constant environment
    vec4 zenith;
    vec4 horizon;
    vec4 ground;
    vec4 sun;
    vec4 sun_dir_cos;    // xyz to the sun, w cos of its angular radius
} params;

// Running mean and sum of squared deviations of each pixel's samples (Welford).
struct Accum {
    vec4 mean;
    vec4 m2;
};

layout(set = 0, binding = 7, std430) buffer Accumulation {
    Accum accum[];
};

// Rays traced by the run so far (the host zeroes it before each run): rays/s.
layout(set = 0, binding = 8, std430) buffer RayCount {
    uint rays_traced;
};

uint rays = 0u;  // this invocation's rays

layout(push_constant) uniform Push {
    uint sample_index;  // this dispatch's sample within the run
    uint row0;          // first image row of this dispatch
} pc;

#define ENV_NONE 0u
#define ENV_CONSTANT 1u
#define ENV_SKY 2u

// Radiance arriving from direction d from the environment (the analytic sky's formula is
// vkrender.scene.environment's, as environment_source.comp evaluates it).
vec3 environment(vec3 d) {
    if (params.options.x == ENV_CONSTANT) {
        return params.env_radiance.rgb;
    }
    if (params.options.x == ENV_SKY) {
        vec3 L = d.y >= 0.0 ? mix(params.horizon.rgb, params.zenith.rgb, sqrt(d.y))
                            : mix(params.horizon.rgb, params.ground.rgb, sqrt(-d.y));
        return dot(d, params.sun_dir_cos.xyz) >= params.sun_dir_cos.w ? L + params.sun.rgb : L;
    }
    return vec3(0.0);
}

float luminance(vec3 c) {
    return dot(c, vec3(0.2126, 0.7152, 0.0722));
}

bool is_ggx(int model) {
    return model == BRDF_GGX || model == BRDF_GGX_ANISOTROPIC || model == BRDF_METALLIC_ROUGHNESS;
}

// The GGX roughnesses (α_t, α_b) of a material of a GGX model.
vec2 material_alpha(Material m) {
    int model = int(m.params.z);
    return model == BRDF_GGX_ANISOTROPIC ? ggx_alpha_anisotropic(m.params.x, m.params.w)
                                         : vec2(ggx_alpha(m.params.x));
}

// Probability of sampling the specular lobe instead of the cosine: the parts' weights at v.
float specular_probability(Material m, float nv) {
    int model = int(m.params.z);
    if (model == BRDF_LAMBERT) {
        return 0.0;
    }
    vec3 f0 = model == BRDF_METALLIC_ROUGHNESS ? mix(vec3(0.04), m.albedo.rgb, m.params.y)
                                               : m.f0_shininess.rgb;
    float ws = model == BRDF_PHONG || model == BRDF_BLINN_PHONG
        ? luminance(f0) : luminance(F_schlick(f0, nv));
    float wd = luminance(material_kd(m));
    if (ws <= 0.0) {
        return 0.0;
    }
    return wd <= 0.0 ? 1.0 : clamp(ws / (ws + wd), 0.1, 0.9);
}

// Density of the specular lobe's sampler for l.
float pdf_specular(Material m, mat3 frame, vec3 v, vec3 l) {
    int model = int(m.params.z);
    if (is_ggx(model)) {
        return pdf_ggx_vndf(frame, v, material_alpha(m), l);
    }
    if (model == BRDF_PHONG) {
        return pdf_phong(frame[2], v, m.f0_shininess.w, l);
    }
    return pdf_blinn_phong(frame[2], v, m.f0_shininess.w, l);
}

// The material's sampling density for l: the mixture of cosine and specular lobe.
float pdf_material(Material m, mat3 frame, vec3 v, vec3 l, float p_spec) {
    float p = (1.0 - p_spec) * pdf_cosine(frame[2], l);
    return p_spec > 0.0 ? p + p_spec * pdf_specular(m, frame, v, l) : p;
}

vec3 sample_material(Material m, mat3 frame, vec3 v, float p_spec, inout uint rng) {
    float pick = rng_next(rng);
    vec2 u = vec2(rng_next(rng), rng_next(rng));
    if (pick >= p_spec) {
        return sample_cosine(frame[2], u);
    }
    int model = int(m.params.z);
    if (is_ggx(model)) {
        return sample_ggx_vndf(frame, v, material_alpha(m), u);
    }
    if (model == BRDF_PHONG) {
        return sample_phong(frame[2], v, m.f0_shininess.w, u);
    }
    return sample_blinn_phong(frame[2], v, m.f0_shininess.w, u);
}

// Whether anything lies between x and x + l·dist.
bool occluded(vec3 x, vec3 l, float dist) {
    uint tri;
    rays++;
    return trace_bvh(make_ray(x, l), dist, true, tri).w > 0.0;
}

// Direct light from the punctual lights at x: every light when there are at most
// options.z of them, else one picked uniformly (weighted by the count). The light's
// direction and falloff are taken at x itself and only the shadow ray starts at the offset
// point xo (evaluated at xo, a light would come out nearer: 0.02-0.05 % brighter on the
// default scene).
vec3 punctual_light(vec3 x, vec3 xo, vec3 n, vec3 ng, vec3 t, vec3 v, Material m,
                    inout uint rng) {
    uint count = params.counts.y;
    if (count == 0u) {
        return vec3(0.0);
    }
    bool all_lights = count <= params.options.z;
    uint first = all_lights ? 0u : min(uint(rng_next(rng) * float(count)), count - 1u);
    uint last = all_lights ? count : first + 1u;
    float weight = all_lights ? 1.0 : float(count);
    vec3 L = vec3(0.0);
    for (uint i = first; i < last; ++i) {
        Light light = path_lights[i];
        LightSample ls = sample_light(light, x);
        float nl = dot(n, ls.l);
        float peak = max(ls.radiance.r, max(ls.radiance.g, ls.radiance.b));
        if (nl <= 0.0 || dot(ng, ls.l) <= 0.0 || peak <= 0.0) {
            continue;
        }
        bool directional = int(light.position_type.w) == LIGHT_DIRECTIONAL;
        vec3 to_light = light.position_type.xyz - xo;
        float dist = directional ? BVH_FAR : length(to_light);
        if (occluded(xo, directional ? ls.l : to_light / dist, dist)) {
            continue;
        }
        L += material_brdf(m, n, t, ls.l, v) * (nl * PI) * ls.radiance;
    }
    return L * weight;
}

// One area-light sample: a triangle by power, a point on it by area; MIS against the BRDF.
// Geometry at x, the shadow ray from the offset point xo (as punctual_light).
vec3 area_light(vec3 x, vec3 xo, vec3 n, vec3 ng, mat3 frame, vec3 t, vec3 v, Material m,
                float p_spec, inout uint rng) {
    uint count = params.counts.z;
    if (count == 0u) {
        return vec3(0.0);
    }
    float u = rng_next(rng);
    uint lo = 0u, hi = count - 1u;
    while (lo < hi) {  // the first entry whose cdf exceeds u
        uint mid = (lo + hi) >> 1u;
        if (emitters[mid].cdf > u) {
            hi = mid;
        } else {
            lo = mid + 1u;
        }
    }
    uint tri = emitters[lo].triangle;
    vec3 b = sample_triangle(vec2(rng_next(rng), rng_next(rng)));
    BvhTriangle T = bvh_triangles[tri];
    vec3 p = b.x * T.v0.xyz + b.y * T.v1.xyz + b.z * T.v2.xyz;
    vec3 nl_geo = normalize(cross(T.v1.xyz - T.v0.xyz, T.v2.xyz - T.v0.xyz));
    vec3 d = p - x;
    float dist2 = dot(d, d);
    float dist = sqrt(dist2);
    vec3 l = d / dist;
    float cos_light = -dot(nl_geo, l);
    float nl = dot(n, l);
    if (cos_light <= 0.0 || nl <= 0.0 || dot(ng, l) <= 0.0) {
        return vec3(0.0);
    }
    vec3 to_p = p - xo;
    float dist_o = length(to_p);
    if (occluded(xo, to_p / dist_o, dist_o * (1.0 - 1e-4))) {
        return vec3(0.0);
    }
    float pdf_light = shading[tri].n1.w * dist2 / cos_light;
    uint inst = uint(shading[tri].n0.w);
    vec3 Le = path_instances[inst].emission.rgb;
    float w = mis_power(pdf_light, pdf_material(m, frame, v, l, p_spec));
    return material_brdf(m, n, t, l, v) * nl * Le * (w / pdf_light);
}

// The offset point of x on the side of ng, against self-intersection.
vec3 offset_point(vec3 x, vec3 ng) {
    float scale = 1.0 + max(abs(x.x), max(abs(x.y), abs(x.z)));
    return x + ng * (2e-4 * scale);
}

vec3 trace_path(vec3 o, vec3 d, inout uint rng) {
    vec3 L = vec3(0.0);
    vec3 beta = vec3(1.0);
    float prev_pdf = 0.0;  // the BRDF density of the last bounce (0: camera ray)
    uint bounces = params.counts.x;
    for (uint depth = 0u; depth <= bounces; ++depth) {
        uint tri;
        rays++;
        vec4 hit = trace_bvh(make_ray(o, d), BVH_FAR, false, tri);
        if (hit.w < 0.0) {
            if (depth == 0u) {
                bool env_bg = params.options.x != ENV_NONE && params.options.y != 0u;
                L += env_bg ? environment(d) : params.background.rgb;
            } else {
                L += beta * environment(d);
            }
            break;
        }
        BvhTriangle T = bvh_triangles[tri];
        TriangleShading S = shading[tri];
        uint inst = uint(S.n0.w);
        Material m = path_instances[inst].material;
        vec3 x = o + d * hit.w;
        vec3 ng = normalize(cross(T.v1.xyz - T.v0.xyz, T.v2.xyz - T.v0.xyz));
        vec3 emission = path_instances[inst].emission.rgb;
        float cos_out = -dot(ng, d);
        if (cos_out > 0.0 && max(emission.r, max(emission.g, emission.b)) > 0.0) {
            float w = 1.0;
            if (prev_pdf > 0.0) {
                float pdf_light = S.n1.w * hit.w * hit.w / cos_out;
                w = mis_power(prev_pdf, pdf_light);
            }
            L += beta * emission * w;
        }
        if (depth == bounces) {
            break;
        }
        vec3 n = normalize(hit.x * S.n0.xyz + hit.y * S.n1.xyz + hit.z * S.n2.xyz);
        if (cos_out < 0.0) {  // the back of a surface: shade the side the ray sees
            ng = -ng;
            n = -n;
        }
        vec3 v = -d;
        if (dot(n, v) <= 0.0) {  // interpolated normal facing away: use the face's
            n = ng;
        }
        bool anisotropic = int(m.params.z) == BRDF_GGX_ANISOTROPIC;
        vec3 t = anisotropic ? tangent_from_normal(n) : n;
        mat3 frame = anisotropic ? tangent_frame(n, t) : frame_around(n);
        float p_spec = specular_probability(m, dot(n, v));
        vec3 xo = offset_point(x, ng);
        L += beta * (punctual_light(x, xo, n, ng, t, v, m, rng)
                     + area_light(x, xo, n, ng, frame, t, v, m, p_spec, rng));
        vec3 l = sample_material(m, frame, v, p_spec, rng);
        float nl = dot(n, l);
        float pdf = pdf_material(m, frame, v, l, p_spec);
        if (nl <= 0.0 || dot(ng, l) <= 0.0 || pdf <= 0.0) {
            break;
        }
        beta *= material_brdf(m, n, t, l, v) * (nl / pdf);
        prev_pdf = pdf;
        if (depth + 1u >= params.counts.w) {  // Russian roulette
            float q = min(max(beta.r, max(beta.g, beta.b)), 0.95);
            if (rng_next(rng) >= q) {
                break;
            }
            beta /= q;
        }
        o = xo;
        d = l;
    }
    return L;
}

void main() {
    uvec2 size = params.size_seed.xy;
    uvec2 p = uvec2(gl_GlobalInvocationID.x, gl_GlobalInvocationID.y + pc.row0);
    if (p.x >= size.x || p.y >= size.y) {
        return;
    }
    uint pixel = p.y * size.x + p.x;
    uint index = params.size_seed.w + pc.sample_index;
    uint rng = rng_seed(params.size_seed.z, pixel, index);
    // A point in the pixel, uniform (a box filter): NDC y points down, as the raster's.
    vec2 ndc = (vec2(p) + vec2(rng_next(rng), rng_next(rng))) / vec2(size) * 2.0 - 1.0;
    vec4 near = params.inv_view_proj * vec4(ndc, 0.0, 1.0);
    vec4 far = params.inv_view_proj * vec4(ndc, 1.0, 1.0);
    vec3 o = near.xyz / near.w;
    vec3 d = normalize(far.xyz / far.w - o);
    vec3 L = trace_path(o, d, rng);
    if (any(isnan(L)) || any(isinf(L))) {
        L = vec3(0.0);
    }
    Accum a = accum[pixel];
    float k = float(index + 1u);
    vec4 x = vec4(L, 1.0);
    vec4 delta = x - a.mean;
    a.mean += delta / k;
    a.m2 += delta * (x - a.mean);
    accum[pixel] = a;
    atomicAdd(rays_traced, rays);
}
