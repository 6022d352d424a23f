#version 460
#extension GL_GOOGLE_include_directive : require
// Cube map in one pass, method "geometry" (the lecture's): the geometry shader runs six
// invocations per triangle, invocation i projecting it onto face i and writing gl_Layer = i.
// The face is picked by geometry-shader invocations, not by instance arithmetic, because
// the scene's own instancing already uses gl_InstanceIndex.
#include "lib/cube_views.glsl"

layout(triangles, invocations = 6) in;
layout(triangle_strip, max_vertices = 3) out;

#define VKR_IO in
#define VKR_SUFFIX []
#include "forward_io.glsl"
#undef VKR_IO
#undef VKR_SUFFIX

layout(location = 0) out vec3 out_world;
layout(location = 1) out vec3 out_normal;
layout(location = 2) out vec3 out_gouraud;
layout(location = 3) flat out uint out_instance;
layout(location = 4) flat out vec3 out_flat;

void main() {
    for (int i = 0; i < 3; ++i) {
        gl_Layer = gl_InvocationID;
        gl_Position = cube.face_view_proj[gl_InvocationID] * vec4(io_world[i], 1.0);
        out_world = io_world[i];
        out_normal = io_normal[i];
        out_gouraud = io_gouraud[i];
        out_instance = io_instance[i];
        out_flat = io_flat[i];
        EmitVertex();
    }
    EndPrimitive();
}
