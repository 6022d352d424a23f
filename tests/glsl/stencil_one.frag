#version 460
// Stencil test, fragment stage: 1.0 wherever the stencil test lets a fragment through.
layout(location = 0) out float out_value;

void main() {
    out_value = 1.0;
}
