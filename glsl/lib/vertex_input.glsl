// The scene's vertex inputs, as SceneBuffers lays them out (VERTEX_LAYOUT): per vertex
// position, normal and uv (binding 0); per instance (binding 1 over the instance buffer)
// Instance.model and the first three columns of Instance.normal_matrix, which lavapipe
// fetches once per instance instead of gathering them from the storage buffer per vertex.
#ifndef VKR_VERTEX_INPUT_GLSL
#define VKR_VERTEX_INPUT_GLSL

layout(location = 0) in vec3 in_position;
layout(location = 1) in vec3 in_normal;
layout(location = 2) in vec2 in_uv;
layout(location = 3) in mat4 in_model;
layout(location = 7) in vec4 in_normal_matrix[3];

// The world-space position of the vertex.
vec4 world_position() {
    return in_model * vec4(in_position, 1.0);
}

// The world-space unit normal: the normal matrix (M^T)^-1 applied, then renormalised.
vec3 world_normal() {
    mat3 nm = mat3(in_normal_matrix[0].xyz, in_normal_matrix[1].xyz, in_normal_matrix[2].xyz);
    return normalize(nm * in_normal);
}

#endif
