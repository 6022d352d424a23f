// The AOV targets the forward pass writes beside its colour when a one-sample frame asks
// for normals or instance ids (vkrender/techniques/forward.py, AOV_ATTACHMENTS), in the
// G-buffer's encodings, read with the pass's depth by aov_surfaces.comp:
//   location 2 aov_normal    RG16_SNORM  world shading normal, octahedral
//   location 3 aov_instance  R16_UINT    instance record
// Without VKR_AOV, write_aovs is nothing: the colour-only pipelines are unchanged.
#ifndef VKR_AOV_OUTPUTS_GLSL
#define VKR_AOV_OUTPUTS_GLSL

#ifdef VKR_AOV
#include "lib/normals.glsl"

layout(location = 2) out vec2 out_aov_normal;
layout(location = 3) out uint out_aov_instance;

void write_aovs(vec3 n, uint instance) {
    out_aov_normal = oct_encode(n);
    out_aov_instance = instance;
}
#else
#define write_aovs(n, instance)
#endif

#endif
