#version 460
#extension GL_GOOGLE_include_directive : require
// Screen-space ambient occlusion, the classic normal-oriented hemisphere kernel (Crytek,
// Mittring 2007; Bavoil and Sainz 2008, "Screen Space Ambient Occlusion"): `samples`
// points in the hemisphere of the radius about the normal, denser near the surface, rotated
// about the normal by the pixel's place in the 4×4 pattern; a point counts as occluded
// where the depth buffer's surface at its pixel lies in front of it, weighted by the range
// check (a surface far in front of the pixel, beyond the radius, does not occlude). The
// kernel lives in world space, a rotation of view space: the same kernel.
#include "lib/ao.glsl"

layout(local_size_x = 8, local_size_y = 8) in;

// Van der Corput radical inverse in base 2: the Hammersley set's second coordinate.
float radical_inverse(uint i) {
    return float(bitfieldReverse(i)) * 2.3283064365386963e-10;
}

// The visibility of the surface at world point x, seen at low-resolution pixel lp (frame
// pixel p).
float ssao_visibility(ivec2 lp, ivec2 p, vec3 x) {
    vec3 n = ao_normal(p);
    // An orthonormal basis about n (Duff et al. 2017), turned by the pixel's rotation.
    float sz = n.z >= 0.0 ? 1.0 : -1.0;
    float a = -1.0 / (sz + n.z);
    float b = n.x * n.y * a;
    vec3 t0 = vec3(1.0 + sz * n.x * n.x * a, sz * b, -sz * n.x);
    vec3 b0 = vec3(b, sz + n.y * n.y * a, -n.y);
    float turn = 2.0 * AO_PI * (float(ao_pattern(lp)) + 0.5) / 16.0;
    vec3 t = cos(turn) * t0 + sin(turn) * b0;
    vec3 bt = cross(n, t);
    float radius = ao_params.radius;
    float z_p = ao_to_view(x).z;
    float bias = 0.02 * radius;
    int count = ao_params.samples;
    float occlusion = 0.0;
    for (int i = 0; i < count; ++i) {
        // Cosine-weighted directions (Hammersley), lengths mix(0.1, 1, s²) of the radius.
        float u = (float(i) + 0.5) / float(count);
        float phi = 2.0 * AO_PI * radical_inverse(uint(i));
        float r = sqrt(u);
        vec3 dir = t * (r * cos(phi)) + bt * (r * sin(phi)) + n * sqrt(1.0 - u);
        float s = float(i + 1) / float(count);
        vec3 q = x + dir * (radius * mix(0.1, 1.0, s * s));
        float w;
        ivec2 qp = ivec2(floor(ao_pixel(q, w)));
        if (w <= 0.0 || !ao_inside(qp)) {
            continue;
        }
        vec3 world;
        if (!ao_surface_at(qp, world)) {
            continue;
        }
        vec3 surface = ao_to_view(world);
        float z_q = ao_to_view(q).z;
        if (surface.z >= z_q + bias) {  // the visible surface is in front of the point
            occlusion += smoothstep(0.0, 1.0, radius / abs(z_p - surface.z));
        }
    }
    return 1.0 - occlusion / float(count);
}

void main() {
    ivec2 lp = ivec2(gl_GlobalInvocationID.xy);  // the low-resolution pixel written
    if (!ao_inside_low(lp)) {
        return;
    }
    vec4 centre = imageLoad(ao_position, lp);
    if (centre.w >= 0.0) {  // a surface (lib/ao.glsl: surfaces in an if); the sky keeps −1
        centre.w = ssao_visibility(lp, ao_full_pixel(lp), centre.xyz);
    }
    imageStore(ao_out, lp, centre);
}
