#version 460
#extension GL_GOOGLE_include_directive : require
// Depth pyramid, the direct levels' shortcut (hiz_direct_rows.comp): for every level-0 row,
// the (min, max) of each run of HIZ_ROW_BLOCK depths (the last run may be shorter), into
// the first columns of `rows`. Each depth is read once here, instead of once per direct
// level reading level 0.
#include "lib/hiz.glsl"
layout(local_size_x = 8, local_size_y = 8) in;
layout(set = 0, binding = 0, r32f) uniform readonly image2D base;  // level 0: the depths
layout(set = 0, binding = 1, rg32f) uniform writeonly image2D rows;

void main() {
    ivec2 p = ivec2(gl_GlobalInvocationID.xy);  // (run, level-0 row)
    ivec2 size0 = imageSize(base);
    int x0 = p.x * HIZ_ROW_BLOCK;
    if (x0 >= size0.x || p.y >= size0.y) {
        return;
    }
    float lo = imageLoad(base, ivec2(x0, p.y)).r;
    float hi = lo;
    if (x0 + HIZ_ROW_BLOCK <= size0.x) {
        for (int i = 1; i < HIZ_ROW_BLOCK; i++) {
            float d = imageLoad(base, ivec2(x0 + i, p.y)).r;
            lo = min(lo, d);
            hi = max(hi, d);
        }
    } else {
        for (int x = x0 + 1; x < size0.x; x++) {
            float d = imageLoad(base, ivec2(x, p.y)).r;
            lo = min(lo, d);
            hi = max(hi, d);
        }
    }
    imageStore(rows, p, vec4(lo, hi, 0.0, 0.0));
}
