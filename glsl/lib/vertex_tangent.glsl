// The tangent vertex attribute of textured scenes (SceneBuffers' VERTEX_LAYOUT_TEXTURED:
// after position, normal, uv), for tangent-space normal mapping.
#ifndef VKR_VERTEX_TANGENT_GLSL
#define VKR_VERTEX_TANGENT_GLSL

layout(location = 11) in vec4 in_tangent;  // xyz object-space tangent (+u), w = handedness

// The world-space tangent: tangents transform with the model matrix (they lie in the
// surface), not with the normal matrix; w is kept.
vec4 world_tangent(mat4 model) {
    return vec4(mat3(model) * in_tangent.xyz, in_tangent.w);
}

#endif
