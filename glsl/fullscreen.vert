#version 460
// One triangle that covers the viewport (vertices 0, 1, 2 → uv (0,0), (2,0), (0,2)): the
// vertex stage of full-screen passes (gpu.passes.FullscreenPass draws three vertices). It
// lies at depth 1, the far plane: a pass that tests it GREATER against an earlier pass's
// depth shades exactly the pixels that pass covered, as the sky keeps its cleared 1.0 (the
// deferred lighting pass); a pass without a depth test ignores the depth (the encode).
void main() {
    vec2 uv = vec2((gl_VertexIndex << 1) & 2, gl_VertexIndex & 2);
    gl_Position = vec4(uv * 2.0 - 1.0, 1.0, 1.0);
}
