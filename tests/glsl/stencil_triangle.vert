#version 460
// Stencil test, vertex stage: the triangle (-1,-1), (1,-1), (-1,1) in NDC at depth 0.5,
// covering the pixels whose centre has x + y < 0 (Vulkan's y points down: the top left).
void main() {
    vec2 p = vec2(gl_VertexIndex == 1 ? 1.0 : -1.0, gl_VertexIndex == 2 ? 1.0 : -1.0);
    gl_Position = vec4(p, 0.5, 1.0);
}
