#version 460
// One triangle over the whole viewport at depth 1 (the far plane), for passes that shade
// the pixels an earlier pass covered: with depth compare GREATER against that pass's depth
// the sky (cleared to 1.0) fails the test and is never shaded.
void main() {
    vec2 p = vec2((gl_VertexIndex << 1) & 2, gl_VertexIndex & 2) * 2.0 - 1.0;
    gl_Position = vec4(p, 1.0, 1.0);
}
