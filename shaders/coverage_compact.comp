#version 460
#extension GL_GOOGLE_include_directive : require
#include "common.glsl"
#include "pass.glsl"

// Pass 2: compacts each texel's bitmask into an ID list: word 0 holds the count,
// then the IDs in ascending order, two 16-bit IDs per word (low half first). A
// texel with more IDs than fit keeps only its count (> capacity): shading reads its
// bitmask instead, so nothing is dropped. Every list word is written. Gathers
// per-layer statistics into `stats`, which must be zeroed before the pass.
layout(local_size_x = COVERAGE_COMPACT_WORKGROUP, local_size_y = COVERAGE_COMPACT_WORKGROUP) in;

void main() {
    uvec2 xy = gl_GlobalInvocationID.xy;
    uint l = gl_WorkGroupID.z;
    if (xy.x >= params.resolution || xy.y >= params.resolution) {
        return;
    }
    CoverageLayer layer = layers[l];
    uint texel = xy.y * params.resolution + xy.x;
    uint mask_base = layer.mask_offset + texel * layer.words_per_texel;
    uint count = 0u;
    for (uint w = 0u; w < layer.words_per_texel; ++w) {
        count += uint(bitCount(masks[mask_base + w]));
    }
    uint out_base = layer.list_offset + texel * params.list_words;
    uint capacity = 2u * (params.list_words - 1u);
    lists[out_base] = count;
    if (count <= capacity) {
        uint k = 0u;
        uint packed = 0u;
        for (uint w = 0u; w < layer.words_per_texel; ++w) {
            uint bits = masks[mask_base + w];
            while (bits != 0u) {
                uint id = w * 32u + uint(findLSB(bits));
                bits &= bits - 1u;
                if ((k & 1u) == 0u) {
                    packed = id;
                } else {
                    lists[out_base + 1u + (k >> 1u)] = packed | (id << 16u);
                }
                ++k;
            }
        }
        if ((k & 1u) == 1u) {
            lists[out_base + 1u + (k >> 1u)] = packed;
            ++k;
        }
        for (uint j = 1u + (k >> 1u); j < params.list_words; ++j) {
            lists[out_base + j] = 0u;
        }
    } else {
        for (uint j = 1u; j < params.list_words; ++j) {
            lists[out_base + j] = 0u;
        }
        atomicAdd(stats[l].overflow_texels, 1u);
    }
    atomicAdd(stats[l].total_ids, count);
    atomicMax(stats[l].max_ids, count);
    if (count == 0u) {
        atomicAdd(stats[l].empty_texels, 1u);
    }
}
