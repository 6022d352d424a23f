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

layout(local_size_x = 8, local_size_y = 8) in;
layout(constant_id = SPEC_AOV_Z) const int AOV_Z = -1;
layout(constant_id = SPEC_AOV_NORMALS) const int AOV_NORMALS = -1;
layout(constant_id = SPEC_AOV_IDS) const int AOV_IDS = -1;

layout(set = 0, binding = 0) uniform sampler2D g_depth;
layout(set = 0, binding = 1) uniform sampler2D g_normal;
layout(set = 0, binding = 2) uniform usampler2D g_instance;
// binding 3: the view (lib/view.glsl): near, far, and size.z = 1 for orthographic.
layout(set = 0, binding = 4, std430) readonly buffer SceneIndex { int scene_index[]; };
layout(set = 0, binding = 5, std430) writeonly buffer Aovs { uint words[]; };

// Camera.linearize_depth in a form without cancellation near the far plane: 1 - d is
// exact for d in [0.5, 1], so float32 keeps the depth's own precision.
float view_depth(float d) {
    float n = view.proj.z, f = view.proj.w;
    if (view.size.z != 0u) {
        return n + d * (f - n);
    }
    return n * f / (n + (1.0 - d) * (f - n));
}

void main() {
    ivec2 p = ivec2(gl_GlobalInvocationID.xy);
    ivec2 size = ivec2(view.size.xy);
    if (any(greaterThanEqual(p, size))) {
        return;
    }
    uint i = uint(p.y * size.x + p.x);
    float d = texelFetch(g_depth, p, 0).r;
    bool surface = d < 1.0;
    if (AOV_Z >= 0) {
        words[AOV_Z + i] = floatBitsToUint(surface ? view_depth(d) : 0.0);
    }
    if (AOV_NORMALS >= 0) {
        vec3 n = surface ? oct_decode(texelFetch(g_normal, p, 0).rg) : vec3(0.0);
        uint k = uint(AOV_NORMALS) + 3u * i;
        words[k] = floatBitsToUint(n.x);
        words[k + 1u] = floatBitsToUint(n.y);
        words[k + 2u] = floatBitsToUint(n.z);
    }
    if (AOV_IDS >= 0) {
        int id = surface ? scene_index[texelFetch(g_instance, p, 0).r] : -1;
        words[AOV_IDS + i] = uint(id);
    }
}
