#version 460
#extension GL_GOOGLE_include_directive : require
// The water surface (techniques/water.py): a square of side WATER_SIZE at y = WATER_HEIGHT
// centred on (WATER_CENTRE_X, WATER_CENTRE_Z), two triangles made from gl_VertexIndex (no
// vertex buffer), projected with the view's camera.
#include "lib/spec_ids.glsl"
#include "lib/view.glsl"

layout(constant_id = SPEC_WATER_HEIGHT) const float WATER_HEIGHT = 0.0;
layout(constant_id = SPEC_WATER_SIZE) const float WATER_SIZE = 1.0;
layout(constant_id = SPEC_WATER_CENTRE_X) const float WATER_CENTRE_X = 0.0;
layout(constant_id = SPEC_WATER_CENTRE_Z) const float WATER_CENTRE_Z = 0.0;

layout(location = 0) out vec3 io_world;

const vec2 CORNERS[6] = vec2[](vec2(-1, -1), vec2(1, -1), vec2(1, 1),
                               vec2(-1, -1), vec2(1, 1), vec2(-1, 1));

void main() {
    vec2 c = CORNERS[gl_VertexIndex] * (0.5 * WATER_SIZE);
    io_world = vec3(WATER_CENTRE_X + c.x, WATER_HEIGHT, WATER_CENTRE_Z + c.y);
    gl_Position = view.view_proj * vec4(io_world, 1.0);
}
