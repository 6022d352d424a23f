#version 460
#extension GL_GOOGLE_include_directive : require
// The surface the AO methods tap, at their resolution: each AO pixel's world position is
// the frame's at the pixel it stands for (lib/ao.glsl's ao_full_pixel), back from the
// depth once here rather than at every tap; w is 1 on a surface, −1 on the sky.
#define AO_WRITES_POSITION
#include "lib/ao.glsl"

layout(local_size_x = 8, local_size_y = 8) in;

void main() {
    ivec2 p = ivec2(gl_GlobalInvocationID.xy);
    if (!ao_inside_low(p)) {
        return;
    }
    ivec2 q = ao_full_pixel(p);
    float d = texelFetch(g_depth, q, 0).r;
    imageStore(ao_out, p, d < 1.0 ? vec4(world_from_depth(q, d), 1.0) : vec4(0.0, 0.0, 0.0, -1.0));
}
