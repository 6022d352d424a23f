// The six faces' world → clip matrices of a cube map rendered in one pass
// (vkrender/scene/cubemap.py: face order +X, −X, +Y, −Y, +Z, −Z, Vulkan's face selection).
#ifndef VKR_CUBE_VIEWS_GLSL
#define VKR_CUBE_VIEWS_GLSL

layout(set = 0, binding = 12, std140) uniform CubeViewBlock {
    mat4 face_view_proj[6];
} cube;

#endif
