// Every specialisation-constant id, in one place. Ids are global: no two constants share
// one, in any stage, so a pipeline can never bind a value to the wrong constant; every
// `layout(constant_id = ...)` in glsl/ names an id from here (tests/gpu/test_layouts.py checks
// both). Python addresses constants by their GLSL names, reflected from the SPIR-V.
#ifndef VKR_SPEC_IDS_GLSL
#define VKR_SPEC_IDS_GLSL

// Pass variants.
#define SPEC_SHADING 0             // forward.vert/.frag: SHADING_* (flat, Gouraud, Phong)
#define SPEC_ENCODE_SRGB 1         // lib/display.glsl: encode sRGB by hand
#define SPEC_TONEMAP 3             // lib/display.glsl: TONEMAP_* (lib/tonemap.glsl)
#define SPEC_EXPOSURE_SCALE 5      // lib/display.glsl: 2^EV, the exposure's factor
#define SPEC_WRITE_EXTRAS 2        // deferred_light.comp: also write linear radiance, counts
#define SPEC_SPD_LEVELS 4          // lib/hiz_spd.glsl: pyramid levels one dispatch writes
#define SPEC_MSAA_SAMPLES 6        // msaa_resolve.frag: samples per pixel it averages
#define SPEC_CLIP_PLANE_X 7        // forward_clipped.vert: the plane (n, d), n·x + d >= 0 kept
#define SPEC_CLIP_PLANE_Y 8
#define SPEC_CLIP_PLANE_Z 9
#define SPEC_CLIP_PLANE_W 10
#define SPEC_MIRROR_TINT_R 11      // mirror_composite.frag: the mirror's tint (linear RGB)
#define SPEC_MIRROR_TINT_G 12
#define SPEC_MIRROR_TINT_B 13
#define SPEC_WATER_HEIGHT 33        // water.vert/.frag: the surface (vkrender/scene/water.py)
#define SPEC_WATER_SIZE 34
#define SPEC_WATER_CENTRE_X 35
#define SPEC_WATER_CENTRE_Z 36
#define SPEC_WATER_IOR 37
#define SPEC_WATER_SCHLICK 38         // 1: Schlick with F0 from the ior, 0: exact Fresnel
#define SPEC_WATER_SIGMA_R 47         // absorption per unit length
#define SPEC_WATER_SIGMA_G 48
#define SPEC_WATER_SIGMA_B 49
#define SPEC_WATER_SCATTER_R 14       // in-scattered radiance
#define SPEC_WATER_SCATTER_G 15
#define SPEC_WATER_SCATTER_B 39

// What a scene uses (SceneBuffers.features).
#define SPEC_BRDF_MODEL_MASK 16    // lib/material.glsl
#define SPEC_LIGHT_FEATURES 17     // lib/lights.glsl
#define SPEC_CONST_SHININESS 18    // lib/brdf.glsl
#define SPEC_BAKED_LIGHTS 19       // lib/baked_lights.glsl
#define SPEC_SHARED_MATERIAL 20    // lib/material.glsl, then the shared material's values:
#define SPEC_SHARED_F0_R 21
#define SPEC_SHARED_F0_G 22
#define SPEC_SHARED_F0_B 23
#define SPEC_SHARED_SHININESS 24
#define SPEC_SHARED_ROUGHNESS 25
#define SPEC_SHARED_METALLIC 26
#define SPEC_SHARED_MODEL 27
#define SPEC_SHARED_ANISOTROPY 28
#define SPEC_MATERIAL_MAPS 29      // lib/material_maps.glsl: the texture maps a scene uses
#define SPEC_TRANSPARENT 30        // forward_textured.frag: the transparent draws' pipeline
#define SPEC_GBUFFER_MAPS 31       // lib/gbuffer_read.glsl: the G-buffer's material targets
#define SPEC_ALPHA_MASK 32         // lib/material_maps.glsl: some material has an alpha cutoff
// (576 and up: past the baked lights' ids, see below.)
#define SPEC_VERTEX_COLORS 576    // lib/vertex_color.glsl: some mesh has vertex colours
#define SPEC_SHADOWS 40            // lib/shadows.glsl: shadow cubes in the scene (0: none)
#define SPEC_SHADOW_SIZE 41        // lib/shadows.glsl: their face size
#define SPEC_SHADOW_PLANES 577    // lib/shadows.glsl: directional shadow planes (0: none)
#define SPEC_SHADOW_CENTER_X 578  // lib/shadows.glsl: the sphere the planes cover
#define SPEC_SHADOW_CENTER_Y 579
#define SPEC_SHADOW_CENTER_Z 580
#define SPEC_SHADOW_RADIUS 581
#define SPEC_AOV_Z 582             // aov_surfaces.comp: word offsets of the AOVs in the
#define SPEC_AOV_NORMALS 583       // host buffer they are written to (-1: not asked)
#define SPEC_AOV_IDS 584
#define SPEC_AOV_REMAP 585          // aov_surfaces.comp: 0 where records are in the scene's order
#define SPEC_IBL 44                // lib/ibl.glsl: image-based lighting (0: no environment)
#define SPEC_IBL_LEVELS 45         // lib/ibl.glsl: levels of the prefiltered specular cube
#define SPEC_HIZ_TAPS_X 592       // hiz_reduce*.comp: texels a texel reduces along x (1-3)
#define SPEC_HIZ_TAPS_Y 593
#define SPEC_AO 46                 // lib/gbuffer_read.glsl: screen-space AO image (0: none)
#define SPEC_AO_DOWNSAMPLE 590    // lib/gbuffer_read.glsl: its resolution divisor
#define SPEC_AO_RADIUS 591        // lib/gbuffer_read.glsl: its radius (the upsample's scale)

// Fog (lib/fog.glsl): on or off, then the medium and its sun (vkrender/scene/fog.py).
#define SPEC_FOG 50
#define SPEC_FOG_DENSITY 51
#define SPEC_FOG_FALLOFF 52
#define SPEC_FOG_HEIGHT 53
#define SPEC_FOG_G 54
#define SPEC_FOG_ALBEDO_R 55
#define SPEC_FOG_ALBEDO_G 56
#define SPEC_FOG_ALBEDO_B 57
#define SPEC_FOG_SUN_X 58
#define SPEC_FOG_SUN_Y 59
#define SPEC_FOG_SUN_Z 60
#define SPEC_FOG_SUN_E_R 61
#define SPEC_FOG_SUN_E_G 62
#define SPEC_FOG_SUN_E_B 63

// Baked lights (lib/baked_lights.glsl): float f of baked light k's Light struct has id
// SPEC_BAKED_LIGHT + SPEC_BAKED_LIGHT_FLOATS * k + f. SPEC_BAKED_LIGHT_FLOATS is the size
// of lib/lights.glsl's Light in floats (a test compares it with the reflected struct): ids
// 64 to 64 + 16 * BAKED_MAX - 1 = 575 are theirs, 576 and up free again.
#define SPEC_BAKED_LIGHT 64
#define SPEC_BAKED_LIGHT_FLOATS 16

#endif
