#version 460
#extension GL_GOOGLE_include_directive : require
#include "common.glsl"
#include "pass.glsl"

// Each invocation sets one bit: value v sets bit (v & 31) of word (v >> 5) % word_count.
layout(local_size_x = SMOKE_OR_WORKGROUP) in;

void main() {
    uint i = gl_GlobalInvocationID.x;
    if (i >= p.value_count) {
        return;
    }
    uint v = values[i];
    atomicOr(words[(v >> 5) % p.word_count], 1u << (v & 31u));
}
