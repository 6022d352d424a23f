#version 460
#extension GL_GOOGLE_include_directive : require
// Forward pass, vertex stage of a planar mirror's reflected view (techniques/mirror.py): as
// forward.vert, and clipped to the mirror's front, gl_ClipDistance = n·x + d on the world
// position (the plane's spec constants), so nothing behind the mirror shows in it.
#include "lib/forward_vertex.glsl"
#include "lib/spec_ids.glsl"

layout(constant_id = SPEC_CLIP_PLANE_X) const float CLIP_PLANE_X = 0.0;
layout(constant_id = SPEC_CLIP_PLANE_Y) const float CLIP_PLANE_Y = 1.0;
layout(constant_id = SPEC_CLIP_PLANE_Z) const float CLIP_PLANE_Z = 0.0;
layout(constant_id = SPEC_CLIP_PLANE_W) const float CLIP_PLANE_W = 0.0;

out float gl_ClipDistance[1];

void main() {
    vec4 world = forward_vertex();
    gl_ClipDistance[0] = dot(vec4(CLIP_PLANE_X, CLIP_PLANE_Y, CLIP_PLANE_Z, CLIP_PLANE_W),
                             vec4(world.xyz, 1.0));
    gl_Position = view.view_proj * world;
}
