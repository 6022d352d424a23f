#version 460
#extension GL_GOOGLE_include_directive : require
// The depth the AO methods tap, at their resolution: each low-resolution pixel's depth is
// the frame's at the pixel it stands for (lib/ao.glsl's ao_full_pixel), so a tap's surface
// point is that pixel's exactly. Recorded only at downsample > 1.
#define VKR_AO_R32F_OUT
#include "lib/ao.glsl"

layout(local_size_x = 8, local_size_y = 8) in;

void main() {
    ivec2 p = ivec2(gl_GlobalInvocationID.xy);
    if (ao_inside_low(p)) {
        imageStore(ao_out, p, vec4(texelFetch(g_depth, ao_full_pixel(p), 0).r));
    }
}
