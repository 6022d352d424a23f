#version 460
// Shadow cubes, fragment stage: the distance from the light, which the depth test keeps
// for the nearest surface in each direction.
layout(location = 0) in vec3 io_to_light;
layout(location = 0) out float out_distance;

void main() {
    out_distance = length(io_to_light);
}
