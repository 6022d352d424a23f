// The multi-bounce fit of GTAO (Jimenez et al. 2016, §5): light that an occluder would
// block partly reaches the point after bouncing off nearby surfaces of albedo ρ, which
// AO alone (one bounce) ignores. Fitted to ray-traced references of that albedo, per
// channel: a = 2.0404ρ − 0.3324, b = −4.7951ρ + 0.6417, c = 2.7552ρ + 0.6903,
// ao' = max(ao, ((a ao + b) ao + c) ao); ao' = ao at 0 and 1, above it between.
#ifndef VKR_AO_BOUNCE_GLSL
#define VKR_AO_BOUNCE_GLSL

vec3 ao_multi_bounce(float ao, vec3 albedo) {
    vec3 a = 2.0404 * albedo - 0.3324;
    vec3 b = -4.7951 * albedo + 0.6417;
    vec3 c = 2.7552 * albedo + 0.6903;
    return max(vec3(ao), ((ao * a + b) * ao + c) * ao);
}

#endif
