// Directions of cube-map texels, the inverse of the Vulkan specification's face selection
// (§16.5.4; vkrender.scene.cubemap.FACE_TABLE is the same table on the host): texel (x, y)
// of face f, at (s, t) = ((x + ½) / size, (y + ½) / size), looks along
// M + (2s − 1) S + (2t − 1) T for the face's major axis M and its sc, tc axes S, T.
#ifndef VKR_CUBE_TEXEL_GLSL
#define VKR_CUBE_TEXEL_GLSL

// Face order +X, −X, +Y, −Y, +Z, −Z; rows M, S, T.
const vec3 CUBE_AXES[18] = vec3[](
    vec3(1, 0, 0), vec3(0, 0, -1), vec3(0, -1, 0),
    vec3(-1, 0, 0), vec3(0, 0, 1), vec3(0, -1, 0),
    vec3(0, 1, 0), vec3(1, 0, 0), vec3(0, 0, 1),
    vec3(0, -1, 0), vec3(1, 0, 0), vec3(0, 0, -1),
    vec3(0, 0, 1), vec3(1, 0, 0), vec3(0, -1, 0),
    vec3(0, 0, -1), vec3(-1, 0, 0), vec3(0, -1, 0));

// The unit direction through the centre of texel `texel` of face `face` (size² texels).
vec3 cube_texel_direction(ivec2 texel, int face, int size) {
    vec2 c = (vec2(texel) + 0.5) / float(size) * 2.0 - 1.0;
    return normalize(CUBE_AXES[3 * face] + c.x * CUBE_AXES[3 * face + 1]
                     + c.y * CUBE_AXES[3 * face + 2]);
}

// The solid angle of that texel: (2/size)² / (1 + sc² + tc²)^(3/2) (its area on the unit
// cube's face, projected onto the sphere; exact to second order in the texel size).
float cube_texel_solid_angle(ivec2 texel, int size) {
    vec2 c = (vec2(texel) + 0.5) / float(size) * 2.0 - 1.0;
    float r2 = 1.0 + dot(c, c);
    float a = 2.0 / float(size);
    return a * a / (r2 * sqrt(r2));
}

#endif
