#version 460
#extension GL_GOOGLE_include_directive : require
// The AOVs of a frame's surfaces (vkrender/techniques/aovs.py), written in one pass straight
// into the host-visible buffer the host copies them from (no image copy, no decode there):
//   z_depth       float  view-axis depth in scene units from Vulkan depth, 0 where none
//   normals       3 float unit world normal decoded from the octahedral target, 0 where none
//   instance_ids  int    the instance record's place in scene.instances, -1 where none
// Each at its word offset in `words` (a specialisation constant; -1 leaves it out). The
// targets are one-sample: the G-buffer's, or the forward pass's depth and AOV targets.
#include "lib/normals.glsl"
#include "lib/spec_ids.glsl"
#include "lib/view.glsl"

// One invocation makes four pixels that follow each other in the image's row-major order
// (quad q: pixels 4q .. 4q + 3), so it stores whole uvec4s: lavapipe stores each word of a
// lane on its own, and four words at once cost about what one does. Each AOV's region of
// `words` starts on a uvec4 and holds whole quads (the host reads the first w h pixels).
layout(local_size_x = 64, local_size_y = 1) in;
layout(constant_id = SPEC_AOV_Z) const int AOV_Z = -1;  // word offsets, multiples of 4
layout(constant_id = SPEC_AOV_NORMALS) const int AOV_NORMALS = -1;
layout(constant_id = SPEC_AOV_IDS) const int AOV_IDS = -1;
layout(constant_id = SPEC_AOV_REMAP) const int AOV_REMAP = 1;  // 0: scene_index[k] = k

layout(set = 0, binding = 0) uniform sampler2D g_depth;
layout(set = 0, binding = 1) uniform sampler2D g_normal;
layout(set = 0, binding = 2) uniform usampler2D g_instance;
// binding 3: the view (lib/view.glsl): near, far, and size.z = 1 for orthographic.
layout(set = 0, binding = 4, std430) readonly buffer SceneIndex { int scene_index[]; };
layout(set = 0, binding = 5, std430) writeonly buffer Aovs { uvec4 words[]; };

// Camera.linearize_depth in a form without cancellation near the far plane: 1 - d is
// exact for d in [0.5, 1], so float32 keeps the depth's own precision.
float view_depth(float d) {
    float n = view.proj.z, f = view.proj.w;
    if (view.size.z != 0u) {
        return n + d * (f - n);
    }
    return n * f / (n + (1.0 - d) * (f - n));
}

// Pixel i of the image (row-major; past the end: the last pixel again, for the padding).
void make_pixel(uint i, out float z, out vec3 n, out uint id) {
    uint width = view.size.x;
    i = min(i, width * view.size.y - 1u);
    ivec2 p = ivec2(i % width, i / width);
    float d = texelFetch(g_depth, p, 0).r;
    bool surface = d < 1.0;
    z = surface ? view_depth(d) : 0.0;
    n = vec3(0.0);
    if (AOV_NORMALS >= 0 && surface) {
        n = oct_decode(texelFetch(g_normal, p, 0).rg);
    }
    id = 0u;
    if (AOV_IDS >= 0) {
        uint record = texelFetch(g_instance, p, 0).r;
        int k = AOV_REMAP != 0 ? scene_index[record] : int(record);
        id = uint(surface ? k : -1);
    }
}

void main() {
    uint q = gl_GlobalInvocationID.y * gl_NumWorkGroups.x * 64u + gl_GlobalInvocationID.x;
    if (4u * q >= view.size.x * view.size.y) {
        return;
    }
    vec4 z;
    vec3 n0, n1, n2, n3;
    uvec4 ids;
    make_pixel(4u * q, z.x, n0, ids.x);  // unrolled: lavapipe indexes vectors slowly
    make_pixel(4u * q + 1u, z.y, n1, ids.y);
    make_pixel(4u * q + 2u, z.z, n2, ids.z);
    make_pixel(4u * q + 3u, z.w, n3, ids.w);
    if (AOV_Z >= 0) {
        words[AOV_Z / 4 + q] = floatBitsToUint(z);
    }
    if (AOV_NORMALS >= 0) {
        uint k = uint(AOV_NORMALS / 4) + 3u * q;
        words[k] = floatBitsToUint(vec4(n0, n1.x));
        words[k + 1u] = floatBitsToUint(vec4(n1.yz, n2.xy));
        words[k + 2u] = floatBitsToUint(vec4(n2.z, n3));
    }
    if (AOV_IDS >= 0) {
        words[AOV_IDS / 4 + q] = ids;
    }
}
