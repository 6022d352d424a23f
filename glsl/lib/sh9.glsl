// Real spherical harmonics of bands 0..2 (nine functions), for diffuse image-based
// lighting (Ramamoorthi & Hanrahan 2001, "An Efficient Representation for Irradiance
// Environment Maps"): the environment's radiance projected onto them, each band scaled by
// the clamped-cosine lobe's Â_l / π (1, 2/3, 1/4), gives E(n) / π, the cosine-weighted
// mean radiance over the hemisphere about n, at any normal n.
#ifndef VKR_SH9_GLSL
#define VKR_SH9_GLSL

// Y_00, Y_1-1, Y_10, Y_11, Y_2-2, Y_2-1, Y_20, Y_21, Y_22 at the unit direction d.
void sh9_basis(vec3 d, out float y[9]) {
    y[0] = 0.282094792;
    y[1] = 0.488602512 * d.y;
    y[2] = 0.488602512 * d.z;
    y[3] = 0.488602512 * d.x;
    y[4] = 1.092548431 * d.x * d.y;
    y[5] = 1.092548431 * d.y * d.z;
    y[6] = 0.315391565 * (3.0 * d.z * d.z - 1.0);
    y[7] = 1.092548431 * d.x * d.z;
    y[8] = 0.546274215 * (d.x * d.x - d.y * d.y);
}

// Â_l / π of coefficient k's band l (the cosine lobe's convolution, divided by π).
float sh9_cosine_band(int k) {
    return k == 0 ? 1.0 : (k < 4 ? 2.0 / 3.0 : 0.25);
}

#endif
