#version 460
// One triangle that covers the viewport (vertices 0, 1, 2 → uv (0,0), (2,0), (0,2)): the
// vertex stage of full-screen passes (gpu.passes.FullscreenPass draws three vertices).
void main() {
    vec2 uv = vec2((gl_VertexIndex << 1) & 2, gl_VertexIndex & 2);
    gl_Position = vec4(uv * 2.0 - 1.0, 0.0, 1.0);
}
