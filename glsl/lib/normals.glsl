// Normal encodings for the G-buffer (SPEC §4, §6).
#ifndef VKR_NORMALS_GLSL
#define VKR_NORMALS_GLSL

// Octahedral encoding of a direction into [-1,1]² (Cigolle et al. 2014, "A Survey of
// Efficient Representations for Independent Unit Vectors"): project onto |x|+|y|+|z| = 1,
// fold the lower hemisphere over the diagonals. The projection makes it independent of
// |n|, so n need not be normalised first.
vec2 oct_encode(vec3 n) {
    vec2 p = n.xy * (1.0 / (abs(n.x) + abs(n.y) + abs(n.z)));
    if (n.z < 0.0) {
        p = (1.0 - abs(p.yx)) * vec2(p.x >= 0.0 ? 1.0 : -1.0, p.y >= 0.0 ? 1.0 : -1.0);
    }
    return p;
}

// Inverse of oct_encode, renormalised.
vec3 oct_decode(vec2 e) {
    vec3 n = vec3(e, 1.0 - abs(e.x) - abs(e.y));
    float t = max(-n.z, 0.0);
    n.x += n.x >= 0.0 ? -t : t;
    n.y += n.y >= 0.0 ? -t : t;
    return normalize(n);
}

#endif
