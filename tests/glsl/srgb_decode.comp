#version 460
// sRGB test kernel (SPEC §1): samples one row of an _SRGB texture (the sampler decodes to
// linear) and the same bytes through a UNORM texture (no decode), texel centres, nearest.
layout(local_size_x = 64) in;

layout(set = 0, binding = 0) uniform sampler2D srgb_texture;
layout(set = 0, binding = 1) uniform sampler2D unorm_texture;
layout(set = 0, binding = 2, std430) writeonly buffer Decoded {
    vec2 decoded[];  // x: through the _SRGB texture, y: through the UNORM texture
};

void main() {
    uint i = gl_GlobalInvocationID.x;
    int width = textureSize(srgb_texture, 0).x;
    if (i >= uint(width)) {
        return;
    }
    vec2 uv = vec2((float(i) + 0.5) / float(width), 0.5);
    decoded[i] = vec2(texture(srgb_texture, uv).r, texture(unorm_texture, uv).r);
}
