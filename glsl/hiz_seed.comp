#version 460
#extension GL_GOOGLE_include_directive : require
// Depth pyramid, level 0 (SPEC §7): (min, max) = (d, d) of the depth attachment, read with
// texelFetch (no filtering, no reduction sampler: one op could not give both).
layout(local_size_x = 8, local_size_y = 8) in;
layout(set = 0, binding = 0) uniform sampler2D depth;
layout(set = 0, binding = 1, rg32f) uniform writeonly image2D dst;

void main() {
    ivec2 p = ivec2(gl_GlobalInvocationID.xy);
    if (any(greaterThanEqual(p, imageSize(dst)))) {
        return;
    }
    float d = texelFetch(depth, p, 0).r;
    imageStore(dst, p, vec4(d, d, 0.0, 0.0));
}
