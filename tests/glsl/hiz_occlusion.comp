#version 460
#extension GL_GOOGLE_include_directive : require
// Test kernel: hiz_is_occluded (lib/hiz.glsl) for a list of pixel rectangles and depths.
#include "lib/hiz.glsl"
layout(local_size_x = 64) in;
layout(set = 0, binding = 0) uniform sampler2D pyramid;
layout(set = 0, binding = 1, std430) readonly buffer Queries {
    vec4 rects[];  // x0, y0, x1, y1 in level-0 pixels
};
layout(set = 0, binding = 2, std430) readonly buffer Depths {
    float depths[];
};
layout(set = 0, binding = 3, std430) writeonly buffer Answers {
    uint occluded[];
};

void main() {
    uint i = gl_GlobalInvocationID.x;
    if (i >= rects.length()) {
        return;
    }
    occluded[i] = hiz_is_occluded(pyramid, rects[i], depths[i]) ? 1u : 0u;
}
