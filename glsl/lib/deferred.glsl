// The deferred lighting pass's view of the G-buffer: a pixel's world position back from its
// depth (with the view's constants, lib/view.glsl), and the list of tiles to light.
#ifndef VKR_DEFERRED_GLSL
#define VKR_DEFERRED_GLSL

#include "view.glsl"

// The G-buffer's depth (D32F), sampled with a nearest sampler.
layout(set = 0, binding = 7) uniform sampler2D g_depth;

// Lighting works on TILE_WIDTH × TILE_HEIGHT pixel tiles; deferred_tiles.comp (one
// invocation a tile, TILES_PER_GROUP a workgroup) lists the tiles that show any surface, and
// the lighting pass is dispatched indirectly over that list only. Tiles of pure background
// (a third of spheres-1080p) cost nothing but the clear to the background. Tiles are wide:
// a workgroup reads 8 rows of each G-buffer image rather than 16, few enough streams for
// the CPU's prefetchers (spheres-1080p lighting: 16×16 ~63 ms, 32×8 and 64×4 ~56 ms).
#define TILE_WIDTH 32
#define TILE_HEIGHT 8
#define TILES_PER_GROUP 64
layout(set = 0, binding = 11, std430) buffer TileBlock {
    uvec4 dispatch;  // xyz: VkDispatchIndirectCommand (x = tiles listed; y = z = 1)
    uint tiles[];    // tile index ty * tiles_x + tx, in no particular order
} tile_list;

const uvec2 TILE_EXTENT = uvec2(TILE_WIDTH, TILE_HEIGHT);

uvec2 tile_count() {
    return (view.size.xy + TILE_EXTENT - 1u) / TILE_EXTENT;
}

// World position of pixel p (integer coordinates) at depth d. The pixel centre is at NDC
// ((p + 0.5) / size * 2 - 1), as the rasteriser samples it; pixel_to_world folds that map
// into the inverse view-projection, which leaves one division a pixel instead of five.
vec3 world_from_depth(ivec2 p, float d) {
    vec4 w = view.pixel_to_world * vec4(vec2(p), d, 1.0);
    return w.xyz * (1.0 / w.w);
}

// View-space distance along -Z of Vulkan depth d (perspective, depth 0 at near, 1 at far).
float view_distance(float d) {
    float n = view.proj.z, f = view.proj.w;
    return n * f / (f - d * (f - n));
}

#endif
