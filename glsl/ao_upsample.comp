#version 460
#extension GL_GOOGLE_include_directive : require
// The frame's visibility image `ao` (what frame.ao reads back) from the blurred
// low-resolution AO: lib/ao_upsample.glsl's depth-aware upsample, the one the deferred
// lighting applies as it shades. The sky is 1. Recorded only when `ao` is read back.
#define VKR_AO_R32F_OUT
#include "lib/ao.glsl"
#include "lib/ao_upsample.glsl"

layout(local_size_x = 8, local_size_y = 8) in;

void main() {
    ivec2 p = ivec2(gl_GlobalInvocationID.xy);
    if (!ao_inside(p)) {
        return;
    }
    float d = texelFetch(g_depth, p, 0).r;
    float ao = 1.0;
    if (d < 1.0) {
        vec3 x = world_from_depth(p, d);
        ao = ao_upsampled(p, x, ao_normal(p), ao_params.downsample, ao_params.radius);
    }
    imageStore(ao_out, p, vec4(ao));
}
