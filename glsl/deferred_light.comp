#version 460
#extension GL_GOOGLE_include_directive : require
// Deferred lighting (SPEC §6) with tiled light culling (beyond the lecture), one 32×8 tile
// per workgroup, over the tiles that deferred_tiles.comp listed (the rest is background,
// cleared): the workgroup first culls the scene's lights against the tile's frustum,
// bounded by the tile's min/max depth, into shared memory, then shades its pixels with the
// surviving lights only. Lights without a range reach everywhere and are never culled.
// Scenes whose lights have no range, and culling "none", take the full-screen fragment
// pass instead (deferred_light.frag): with nothing to cull it is faster.
#include "lib/display.glsl"
#include "lib/gbuffer_read.glsl"
#include "lib/spec_ids.glsl"

#define MAX_TILE_LIGHTS 1024

layout(local_size_x = TILE_WIDTH, local_size_y = TILE_HEIGHT) in;
// 1: also write the linear radiance and the per-pixel light count (when they are read back;
// the two extra images cost ~60 ms a 1080p frame on lavapipe).
layout(constant_id = SPEC_WRITE_EXTRAS) const int WRITE_EXTRAS = 1;

layout(set = 0, binding = 8) uniform writeonly image2D out_color;  // the output format
layout(set = 0, binding = 9, rgba32f) uniform writeonly image2D out_linear;
layout(set = 0, binding = 10, r16ui) uniform writeonly uimage2D out_light_count;

shared uint s_depth_min;
shared uint s_depth_max;
shared uint s_count;
shared uint s_lights[MAX_TILE_LIGHTS];

// Does the sphere (c, r) in view space touch the tile's frustum? Side planes pass through
// the eye; `planes` hold their inward normals. Conservative: may keep a light it need not.
bool sphere_in_tile(vec3 c, float r, vec3 planes[4], float z_near, float z_far) {
    float dist = -c.z;
    if (dist + r < z_near || dist - r > z_far) {
        return false;
    }
    for (int k = 0; k < 4; ++k) {
        if (dot(planes[k], c) < -r) {
            return false;
        }
    }
    return true;
}

// The inward normals of the tile's four side planes, from the projection's scale factors.
void tile_planes(uvec2 tile, out vec3 planes[4]) {
    vec2 lo = vec2(tile * TILE_EXTENT) / vec2(view.size.xy) * 2.0 - 1.0;
    vec2 hi = vec2(min((tile + 1u) * TILE_EXTENT, view.size.xy)) / vec2(view.size.xy)
        * 2.0 - 1.0;
    float px = view.proj.x, py = view.proj.y;
    // A view-space direction (x, y, -1) lands at NDC (px x, py y); the tile edges are the
    // planes through the eye containing those directions.
    vec3 c00 = vec3(lo.x / px, lo.y / py, -1.0);
    vec3 c10 = vec3(hi.x / px, lo.y / py, -1.0);
    vec3 c11 = vec3(hi.x / px, hi.y / py, -1.0);
    vec3 c01 = vec3(lo.x / px, hi.y / py, -1.0);
    vec3 centre = (c00 + c11) * 0.5;
    vec3 corners[4] = vec3[4](c00, c10, c11, c01);
    for (int k = 0; k < 4; ++k) {
        vec3 n = normalize(cross(corners[k], corners[(k + 1) % 4]));
        planes[k] = dot(n, centre) < 0.0 ? -n : n;
    }
}

void write_pixel(ivec2 p, vec3 L, uint light_count) {
    if (WRITE_EXTRAS == 1) {
        imageStore(out_light_count, p, uvec4(light_count));
        imageStore(out_linear, p, vec4(L, 1.0));
    }
    imageStore(out_color, p, display_color(L));
}

void main() {
    uint tile_index = tile_list.tiles[gl_WorkGroupID.x];
    uvec2 tiles = tile_count();
    uvec2 tile = uvec2(tile_index % tiles.x, tile_index / tiles.x);
    uvec2 pixel = tile * TILE_EXTENT + gl_LocalInvocationID.xy;
    ivec2 p = ivec2(pixel);
    bool in_image = all(lessThan(pixel, view.size.xy));
    float depth = in_image ? texelFetch(g_depth, p, 0).r : 1.0;
    bool surface = depth < 1.0;
    uint n_lights = light_count;

    if (gl_LocalInvocationIndex == 0u) {
        s_depth_min = floatBitsToUint(1.0);
        s_depth_max = 0u;
        s_count = 0u;
    }
    barrier();
    if (surface) {
        atomicMin(s_depth_min, floatBitsToUint(depth));
        atomicMax(s_depth_max, floatBitsToUint(depth));
    }
    barrier();
    if (s_depth_max > 0u) {
        vec3 planes[4];
        tile_planes(tile, planes);
        float z_near = view_distance(uintBitsToFloat(s_depth_min));
        float z_far = view_distance(uintBitsToFloat(s_depth_max));
        for (uint i = gl_LocalInvocationIndex; i < n_lights; i += TILE_WIDTH * TILE_HEIGHT) {
            Light light = lights[i];
            float range = light.radiance_range.w;
            bool keep = int(light.position_type.w) == LIGHT_DIRECTIONAL || range <= 0.0;
            if (!keep) {
                vec3 c = (view.world_to_view * vec4(light.position_type.xyz, 1.0)).xyz;
                keep = sphere_in_tile(c, range, planes, z_near, z_far);
            }
            if (keep) {
                uint slot = atomicAdd(s_count, 1u);
                if (slot < MAX_TILE_LIGHTS) {
                    s_lights[slot] = i;
                }
            }
        }
    }
    barrier();
    if (!in_image) {
        return;
    }
    if (!surface) {
        write_pixel(p, frame.background.rgb, 0u);
        return;
    }
    Surface s = gbuffer_surface(p, depth);
    Material m = s.m;
    // The indirect light (ambient, environment) × the occlusion factor where the G-buffer
    // has it and the screen-space AO (lib/gbuffer_read.glsl's shade_surface_occluded).
    vec3 L = (indirect_occluded() ? shade_ambient(m) * (s.ssao * s.ao) : shade_ambient(m)) + s.e;
    // The model branch stays outside the light loops (see lib/shading.glsl).
    bool indirect = s_count <= MAX_TILE_LIGHTS;
    uint evaluated = indirect ? s_count : n_lights;
    if (shade_as_lecture(m)) {
        float nv = dot(s.n, s.v);
        float kn = kn_blinn_phong(m.f0_shininess.w);
        vec3 kd_pi = brdf_lambert(m.albedo.rgb);
        for (uint j = 0u; j < evaluated; ++j) {
            L += shade_light_lecture(lights[indirect ? s_lights[j] : j], s.x, s.n, s.v, nv, kn,
                                     kd_pi, m);
        }
    } else {
        for (uint j = 0u; j < evaluated; ++j) {
            L += shade_light(lights[indirect ? s_lights[j] : j], s.x, s.n, s.v, m);
        }
    }
    if (IBL != 0) {  // the environment last, as lib/shading.glsl's shade() adds it
        L += indirect_occluded() ? surface_ibl(s) : ibl_radiance(s.n, s.v, m);
    }
    write_pixel(p, L, evaluated);
}
