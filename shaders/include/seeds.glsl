// Reconstruction of seeds from their packed bit strings (docs/method.md section 2).
//
// Bit j of a layer's u (or v) string sits in word j / 32 at bit 31 - j % 32; strings
// shorter than 32 bits are replicated to fill one word, so the packed period P is
// 32 * word_count and rotating by i is rotating the packed words by i mod P.
// Requires a `uint seed_words[]` buffer declared before inclusion.
#ifndef RPTAM_SEEDS_GLSL
#define RPTAM_SEEDS_GLSL

// The 32 bits b(i), b(i+1), ..., b(i+31) of the string at `offset`, MSB first.
uint seed_window(uint offset, uint word_count, uint i) {
    uint j = i % (32u * word_count);
    uint w = j >> 5u;
    uint s = j & 31u;
    uint a = seed_words[offset + w];
    uint b = seed_words[offset + (w + 1u) % word_count];
    return s == 0u ? a : ((a << s) | (b >> (32u - s)));
}

// Seed i as floats: the first 24 bits of its binary fraction, exact in f32 and
// within 2^-24 of the exact coordinate U_i / (2^N - 1).
vec2 seed_position(SeedStrings strings, uint i) {
    uint wu = seed_window(strings.u_offset, strings.word_count, i);
    uint wv = seed_window(strings.v_offset, strings.word_count, i);
    return vec2(float(wu >> 8u), float(wv >> 8u)) * (1.0 / 16777216.0);
}

// The survivor bits (u_{i-1}, v_{i-1}): the instance at integer tile w survives into
// the sparser level iff (w mod 2) equals them (docs/method.md section 4, step 5).
uvec2 seed_survivor(SeedStrings strings, uint i) {
    uint prev = (i + strings.seed_count - 1u) % strings.seed_count;
    return uvec2(seed_window(strings.u_offset, strings.word_count, prev) >> 31u,
                 seed_window(strings.v_offset, strings.word_count, prev) >> 31u);
}

#endif
