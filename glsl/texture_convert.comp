#version 460
#extension GL_GOOGLE_include_directive : require
// Texture upload (SPEC §5): converts the host's texels, as they were copied into a staging
// buffer (uint8 / uint16 / float16 / float32, 1-4 channels, rows top first), into mip 0 of
// the device image. Integers are unsigned normalised; 1 channel is grey (l, l, l, 1), 2 grey
// and alpha, 3 RGB (alpha 1). `transfer`: TRANSFER_DECODE_SRGB decodes sRGB colour to linear,
// TRANSFER_ENCODE_SRGB encodes linear colour to sRGB (written through a UNORM view of an
// _SRGB image); alpha is never encoded. vkrender.gpu_scene.textures reads the ids below.
#include "lib/color.glsl"

layout(local_size_x = 8, local_size_y = 8) in;

#define HOST_UINT8 0
#define HOST_UINT16 1
#define HOST_FLOAT16 2
#define HOST_FLOAT32 3

#define TRANSFER_NONE 0
#define TRANSFER_DECODE_SRGB 1
#define TRANSFER_ENCODE_SRGB 2

layout(push_constant) uniform Convert {
    int host_type;     // HOST_*
    int channels;      // 1..4
    int transfer;      // TRANSFER_*
    int first_word;    // where the texels start in host_words (an imported array's offset)
} convert;

layout(set = 0, binding = 0, std430) readonly buffer HostTexels {
    uint host_words[];
};
layout(set = 0, binding = 1) uniform writeonly image2D level0;

// Host element e (texel · channels + channel) as a float.
float host_element(uint e) {
    uint first = uint(convert.first_word);
    if (convert.host_type == HOST_UINT8) {
        return float((host_words[first + (e >> 2u)] >> (8u * (e & 3u))) & 0xFFu) / 255.0;
    }
    uint half_word = (host_words[first + (e >> 1u)] >> (16u * (e & 1u))) & 0xFFFFu;
    if (convert.host_type == HOST_UINT16) {
        return float(half_word) / 65535.0;
    }
    if (convert.host_type == HOST_FLOAT16) {
        return unpackHalf2x16(half_word).x;
    }
    return uintBitsToFloat(host_words[first + e]);
}

void main() {
    ivec2 size = imageSize(level0);
    ivec2 p = ivec2(gl_GlobalInvocationID.xy);
    if (any(greaterThanEqual(p, size))) {
        return;
    }
    uint base = uint(p.y * size.x + p.x) * uint(convert.channels);
    vec4 c = vec4(0.0, 0.0, 0.0, 1.0);
    for (int k = 0; k < convert.channels; ++k) {
        c[k] = host_element(base + uint(k));
    }
    if (convert.channels <= 2) {
        c = vec4(c.rrr, convert.channels == 2 ? c.g : 1.0);
    }
    if (convert.transfer == TRANSFER_DECODE_SRGB) {
        c.rgb = srgb_to_linear(c.rgb);
    } else if (convert.transfer == TRANSFER_ENCODE_SRGB) {
        c.rgb = linear_to_srgb(clamp(c.rgb, 0.0, 1.0));
    }
    imageStore(level0, p, c);
}
