// Mesh texture coordinates (OpenGL: v up) → Vulkan's (v = 0 the first row of the image):
// the one place the convention is converted, so image files show upright.
#ifndef VKR_TEXTURE_UV_GLSL
#define VKR_TEXTURE_UV_GLSL

vec2 texture_uv(vec2 mesh_uv) {
    return vec2(mesh_uv.x, 1.0 - mesh_uv.y);
}

#endif
