#version 460
// Frame-graph test, vertex stage: one triangle over the viewport whose depth is a ramp in
// NDC x, z = 0.3 + 0.2 x (no fragment stage: the depth attachment is the only output).
void main() {
    vec2 p = vec2((gl_VertexIndex << 1) & 2, gl_VertexIndex & 2) * 2.0 - 1.0;
    gl_Position = vec4(p, 0.3 + 0.2 * p.x, 1.0);
}
