// Per-view constants: where the camera is and how it projects. They live in a buffer of
// their own (passes/view.py), apart from the scene's, so one frame can draw a scene from
// several views (cube faces, a light's view) without uploading the scene again.
#ifndef VKR_VIEW_GLSL
#define VKR_VIEW_GLSL

layout(set = 0, binding = 3, std140) uniform ViewBlock {
    mat4 view_proj;      // world → Vulkan clip space
    mat4 pixel_to_world; // (pixel x, y, depth, 1) → homogeneous world (lib/deferred.glsl)
    mat4 world_to_view;  // world → view (right-handed, looking down -Z)
    vec4 eye;            // xyz camera position (world)
    vec4 proj;           // x = P[0][0], y = P[1][1] (signed), z = near, w = far
    uvec4 size;          // x, y = viewport size in pixels; z = 1: orthographic projection
} view;

#endif
