#version 460
#extension GL_GOOGLE_include_directive : require
// The normals AOV (vkrender/techniques/aovs.py): the G-buffer's octahedral normal decoded
// to a unit world-space vector, 0 where the depth shows no surface (it is 1 there), so the
// host copies float32 normals instead of decoding two million texels itself.
#include "lib/normals.glsl"

layout(local_size_x = 8, local_size_y = 8) in;
layout(set = 0, binding = 0) uniform sampler2D g_depth;
layout(set = 0, binding = 1) uniform sampler2D g_normal;
layout(set = 0, binding = 2, rgba32f) uniform writeonly image2D out_normals;

void main() {
    ivec2 p = ivec2(gl_GlobalInvocationID.xy);
    if (any(greaterThanEqual(p, imageSize(out_normals)))) {
        return;
    }
    bool surface = texelFetch(g_depth, p, 0).r < 1.0;
    vec3 n = surface ? oct_decode(texelFetch(g_normal, p, 0).rg) : vec3(0.0);
    imageStore(out_normals, p, vec4(n, 0.0));
}
