#version 460
#extension GL_GOOGLE_include_directive : require
#include "common.glsl"
#include "pass.glsl"

// Reconstructs every seed of one layer with the shaders' own functions, so tests can
// compare them with the CPU.
layout(local_size_x = SEED_CHECK_WORKGROUP) in;

#include "seeds.glsl"

void main() {
    uint i = gl_GlobalInvocationID.x;
    if (i >= strings.seed_count) {
        return;
    }
    SeedCheckResult r;
    r.window_u = seed_window(strings.u_offset, strings.word_count, i);
    r.window_v = seed_window(strings.v_offset, strings.word_count, i);
    uvec2 s = seed_survivor(strings, i);
    r.survivor = s.x | (s.y << 1u);
    r._pad0 = 0u;
    r.position = seed_position(strings, i);
    r._pad1 = vec2(0.0);
    results[i] = r;
}
