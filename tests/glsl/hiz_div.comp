#version 460
#extension GL_GOOGLE_include_directive : require
// Test kernel: hiz_div (lib/hiz.glsl), floor(a / b) through a float quotient.
#include "lib/hiz.glsl"
layout(local_size_x = 64) in;
layout(set = 0, binding = 0, std430) readonly buffer Pairs {
    ivec2 pairs[];  // (a, b)
};
layout(set = 0, binding = 1, std430) writeonly buffer Quotients {
    int quotients[];
};

void main() {
    uint i = gl_GlobalInvocationID.x;
    if (i < pairs.length()) {
        quotients[i] = hiz_div(pairs[i].x, pairs[i].y);
    }
}
