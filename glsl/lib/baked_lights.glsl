// Lights compiled into a pipeline (beyond the lecture): a scene's lights as
// specialisation constants instead of uniform-buffer records. lavapipe reads every float of
// a uniform buffer through a bounds-checked scalar load, ~2.6 ms per light at 1080p; a
// constant costs nothing, so a 32-light deferred lighting pass runs ~85 ms faster. The price
// is a pipeline compile whenever the lights change: a scene bakes at most BAKED_MAX lights,
// and only for the lecture model's loop (lib/shading.glsl); BAKED_LIGHTS = 0 reads the
// uniform buffer (vkrender: prepare(..., bake_lights=False)).
//
// A baked light k is one constant per float of the Light struct (lib/lights.glsl), in its
// order: baked_k_0 .. baked_k_15, ids SPEC_BAKED_LIGHT + SPEC_BAKED_LIGHT_FLOATS * k + f
// (lib/spec_ids.glsl). vkrender fills them from LIGHT_DTYPE records, which every pipeline
// checks against the reflected Light; tests check that the constants cover its floats.
#ifndef VKR_BAKED_LIGHTS_GLSL
#define VKR_BAKED_LIGHTS_GLSL

#include "lights.glsl"
#include "spec_ids.glsl"

#define BAKED_MAX 32
layout(constant_id = SPEC_BAKED_LIGHTS) const int BAKED_LIGHTS = 0;

#define VKR_BAKED_DECLARE(i) \
    layout(constant_id = SPEC_BAKED_LIGHT + SPEC_BAKED_LIGHT_FLOATS * i + 0) const float baked_##i##_0 = 0.0; \
    layout(constant_id = SPEC_BAKED_LIGHT + SPEC_BAKED_LIGHT_FLOATS * i + 1) const float baked_##i##_1 = 0.0; \
    layout(constant_id = SPEC_BAKED_LIGHT + SPEC_BAKED_LIGHT_FLOATS * i + 2) const float baked_##i##_2 = 0.0; \
    layout(constant_id = SPEC_BAKED_LIGHT + SPEC_BAKED_LIGHT_FLOATS * i + 3) const float baked_##i##_3 = 0.0; \
    layout(constant_id = SPEC_BAKED_LIGHT + SPEC_BAKED_LIGHT_FLOATS * i + 4) const float baked_##i##_4 = 0.0; \
    layout(constant_id = SPEC_BAKED_LIGHT + SPEC_BAKED_LIGHT_FLOATS * i + 5) const float baked_##i##_5 = 0.0; \
    layout(constant_id = SPEC_BAKED_LIGHT + SPEC_BAKED_LIGHT_FLOATS * i + 6) const float baked_##i##_6 = 0.0; \
    layout(constant_id = SPEC_BAKED_LIGHT + SPEC_BAKED_LIGHT_FLOATS * i + 7) const float baked_##i##_7 = 0.0; \
    layout(constant_id = SPEC_BAKED_LIGHT + SPEC_BAKED_LIGHT_FLOATS * i + 8) const float baked_##i##_8 = 0.0; \
    layout(constant_id = SPEC_BAKED_LIGHT + SPEC_BAKED_LIGHT_FLOATS * i + 9) const float baked_##i##_9 = 0.0; \
    layout(constant_id = SPEC_BAKED_LIGHT + SPEC_BAKED_LIGHT_FLOATS * i + 10) const float baked_##i##_10 = 0.0; \
    layout(constant_id = SPEC_BAKED_LIGHT + SPEC_BAKED_LIGHT_FLOATS * i + 11) const float baked_##i##_11 = 0.0; \
    layout(constant_id = SPEC_BAKED_LIGHT + SPEC_BAKED_LIGHT_FLOATS * i + 12) const float baked_##i##_12 = 0.0; \
    layout(constant_id = SPEC_BAKED_LIGHT + SPEC_BAKED_LIGHT_FLOATS * i + 13) const float baked_##i##_13 = 0.0; \
    layout(constant_id = SPEC_BAKED_LIGHT + SPEC_BAKED_LIGHT_FLOATS * i + 14) const float baked_##i##_14 = 0.0; \
    layout(constant_id = SPEC_BAKED_LIGHT + SPEC_BAKED_LIGHT_FLOATS * i + 15) const float baked_##i##_15 = 0.0;

// S(0) S(1) ... S(BAKED_MAX - 1): one step per baked light, unrolled by the preprocessor so
// every index is a constant and the steps past BAKED_LIGHTS fold away.
#define VKR_BAKED_UNROLL(S) \
    S(0) S(1) S(2) S(3) S(4) S(5) S(6) S(7) \
    S(8) S(9) S(10) S(11) S(12) S(13) S(14) S(15) \
    S(16) S(17) S(18) S(19) S(20) S(21) S(22) S(23) \
    S(24) S(25) S(26) S(27) S(28) S(29) S(30) S(31)

VKR_BAKED_UNROLL(VKR_BAKED_DECLARE)

// baked_light_<i>(): baked light i as a Light.
#define VKR_BAKED_FUNCTION(i) Light baked_light_##i() { \
    return Light(vec4(baked_##i##_0, baked_##i##_1, baked_##i##_2, baked_##i##_3), \
                 vec4(baked_##i##_4, baked_##i##_5, baked_##i##_6, baked_##i##_7), \
                 vec4(baked_##i##_8, baked_##i##_9, baked_##i##_10, baked_##i##_11), \
                 vec4(baked_##i##_12, baked_##i##_13, baked_##i##_14, baked_##i##_15)); }
VKR_BAKED_UNROLL(VKR_BAKED_FUNCTION)

#endif
