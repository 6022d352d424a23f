#version 460
// Texture probe (vkrender.textures.sample): textureLod at N texture coordinates, each with
// its own level of detail, through the bound sampler: what a shader reading the texture sees.
layout(local_size_x = 64) in;

layout(set = 0, binding = 0) uniform sampler2D probed;
layout(set = 0, binding = 1, std430) readonly buffer Coords {
    vec4 coords[];  // xy: (u, v) in Vulkan's convention (v = 0 the first row); z: lod
};
layout(set = 0, binding = 2, std430) writeonly buffer Samples {
    vec4 samples[];
};

void main() {
    uint i = gl_GlobalInvocationID.x;
    if (i >= uint(coords.length())) {
        return;
    }
    samples[i] = textureLod(probed, coords[i].xy, coords[i].z);
}
