#version 460
#extension GL_GOOGLE_include_directive : require
// The fragment stage of the hatching pass. build.rs compiles it twice (its shader
// table), with HATCH_COVERAGE 0 or 1: brute force (every seed of every layer) or
// coverage (only the seeds the coverage texture lists at the pixel's seed-space
// position; bitmask fallback for overflowing texels). Both evaluate seeds in
// ascending ID order with the same function, so they agree.
#include "common.glsl"
#include "pass.glsl"

// The depth test runs before this shader (it writes no depth and never
// discards, so the image is the same): a fragment hidden by the depth pre-pass,
// or a coincident copy of one already drawn, is never shaded, and the precise
// occlusion query that counts the draw's passing fragments counts exactly the
// invocations (gpu::stats).
layout(early_fragment_tests) in;

#include "varyings.glsl"
layout(location = 0) out vec4 out_color;
#if HATCH_OUTLINE
// What the outline pass finds edges in: the unit normal and a positive depth
// quantity affine in screen space on a plane (Camera::surface_depth): 1 / view
// depth (gl_FragCoord.w) through a perspective camera, 1 - z / 2 with z the
// depth buffer's value through an orthographic one (frame.eye.w 0, clip w 1);
// the clear value 0 is the background.
layout(location = OUTLINE_SURFACE_LOCATION) out vec4 out_surface;
#endif

#include "hatching.glsl"

// x mod 2, exact for finite x. `precise`, as every step of the seed-space sum
// below: the compiler may otherwise reassociate the sums across the reductions
// (lavapipe did once a term was added: the plane at 2^20 fell to 37% within 2/255).
vec2 reduce2(vec2 x) {
    precise vec2 r = x - 2.0 * floor(x * 0.5);
    return r;
}

float shade_layer(float c, uint l, vec2 xs, float n, float m, float a) {
    HatchLayer layer = layers[l];
    LayerShade s = layer_shade(layer, n, m, a);
#if HATCH_COVERAGE
    {
        CoverageLayer cov = cov_layers[l];
        uint res = frame.coverage_resolution;
        uvec2 t = uvec2(floor(fract(xs) * float(res))) & uvec2(res - 1u);
        uint texel = t.y * res + t.x;
        uint base = cov.list_offset + texel * list_words;
        uint count = texelFetch(lists, int(base)).x;
        // One loop over the candidates, from the list or, for a texel whose list
        // overflowed, from its bitmask: lavapipe runs every loop body at least
        // once for the whole group, so a second loop would cost a seed per layer.
        bool overflow = count > 2u * (list_words - 1u);
        uint mask_base = cov.mask_offset + texel * cov.words_per_texel;
        uint w = 0u;
        uint bits = overflow ? texelFetch(masks, int(mask_base)).x : 0u;
        // The candidate cap keeps the lowest IDs (Shortcuts; all by default).
        uint listed = min(count, candidate_cap);
        for (uint k = 0u; k < listed; ++k) {
            uint id;
            if (overflow) {
                while (bits == 0u) {
                    ++w;
                    bits = texelFetch(masks, int(mask_base + w)).x;
                }
                id = w * 32u + uint(findLSB(bits));
                bits &= bits - 1u;
            } else {
                id = (texelFetch(lists, int(base + 1u + (k >> 1u))).x >> (16u * (k & 1u))) & 0xFFFFu;
            }
            if (beyond_tone(s, id)) {
                // From the ID of rank 0 on (all IDs when the shift is 0) the
                // ranks ascend with the IDs: no later ID has ink, and a loop exit
                // skips them for real. Below it a later ID of a low rank may.
                if (s.rank_shift == 0u || id >= s.seed_count - s.rank_shift) {
                    break;
                }
                continue;
            }
            c = shade_seed(c, s, id, xs);
        }
    }
#else
    for (uint i = 0u; i < layer.seed_count; ++i) {
        c = shade_seed(c, s, i, xs);
    }
#endif
    return c;
}

void main() {
    // Derivatives first, in uniform control flow.
    vec2 uv = in_uv;
    if (any(isnan(uv)) || any(isinf(uv))) {
        uv = vec2(0.0);
    }
    vec2 duv_dx = dFdxFine(uv);
    vec2 duv_dy = dFdyFine(uv);
#if TANGENT_SIGNED
    // The vertices give the frame's directions (a glTF tangent); its lengths, world
    // units per UV unit, are the triangle's: P is affine in uv on a triangle, so
    // [dP/dx dP/dy] = [dP/du dP/dv] J for the quad's differences, J = [duv_dx duv_dy]
    // (src/scene/mesh/format.rs).
    vec3 tangent_u, tangent_v;
    {
        vec3 dp_dx = dFdxFine(in_world);
        vec3 dp_dy = dFdyFine(in_world);
        float det = cross2(duv_dx, duv_dy);
        float inv = abs(det) > TINY ? 1.0 / det : 0.0;
        vec3 fu = (dp_dx * duv_dy.y - dp_dy * duv_dx.y) * inv;
        vec3 fv = (dp_dy * duv_dx.x - dp_dx * duv_dy.x) * inv;
        tangent_u = in_tangent_u * (length(fu) / max(length(in_tangent_u), TINY));
        tangent_v = in_tangent_v * (length(fv) / max(length(in_tangent_v), TINY));
    }
#else
    vec3 tangent_u = in_tangent_u;
    vec3 tangent_v = in_tangent_v;
#endif
#if HATCH_OUTLINE
    {
        float len = length(in_normal);
        float depth = frame.eye.w == 0.0 ? 1.0 - 0.5 * gl_FragCoord.z : gl_FragCoord.w;
        out_surface = vec4(len > TINY ? in_normal / len : vec3(0.0, 0.0, 1.0), depth);
    }
#endif

    float tone = tone_at(in_normal, in_world, base_color_at(in_color, in_material_uv));
    // Helper lanes (and on lavapipe the lanes outside the triangle in a block)
    // stop here: they must not keep the loops of their group running.
    if (tone <= 0.0 || gl_HelperInvocation) {
        out_color = vec4(1.0);  // paper white: nothing to draw
        return;
    }
    load_modes();
    LevelFrame lf = level_frame(duv_dx, duv_dy, in_world, tangent_u, tangent_v);
    // The calibrated tone: the layers' composite mean ink equals `tone`.
    float warped = warp_tone(tone);
    float c = 1.0;
    // The draw's limit (HatchDraw): its triangles' tone bound reaches no listed
    // layer past it, so the loop would stop there anyway.
    uint listed = min(layer_count, opaque(draw.layer_limit));
    for (uint entry = 0u; entry < listed; ++entry) {
        uint l = (frame.layer_list >> (4u * entry)) & 15u;
        HatchLayer layer = layers[l];
        float a = clamp((warped - layer.tone_range.x) / max(layer.tone_range.y - layer.tone_range.x, TINY), 0.0, 1.0);
        if (a <= 0.0 || c <= stop_brightness) {
            // The list ascends in tone_range.x: no later layer is reached either.
            // A loop exit skips the rest once every lane of the group is out (an
            // `if` would not: lavapipe runs both sides of a branch). A saturated
            // pixel stops too (Shortcuts), at a layer's start only: a test per
            // seed made brute force's uniform seed loop divergent (B64 and C256
            // 10% more rasterizer CPU with the stop off).
            break;
        }
        float level = sanitize_level(level_at(lf, layer.detail_dir));
        float n = floor(level);
        float m = level - n;
        a = layer_drive(l, n, a, m);
        // Seed-space position, reduced mod 2 (exact) so the tile parity survives
        // for the persistence test while the magnitude stays small: the UV plus
        // the triangle's and the frame's origins (double-floats).
        // ldexp scales exactly; each reduction mod 2 is exact; only the two final
        // sums of three values in [0, 2) round.
        int k = -int(n);
        precise vec2 xs = reduce2(ldexp(uv, ivec2(k)));
        xs = reduce2(xs + reduce2(ldexp(in_uv_origin.xy, ivec2(k))) + reduce2(ldexp(in_uv_origin.zw, ivec2(k))));
        precise vec2 origin_hi = reduce2(ldexp(frame.uv_origin.xy, ivec2(k)));
        precise vec2 origin_lo = reduce2(ldexp(frame.uv_origin.zw, ivec2(k)));
        xs = reduce2(xs + origin_hi + origin_lo);
        if (any(isnan(xs)) || any(isinf(xs))) {
            xs = vec2(0.0);  // UVs beyond f32 range at this level
        }
        c = shade_layer(c, l, xs, n, m, a);
    }
    c *= 1.0 - fill_ink(tone);
    out_color = vec4(vec3(c), 1.0);
}
