#version 460
#extension GL_GOOGLE_include_directive : require
#include "common.glsl"
#include "pass.glsl"

// Pass 1: one workgroup per (seed, layer) ORs the seed's bit into every texel its
// maximal footprint overlaps, toroidally (periodic instances wrap around the tile).
// The masks must be zeroed before the pass.
layout(local_size_x = COVERAGE_BUILD_WORKGROUP) in;

#include "seeds.glsl"
#include "coverage.glsl"

void main() {
    uint seed = gl_WorkGroupID.x;
    uint l = gl_WorkGroupID.y;
    SeedStrings s = strings[l];
    if (seed >= s.seed_count) {
        return;
    }
    CoverageLayer layer = layers[l];
    vec2 c = seed_position(s, seed);
    float res = float(params.resolution);
    float inv_res = 1.0 / res;
    ivec2 lo;
    ivec2 hi;
    footprint_texel_range(layer, c, res, lo, hi);
    ivec2 size = hi - lo + 1;
    uint count = uint(size.x * size.y);
    int wrap = int(params.resolution) - 1;
    uint bit = 1u << (seed & 31u);
    uint word = seed >> 5u;
    for (uint t = gl_LocalInvocationID.x; t < count; t += COVERAGE_BUILD_WORKGROUP) {
        ivec2 cell = lo + ivec2(int(t) % size.x, int(t) / size.x);
        if (footprint_overlaps_texel(layer, c, cell, inv_res)) {
            uint texel = uint(cell.y & wrap) * params.resolution + uint(cell.x & wrap);
            atomicOr(masks[layer.mask_offset + texel * layer.words_per_texel + word], bit);
        }
    }
}
