// The scene as the passes see it: per-frame constants, instances and lights.
// Binding numbers are written here only; the Python side reads them from the SPIR-V.
#ifndef VKR_SCENE_GLSL
#define VKR_SCENE_GLSL

#include "lights.glsl"
#include "material.glsl"
#include "view.glsl"

struct Instance {
    mat4 model;          // object → world
    mat4 normal_matrix;  // (M^T)^-1 of the model's upper 3×3, in a mat4 for alignment
    Material material;
};

// The scene's constants for the frame (the camera's are in lib/view.glsl).
layout(set = 0, binding = 0, std140) uniform FrameBlock {
    vec4 ambient;        // rgb ambient level: ambient term = k_d * ambient
    vec4 background;     // rgb background radiance (linear)
} frame;

// How many lights the light buffer holds: the bound of every light loop that reads it. A
// storage buffer of its own: lavapipe (Mesa 22.3) "inlines" a uniform-buffer value that
// bounds a loop into a new shader variant at every draw and dispatch and never frees it
// (~0.5 MB of host memory a frame). The frame's other constants stay in a uniform buffer,
// which lavapipe reads faster per pixel (spheres-1080p deferred lighting: 60 ms with them
// there, 75 with the whole block in a storage buffer).
layout(set = 0, binding = 14, std430) readonly buffer LightCountBlock {
    uint light_count;
};

layout(set = 0, binding = 1, std430) readonly buffer InstanceBlock {
    Instance instances[];
};

// The material of instance i: the shared one with i's albedo when the pipeline has it
// (SHARED_MATERIAL, lib/material.glsl), else the instance buffer's record.
Material instance_material(uint i) {
    if (SHARED_MATERIAL == 1) {
        return shared_material(instances[i].material.albedo.rgb);
    }
    return instances[i].material;
}

// A uniform buffer, not a storage buffer: lavapipe's light loop runs ~25% faster from
// one. 64 KiB (its maxUniformBufferRange) bounds a scene to MAX_LIGHTS lights.
#define MAX_LIGHTS 1024
layout(set = 0, binding = 2, std140) uniform LightBlock {
    Light lights[MAX_LIGHTS];
};

#endif
