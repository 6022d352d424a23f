#version 460
#extension GL_GOOGLE_include_directive : require
// Two-phase occlusion culling (after niagara): the early phase drew the instances visible
// last frame; this pass tests every instance's bounding sphere against the pyramid of that
// depth, from the current view, and writes the late phase's list (visible now, not drawn
// early) and the next frame's early list (visible now). An instance no list draws is hidden
// behind what the early phase drew, so the frame's image is the unculled one.
#include "lib/hiz.glsl"
#include "lib/view.glsl"
layout(local_size_x = 64) in;

struct DrawCommand {  // VkDrawIndexedIndirectCommand
    uint index_count;
    uint instance_count;
    uint first_index;
    int vertex_offset;
    uint first_instance;
};

layout(set = 0, binding = 0) uniform sampler2D pyramid;
layout(set = 0, binding = 1, std430) readonly buffer Bounds {
    vec4 spheres[];  // world-space centre, radius
};
layout(set = 0, binding = 2, std430) buffer EarlyDraws {
    DrawCommand early[];
};
layout(set = 0, binding = 4, std430) writeonly buffer LateDraws {
    DrawCommand late[];
};
layout(set = 0, binding = 5, std430) buffer Counts {
    uint early_count;   // drawn by the early phase
    uint late_count;    // drawn by the late phase
    uint culled_count;  // drawn by neither
    uint pad;
};

// Whether any of the sphere may show, conservatively: its world-space bounding box is
// projected (a box corner at or behind the near plane: visible); the rectangle of the
// corners, widened by a pixel, and the nearest corner depth, lowered by a few ulps, go to
// the pyramid test.
bool sphere_visible(vec4 sphere) {
    vec2 size = vec2(view.size.xy);
    vec2 lo = vec2(1e30), hi = vec2(-1e30);
    float nearest = 1.0;
    for (int c = 0; c < 8; c++) {
        vec3 side = vec3((c & 1) != 0 ? 1.0 : -1.0, (c & 2) != 0 ? 1.0 : -1.0,
                         (c & 4) != 0 ? 1.0 : -1.0);
        vec3 corner = sphere.xyz + sphere.w * side;
        vec4 clip = view.view_proj * vec4(corner, 1.0);
        if (clip.w <= view.proj.z) {
            return true;
        }
        vec3 ndc = clip.xyz / clip.w;
        lo = min(lo, ndc.xy);
        hi = max(hi, ndc.xy);
        nearest = min(nearest, ndc.z);
    }
    vec4 rect = vec4((lo * 0.5 + 0.5) * size - 1.0, (hi * 0.5 + 0.5) * size + 1.0);
    return !hiz_is_occluded(pyramid, rect, nearest - 4e-6);
}

void main() {
    uint i = gl_GlobalInvocationID.x;
    if (i >= spheres.length()) {
        return;
    }
    bool drawn_early = early[i].instance_count != 0u;
    bool visible = sphere_visible(spheres[i]);
    early[i].instance_count = visible ? 1u : 0u;
    late[i].instance_count = visible && !drawn_early ? 1u : 0u;
    if (drawn_early) {
        atomicAdd(early_count, 1u);
    } else if (visible) {
        atomicAdd(late_count, 1u);
    } else {
        atomicAdd(culled_count, 1u);
    }
}
