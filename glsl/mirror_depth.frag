#version 460
// A planar mirror's stencil pass, step 1 (techniques/mirror.py): the forward pass's depth
// copied into the depth-stencil attachment, so the mirror drawn next is tested against
// everything in front of it.
layout(set = 0, binding = 0) uniform sampler2D scene_depth;

void main() {
    gl_FragDepth = texelFetch(scene_depth, ivec2(gl_FragCoord.xy), 0).r;
}
