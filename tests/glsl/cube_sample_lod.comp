#version 460
// Cube-map test kernel: textureLod(samplerCube, direction, lod) for each (direction, lod)
// of a buffer (xyz, w), so a test can read any level of a cube at any direction.
layout(local_size_x = 64) in;
layout(set = 0, binding = 0) uniform samplerCube cube_map;
layout(set = 0, binding = 1, std430) readonly buffer Directions {
    vec4 directions[];
};
layout(set = 0, binding = 2, std430) writeonly buffer Samples {
    vec4 samples[];
};

void main() {
    uint i = gl_GlobalInvocationID.x;
    if (i < uint(directions.length())) {
        samples[i] = textureLod(cube_map, directions[i].xyz, directions[i].w);
    }
}
