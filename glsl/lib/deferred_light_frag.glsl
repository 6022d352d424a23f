// Deferred lighting (SPEC §6) as one full-screen triangle over the G-buffer, every light
// for every pixel that shows a surface: the pass used unless lights are culled per tile
// (deferred_light.comp). The triangle (fullscreen.vert) lies at depth 1 and is tested
// GREATER against the G-buffer's own depth, a read-only attachment, so sky fragments are
// dropped before the shader runs (lavapipe skips the 4×4 blocks no fragment passes) and
// keep the render pass's clear to the background; the depth already marks the sky with
// 1.0, so no stencil is needed. The stage files deferred_light.frag (display colour only)
// and deferred_light_extras.frag (with VKR_WRITE_EXTRAS: also the linear radiance and the
// light count, when read back) include this body; a specialisation constant could not
// drop the two outputs' declarations, which a one-attachment pass must not have.
#ifndef VKR_DEFERRED_LIGHT_FRAG_GLSL
#define VKR_DEFERRED_LIGHT_FRAG_GLSL

#include "display.glsl"
#include "gbuffer_read.glsl"

layout(location = 0) out vec4 out_color;
#ifdef VKR_WRITE_EXTRAS
layout(location = 1) out vec4 out_linear;
layout(location = 2) out uint out_light_count;
#endif

void main() {
    ivec2 p = ivec2(gl_FragCoord.xy);
    Surface s = gbuffer_surface(p, texelFetch(g_depth, p, 0).r);
    vec3 L = (indirect_occluded() ? shade_surface_occluded(s) : shade(s.x, s.n, s.v, s.m)) + s.e;
    out_color = display_color(L);
#ifdef VKR_WRITE_EXTRAS
    out_linear = vec4(L, 1.0);
    out_light_count = BAKED_LIGHTS > 0 ? uint(BAKED_LIGHTS) : light_count;
#endif
}

#endif
