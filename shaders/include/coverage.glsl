// The coverage footprint test (docs/method.md section 5), shared by the build pass and
// mirrored operation for operation in src/reference/coverage.rs. Every intermediate
// is `precise` (no fused multiply-add, no reassociation), so the GPU and the CPU
// mirror round identically and their bitmasks agree exactly.
#ifndef RPTAM_COVERAGE_GLSL
#define RPTAM_COVERAGE_GLSL

// Does the maximal footprint of the seed at `c` overlap texel `cell` (integer texel
// coordinates, possibly outside 0..resolution-1 for the periodic instances)?
// Separating-axis test of the footprint rectangle against the texel square.
bool footprint_overlaps_texel(CoverageLayer layer, vec2 c, ivec2 cell, float inv_res) {
    precise vec2 p = (vec2(cell) + 0.5) * inv_res;
    precise vec2 q = p - c;
    precise float h = 0.5 * inv_res;
    precise float limit_x = layer.aabb_half.x + h;
    precise float limit_y = layer.aabb_half.y + h;
    if (abs(q.x) > limit_x || abs(q.y) > limit_y) {
        return false;
    }
    precise float along = q.x * layer.dir.x + q.y * layer.dir.y;
    precise float across = q.y * layer.dir.x - q.x * layer.dir.y;
    precise float reach = h * (abs(layer.dir.x) + abs(layer.dir.y));
    precise float limit_along = layer.half_size.x + reach;
    precise float limit_across = layer.half_size.y + reach;
    return abs(along) <= limit_along && abs(across) <= limit_across;
}

// The first and last texel (inclusive) of the footprint's bounding box.
void footprint_texel_range(CoverageLayer layer, vec2 c, float res, out ivec2 lo, out ivec2 hi) {
    precise vec2 a = (c - layer.aabb_half) * res;
    precise vec2 b = (c + layer.aabb_half) * res;
    lo = ivec2(floor(a));
    hi = ivec2(floor(b));
}

#endif
