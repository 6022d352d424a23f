#version 460
#extension GL_GOOGLE_include_directive : require
// Image-based lighting, step 1: an environment (vkrender.scene.environment) into level 0 of
// its cube map, one invocation a texel, the z workgroup index the face: a constant, the
// analytic sky (gradient above and below the horizon, a sun disc) or an equirectangular
// image sampled along each texel's direction.
#include "lib/brdf.glsl"
#include "lib/cube_texel.glsl"

layout(local_size_x = 8, local_size_y = 8) in;
layout(set = 0, binding = 0) uniform writeonly image2DArray cube;  // level 0, six layers
layout(set = 0, binding = 1) uniform sampler2D equirect;           // SOURCE_EQUIRECT only

// What the source is (kind_size.x; vkrender.gpu_scene.environment reads these ids).
#define SOURCE_CONSTANT 0
#define SOURCE_SKY 1
#define SOURCE_EQUIRECT 2

layout(push_constant) uniform Source {
    ivec4 kind_size;   // x: SOURCE_*; y: face size
    vec4 radiance;     // constant radiance
    vec4 zenith;
    vec4 horizon;
    vec4 ground;
    vec4 sun;          // rgb radiance inside the disc
    vec4 sun_dir_cos;  // xyz unit direction to the sun, w = cos of its angular radius
} pc;

// The equirectangular image's texture coordinate of d: u = (φ + π) / 2π with
// φ = atan2(d.x, −d.z), v = θ / π with θ = acos(d.y) (row 0 looks up).
vec2 equirect_uv(vec3 d) {
    float phi = atan(d.x, -d.z);
    float theta = acos(clamp(d.y, -1.0, 1.0));
    return vec2((phi + PI) / (2.0 * PI), theta / PI);
}

vec3 sky(vec3 d) {
    vec3 L = d.y >= 0.0 ? mix(pc.horizon.rgb, pc.zenith.rgb, sqrt(d.y))
                        : mix(pc.horizon.rgb, pc.ground.rgb, sqrt(-d.y));
    return dot(d, pc.sun_dir_cos.xyz) >= pc.sun_dir_cos.w ? L + pc.sun.rgb : L;
}

void main() {
    int size = pc.kind_size.y;
    ivec2 texel = ivec2(gl_GlobalInvocationID.xy);
    int face = int(gl_GlobalInvocationID.z);
    if (texel.x >= size || texel.y >= size) {
        return;
    }
    vec3 d = cube_texel_direction(texel, face, size);
    vec3 L = pc.radiance.rgb;
    if (pc.kind_size.x == SOURCE_SKY) {
        L = sky(d);
    } else if (pc.kind_size.x == SOURCE_EQUIRECT) {
        L = textureLod(equirect, equirect_uv(d), 0.0).rgb;
    }
    imageStore(cube, ivec3(texel, face), vec4(L, 1.0));
}
