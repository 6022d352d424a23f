#version 460
// Frame-graph test, compute stage: samples a depth image and stores 1 - d² per texel.
layout(local_size_x = 8, local_size_y = 8) in;
layout(set = 0, binding = 0) uniform sampler2D depth;
layout(set = 0, binding = 1, r32f) uniform writeonly image2D result;

void main() {
    ivec2 p = ivec2(gl_GlobalInvocationID.xy);
    if (any(greaterThanEqual(p, imageSize(result)))) {
        return;
    }
    float d = texelFetch(depth, p, 0).r;
    imageStore(result, p, vec4(1.0 - d * d));
}
