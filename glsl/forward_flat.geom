#version 460
#extension GL_GOOGLE_include_directive : require
// Forward pass, flat mode: the whole triangle is lit once, at its center with its face
// normal N = AB × AC (in world space); nothing is interpolated (SPEC §4).
#include "lib/shading.glsl"

layout(triangles) in;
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
    vec3 a = io_world[0], b = io_world[1], c = io_world[2];
    vec3 n = normalize(cross(b - a, c - a));
    vec3 center = (a + b + c) / 3.0;
    uint id = io_instance[0];
    vec3 color = shade(center, n, normalize(view.eye.xyz - center), instance_material(id));
    for (int i = 0; i < 3; ++i) {
        gl_Position = gl_in[i].gl_Position;
        out_world = io_world[i];
        out_normal = n;
        out_gouraud = io_gouraud[i];
        out_instance = id;
        out_flat = color;
        EmitVertex();
    }
    EndPrimitive();
}
