#version 460
// A planar mirror's stencil pass, step 2 (after mirror_mark.vert): no colour output; its
// visible fragments set the stencil (the pipeline's stencil state does the writing).
void main() {
}
