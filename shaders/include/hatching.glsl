// The RPTAM shading of one pixel (docs/method.md sections 3 and 4, the paper's
// Algorithm 1), shared by the brute-force and the coverage variant of hatch.frag and
// mirrored in f64 by src/reference.rs. Needs `frame`, `layers`, `strings`,
// `seed_table`, `strokes` (and for coverage `cov_layers`, `masks`, `lists`).
#ifndef RPTAM_HATCHING_GLSL
#define RPTAM_HATCHING_GLSL

#include "lighting.glsl"

float cross2(vec2 a, vec2 b) {
    return a.x * b.y - a.y * b.x;
}

// Nesting level M = -log2(G T F) along the detail direction h, where G T is the
// number of viewport pixels per UV unit along h. Computed in the log domain and
// clamped, so no input (zero, huge or singular derivatives) gives NaN or Inf.
float level_from_derivatives(vec2 duv_dx, vec2 duv_dy, vec2 h) {
    // Pixels per UV unit along h = |J^-1 h| with J = [duv_dx duv_dy].
    float det = abs(cross2(duv_dx, duv_dy));
    float len = length(vec2(cross2(h, duv_dy), cross2(duv_dx, h)));
    return log2(max(det, TINY)) - log2(max(len, TINY)) - log2(frame.density);
}

float level_analytic(vec3 world, vec3 tangent_u, vec3 tangent_v, vec2 h) {
    vec3 d = tangent_u * h.x + tangent_v * h.y;       // world units per UV unit along h
    vec4 cp = frame.view_proj * vec4(world, 1.0);
    vec4 cd = frame.view_proj * vec4(d, 0.0);
    vec2 dndc = (cd.xy * cp.w - cp.xy * cd.w) / max(cp.w * cp.w, TINY);
    float gt = length(dndc * 0.5 * frame.viewport);  // pixels per UV unit along h
    return -log2(max(gt, TINY)) - log2(frame.density);
}

float sanitize_level(float m) {
    // NaN fails both comparisons and lands on the limit.
    return (m >= -frame.level_limit && m <= frame.level_limit) ? m : (m < 0.0 ? -frame.level_limit : frame.level_limit);
}

// How far a seed is through its transition at x in [0, 1] (a tone fraction or a
// level fraction), with [lo, hi] its window (`fade_window`): the one definition of
// the fading modes (`Fade` in src/layout/defs.rs), mirrored by `fade_in` in
// src/reference.rs.
float fade_in(uint mode, float lo, float hi, float x) {
    switch (mode) {
    case FADE_SEQUENTIAL:
    case FADE_INTERLEAVED:
        return smoothstep(lo, hi, x);
    case FADE_SIMULTANEOUS:
    default:
        return x;
    }
}

// The frame's modes, read once per pixel by `load_modes`: a storage-buffer load in
// a fragment shader is a loop over the lanes on lavapipe, too dear for every seed.
uint tone_fade_mode;
uint lod_fade_mode;
uint modulate_mode;
float interleave_fraction;

void load_modes() {
    tone_fade_mode = frame.tone_fade;
    lod_fade_mode = frame.lod_fade;
    modulate_mode = frame.modulate;
    interleave_fraction = frame.interleave;
}

// Where the seeds of a layer of n seeds make their transitions: in batches of
// consecutive IDs, batch j over [j, j + 1] / slots (`FadeSlots` in
// src/reference.rs). Sequential fading is batches of one over n + 1 slots (the last
// one empty); interleaved fading puts round(interleave n) strokes in each batch
// over as many slots as batches, so that fraction of the strokes is in transition
// at any moment.
struct FadeSlots {
    float inv_batch;
    float slots;
};

FadeSlots fade_slots(uint mode, uint n) {
    if (mode == FADE_INTERLEAVED) {
        uint batch = clamp(uint(floor(interleave_fraction * float(n) + 0.5)), 1u, n);
        return FadeSlots(1.0 / float(batch), float((n + batch - 1u) / batch));
    }
    return FadeSlots(1.0, float(n + 1u));
}

// The window of seed i. floor((i + 1/2) / batch) is i / batch exactly for the
// seed counts allowed (at most 1024), without an integer division per seed.
vec2 fade_window(FadeSlots s, uint i) {
    float j = floor((float(i) + 0.5) * s.inv_batch);
    return vec2(j / s.slots, (j + 1.0) / s.slots);
}

// Entry i of the calibration table (a uniform buffer of vec4s, std140).
float calibration_at(uint i) {
    return calibration[i >> 2u][i & 3u];
}

// The tone calibration (src/calibration.rs): linear interpolation in `count`
// samples over 0..=1 starting at `base`, as `lerp_table` does on the CPU.
float calibration_lerp(uint base, uint count, float x) {
    float t = clamp(x, 0.0, 1.0) * float(count - 1u);
    uint i = min(uint(floor(t)), count - 2u);
    float f = t - float(i);
    float lo = calibration_at(base + i);
    float hi = calibration_at(base + i + 1u);
    return lo + (hi - lo) * f;
}

// The warped tone t' whose layers' composite mean ink is the target tone. The
// table starts with the tone where the fill starts, then the warp.
float warp_tone(float tone) {
    return calibration_lerp(1u, uint(CALIBRATION_TONE_SAMPLES), tone);
}

// The fill's ink: 0 up to the most ink the strokes reach, then the rest of the
// tone (no fill: it starts at 1).
float fill_ink(float tone) {
    float from = calibration_at(0u);
    return clamp((tone - from) / max(1.0 - from, TINY), 0.0, 1.0);
}

// The drive of layer l at tone fraction a and level fraction m: the fraction at
// which the layer's mean ink is linear in a at every level fraction.
float layer_drive(uint l, float a, float m) {
    uint drives = uint(CALIBRATION_DRIVE_SAMPLES);
    uint levels = uint(CALIBRATION_LEVEL_SAMPLES);
    uint base = 1u + uint(CALIBRATION_TONE_SAMPLES) + l * levels * drives;
    float y = clamp(m, 0.0, 1.0) * float(levels - 1u);
    uint k = min(uint(floor(y)), levels - 2u);
    float fy = y - float(k);
    float lo = calibration_lerp(base + k * drives, drives, a);
    float hi = calibration_lerp(base + (k + 1u) * drives, drives, a);
    return lo + (hi - lo) * fy;
}

// Ink of one seed, composited onto c (ink is black, so c *= 1 - alpha).
float shade_seed(float c, HatchLayer layer, FadeSlots tone_slots, FadeSlots lod_slots, uint i, vec2 xs, float m, float scale, float a) {
    // One load instead of reconstructing from the bit strings: the table holds
    // exactly seed_position() and seed_survivor() (tests/seeds_gpu.rs).
    vec4 entry = seed_table[layer.seed_offset + i];
    vec2 seed = entry.xy;
    vec2 delta = xs - seed + 0.5;
    vec2 w = floor(delta);
    vec2 o = delta - w - 0.5;
    uvec2 survivor = uvec2(entry.zw);
    bool survives = uvec2(mod(w, 2.0)) == survivor;
    vec2 tone_w = fade_window(tone_slots, i);
    vec2 lod_w = fade_window(lod_slots, i);
    float tone_f = fade_in(tone_fade_mode, tone_w.x, tone_w.y, a);
    float lod_f = survives ? 1.0 : 1.0 - fade_in(lod_fade_mode, lod_w.x, lod_w.y, m);
    float f = tone_f * lod_f;
    if (f <= 0.0) {
        return c;
    }
    vec2 size_px = layer.stroke_px;
    float opacity = f;
    float lod = layer.stroke_lod;
    if (modulate_mode == MODULATE_SIZE) {
        size_px *= f;
        opacity = 1.0;
        lod -= log2(f);
    }
    vec2 size = scale * size_px;
    vec2 z = vec2(dot(layer.rotation.xy, o), dot(layer.rotation.zw, o)) / size + 0.5;
    // Written so that a NaN coordinate also counts as outside.
    if (!(all(greaterThanEqual(z, vec2(0.0))) && all(lessThanEqual(z, vec2(1.0))))) {
        return c;
    }
    // Coarse mip levels are not zero at the stroke's border; fade the last half
    // pixel to the border so the stroke ends smoothly (antialiased, and stable
    // under rounding of z).
    vec2 edge_px = min(z, 1.0 - z) * size_px;
    float border = clamp(2.0 * min(edge_px.x, edge_px.y), 0.0, 1.0);
    float level = clamp(floor(lod + 0.5), 0.0, float(textureQueryLevels(strokes) - 1));
    float ink = opacity * border * textureLod(strokes, vec3(z, layer.texture_layer), level).r;
    return c * (1.0 - ink);
}

#endif
