#version 460
#extension GL_GOOGLE_include_directive : require
// Lists the lighting pass's tiles that show any surface (lib/deferred.glsl): one invocation
// per tile scans the tile's depths until it finds one below 1.0 (the cleared far plane) and
// then appends the tile to tile_list, counting it in the indirect dispatch's x. The caller
// zeroes dispatch.x before this pass.
#include "lib/deferred.glsl"

layout(local_size_x = TILES_PER_GROUP) in;

void main() {
    uvec2 tiles = tile_count();
    uint t = gl_GlobalInvocationID.x;
    if (t >= tiles.x * tiles.y) {
        return;
    }
    uvec2 origin = uvec2(t % tiles.x, t / tiles.x) * TILE_EXTENT;
    uvec2 extent = min(TILE_EXTENT, view.size.xy - origin);
    bool surface = false;
    // The loop ends for a group of tiles once each has found a surface (lavapipe leaves a
    // loop when all its lanes have), so only background tiles read all their depths.
    for (uint i = 0u; i < extent.x * extent.y && !surface; ++i) {
        ivec2 p = ivec2(origin + uvec2(i % extent.x, i / extent.x));
        surface = texelFetch(g_depth, p, 0).r < 1.0;
    }
    if (surface) {
        tile_list.tiles[atomicAdd(tile_list.dispatch.x, 1u)] = t;
    }
}
