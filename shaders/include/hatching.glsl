// The RPTAM shading of one pixel (docs/method.md sections 3 and 4, the paper's
// Algorithm 1), shared by the brute-force and the coverage variant of hatch.frag and
// mirrored in f64 by src/reference/mod.rs. Needs `frame`, `layers`,
// `seed_table`, `strokes` (and for coverage `cov_layers`, `masks`, `lists`).
#ifndef RPTAM_HATCHING_GLSL
#define RPTAM_HATCHING_GLSL

#include "lighting.glsl"

float cross2(vec2 a, vec2 b) {
    return a.x * b.y - a.y * b.x;
}

// The frame's modes and counts, read once per pixel by `load_modes`. Values that
// steer branches and loops go through `opaque`: lavapipe (Mesa 22.3) specializes a
// fragment shader on the uniform-buffer values its branches and loop bounds test,
// anew at every draw, and its memory grows by megabytes per draw (the soak test
// catches it). A value that also depends on the fragment position is not inlined:
// gl_FragCoord.x is never below -1.
uint opaque(uint x) {
    return gl_FragCoord.x < -1.0 ? 0u : x;
}

float opaque_float(float x) {
    return gl_FragCoord.x < -1.0 ? 0.0 : x;
}

uint layer_count;
uint candidate_cap;     // listed candidates per layer (Shortcuts; all by default)
float stop_brightness;  // a pixel stops at this brightness (Shortcuts; -1: never)
uint lod_mode;
uint list_words;
uint tone_fade_mode;
uint lod_fade_mode;
uint modulate_mode;
float interleave_fraction;
float last_stroke_level;  // the stroke texture's coarsest mip level

void load_modes() {
    layer_count = opaque(frame.layer_count);
    lod_mode = opaque(frame.lod_mode);
    list_words = opaque(frame.coverage_list_words);
    candidate_cap = opaque(frame.candidate_cap);
    stop_brightness = opaque_float(frame.stop_brightness);
    tone_fade_mode = opaque(frame.tone_fade);
    lod_fade_mode = opaque(frame.lod_fade);
    modulate_mode = opaque(frame.modulate);
    interleave_fraction = frame.interleave;
    last_stroke_level = float(textureQueryLevels(strokes) - 1);
}

// The per-pixel part of the level of detail, shared by every layer (only the
// detail direction h differs between layers).
struct LevelFrame {
    vec2 duv_dx;    // the UV Jacobian J = [duv_dx duv_dy] (derivative LOD)
    vec2 duv_dy;
    vec4 cp;        // clip position (analytic LOD)
    vec4 cu;        // clip-space images of the tangents along u and v (w = 0)
    vec4 cv;
    float base;     // the level's h-independent part
};

LevelFrame level_frame(vec2 duv_dx, vec2 duv_dy, vec3 world, vec3 tangent_u, vec3 tangent_v) {
    LevelFrame f;
    f.duv_dx = duv_dx;
    f.duv_dy = duv_dy;
    f.cp = frame.view_proj * vec4(world, 1.0);
    f.cu = frame.view_proj * vec4(tangent_u, 0.0);
    f.cv = frame.view_proj * vec4(tangent_v, 0.0);
    f.base = (lod_mode == LOD_MODE_ANALYTIC ? 0.0 : log2(max(abs(cross2(duv_dx, duv_dy)), TINY)))
        - log2(frame.density);
    return f;
}

// Nesting level M = -log2(G T F) along the detail direction h, where G T is the
// number of viewport pixels per UV unit along h. Computed in the log domain and
// clamped, so no input (zero, huge or singular derivatives) gives NaN or Inf.
// Both modes end in one log2 (lavapipe evaluates both sides of a branch).
float level_at(LevelFrame f, vec2 h) {
    float x;
    if (lod_mode == LOD_MODE_ANALYTIC) {
        // From the tangent frame and the projection: the clip-space image of
        // d = tangent_u h.x + tangent_v h.y (world units per UV unit along h),
        // G T = its length in pixels, and M = -log2(G T) - log2 F.
        vec4 cd = f.cu * h.x + f.cv * h.y;
        vec2 dndc = (cd.xy * f.cp.w - f.cp.xy * cd.w) / max(f.cp.w * f.cp.w, TINY);
        x = length(dndc * 0.5 * frame.viewport);
    } else {
        // From the derivatives: G T = |J^-1 h| = |adj(J) h| / |det J|, so
        // M = log2 |det J| - log2 |adj(J) h| - log2 F.
        x = length(vec2(cross2(h, f.duv_dy), cross2(f.duv_dx, h)));
    }
    return f.base - log2(max(x, TINY));
}

float sanitize_level(float m) {
    // NaN fails both comparisons and lands on the limit.
    return (m >= -frame.level_limit && m <= frame.level_limit) ? m : (m < 0.0 ? -frame.level_limit : frame.level_limit);
}

// How far a seed of batch j is through its transition at x in [0, 1] (a tone
// fraction or a level fraction), its window being [j, j + 1] / slots and
// x_slots = x * slots (`FadeSlots`): the one definition of the fading modes (`Fade`
// in src/gpu/layout/defs.rs), mirrored by `fade_in` in src/reference/mod.rs. The
// smoothstep's (x - lo) / (hi - lo) is x_slots - j, without a division.
float fade_in(uint mode, float j, float x_slots, float x) {
    float t = clamp(x_slots - j, 0.0, 1.0);
    return mode == FADE_SIMULTANEOUS ? x : t * t * (3.0 - 2.0 * t);
}

// Where the seeds of a layer of n seeds make their transitions: in batches of
// consecutive IDs, batch j over [j, j + 1] / slots (`FadeSlots` in
// src/reference/mod.rs). Sequential fading is batches of one over n + 1 slots (the last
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

// The batch of seed i. floor((i + 1/2) / batch) is i / batch exactly for the seed
// counts allowed (at most 1024), without an integer division per seed.
float fade_batch(float inv_batch, uint i) {
    return floor((float(i) + 0.5) * inv_batch);
}

// Entry i of the calibration table (a storage buffer of floats).
float calibration_at(uint i) {
    return calibration[i];
}

// The tone calibration (src/method/calibration.rs): linear interpolation in `count`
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

// The drive of layer l at tone fraction a at nesting level n and level fraction
// m: the fraction at which the layer's mean ink is linear in a at every level
// fraction. After the warp, each layer's entry says where its drive tables start
// and how many there are: one per rank shift n mod N when the tone fade has an
// order (at level n a tone draws another window of seeds, tone_rank), else one
// (`Calibration::drive` in src/method/calibration.rs).
float layer_drive(uint l, float n, float a, float m) {
    uint drives = uint(CALIBRATION_DRIVE_SAMPLES);
    uint levels = uint(CALIBRATION_LEVEL_SAMPLES);
    uint index = 1u + uint(CALIBRATION_TONE_SAMPLES) + 2u * l;
    uint shift = uint(mod(n, calibration_at(index + 1u)));
    uint base = uint(calibration_at(index)) + shift * levels * drives;
    float y = clamp(m, 0.0, 1.0) * float(levels - 1u);
    uint k = min(uint(floor(y)), levels - 2u);
    float fy = y - float(k);
    float lo = calibration_lerp(base + k * drives, drives, a);
    float hi = calibration_lerp(base + (k + 1u) * drives, drives, a);
    return lo + (hi - lo) * fy;
}

// What every seed of one layer shares at one pixel, computed once per layer
// (`layer_shade`) so that the per-seed work (`shade_seed`) has no division, no
// log2 and no table look-up beyond the seed's own record.
struct LayerShade {
    uint seed_offset;
    float tone_inv_batch;  // the tone fade's batches (FadeSlots)
    float tone_x;          // tone fraction a times the tone fade's slots
    float a;
    float lod_inv_batch;   // the level fade's batches
    float lod_x;           // level fraction m times the level fade's slots
    float m;
    uint lod_bits;         // log2 of the seed count (lod_order)
    vec4 rotation;         // R / (stroke size in seed space), row-major
    vec2 size_px;          // stroke size in pixels at full size
    float level_base;      // floor(stroke_lod + 1/2)
    float level_scale;     // 2^-frac(stroke_lod + 1/2)
    float texture_layer;
    uint rank_shift;       // n mod seed_count at nesting level n (tone_rank)
    uint seed_count;
};

LayerShade layer_shade(HatchLayer layer, float n, float m, float a) {
    LayerShade s;
    s.seed_count = layer.seed_count;
    s.rank_shift = uint(mod(n, float(layer.seed_count)));
    s.seed_offset = layer.seed_offset;
    FadeSlots tone = fade_slots(tone_fade_mode, layer.seed_count);
    FadeSlots lod = fade_slots(lod_fade_mode, layer.seed_count);
    s.tone_inv_batch = tone.inv_batch;
    s.tone_x = a * tone.slots;
    s.a = a;
    s.lod_inv_batch = lod.inv_batch;
    s.lod_x = m * lod.slots;
    s.m = m;
    s.lod_bits = uint(findMSB(layer.seed_count));
    vec2 size = exp2(m) * frame.density * layer.stroke_px;
    s.rotation = layer.rotation / vec4(size.x, size.x, size.y, size.y);
    s.size_px = layer.stroke_px;
    float l = layer.stroke_lod + 0.5;
    s.level_base = floor(l);
    s.level_scale = exp2(s.level_base - l);
    s.texture_layer = layer.texture_layer;
    return s;
}

// Seed i's place in the order in which the layer fades (over tone and over the
// level of detail) at nesting level n: (i + n) mod N (`tone_rank` in
// src/method/shading.rs). The sparse level's seed j is the dense level's seed
// j + 1 (docs/method.md section 4, step 5), so ordered by i alone every
// surviving stroke would move to the next tone window at each whole level, and
// the strokes at the tone's edge (and seed 0, which becomes seed N - 1) would
// pop; shifted by the level, a stroke keeps its place.
uint tone_rank(LayerShade s, uint i) {
    uint r = i + s.rank_shift;
    return r >= s.seed_count ? r - s.seed_count : r;
}

// Where a stroke of tone rank r takes its turn in the level-of-detail fade: r's
// bits reversed (`lod_order` in src/method/shading.rs). Ordered by the rank
// itself, the fade took out exactly the strokes the tone draws first, and the
// tone calibration swung the drive over each octave to keep the mean ink,
// switching other strokes through the tone fade while the level changed.
uint lod_order(LayerShade s, uint r) {
    return s.lod_bits == 0u ? 0u : bitfieldReverse(r) >> (32u - s.lod_bits);
}

// True when seed i and every seed of a higher tone rank have no ink at this
// tone: their tone windows start beyond it (the same arithmetic as in
// shade_seed, so such a seed's tone fade is exactly 0). IDs ascend in the
// coverage lists, and so do their ranks from the ID of rank 0 on, so the list
// loop can stop at such a seed there (and skip it below).
bool beyond_tone(LayerShade s, uint i) {
    return tone_fade_mode != FADE_SIMULTANEOUS && fade_batch(s.tone_inv_batch, tone_rank(s, i)) >= s.tone_x;
}

// Ink of one seed, composited onto c (ink is black, so c *= 1 - alpha).
float shade_seed(float c, LayerShade s, uint i, vec2 xs) {
    // One load instead of reconstructing from the bit strings: the table holds
    // exactly seed_position() and seed_survivor() (tests/seeds_gpu.rs).
    vec4 entry = texelFetch(seed_table, int(s.seed_offset + i));
    vec2 delta = xs - entry.xy + 0.5;
    vec2 w = floor(delta);
    vec2 o = delta - w - 0.5;
    bool survives = w - 2.0 * floor(w * 0.5) == entry.zw;  // w mod 2, exact
    uint rank = tone_rank(s, i);
    float tone_f = fade_in(tone_fade_mode, fade_batch(s.tone_inv_batch, rank), s.tone_x, s.a);
    float lod_f = survives ? 1.0 : 1.0 - fade_in(lod_fade_mode, fade_batch(s.lod_inv_batch, lod_order(s, rank)), s.lod_x, s.m);
    float f = tone_f * lod_f;
    // Size modulation scales the stroke by f at full opacity.
    bool by_size = modulate_mode == MODULATE_SIZE;
    float size_f = by_size ? f : 1.0;
    float opacity = by_size ? 1.0 : f;
    vec2 z = vec2(dot(s.rotation.xy, o), dot(s.rotation.zw, o)) / size_f + 0.5;
    // Written so that a NaN coordinate also counts as outside; f = 0 draws nothing.
    if (!(f > 0.0 && all(greaterThanEqual(z, vec2(0.0))) && all(lessThanEqual(z, vec2(1.0))))) {
        return c;
    }
    // Coarse mip levels are not zero at the stroke's border; fade the last half
    // pixel to the border so the stroke ends smoothly (antialiased, and stable
    // under rounding of z).
    vec2 edge_px = min(z, 1.0 - z) * (s.size_px * size_f);
    float border = clamp(2.0 * min(edge_px.x, edge_px.y), 0.0, 1.0);
    // The mip level floor(stroke_lod + 1/2 - log2 size_f) from the exponent of
    // g = size_f 2^-frac(stroke_lod + 1/2) = mant 2^e (mant in [0.5, 1)): floor(-log2 g)
    // is -e, or 1 - e when mant is exactly 1/2. No log2 polynomial per seed.
    int e;
    float mant = frexp(size_f * s.level_scale, e);
    float level = clamp(s.level_base - float(e) + (mant == 0.5 ? 1.0 : 0.0), 0.0, last_stroke_level);
    float ink = opacity * border * textureLod(strokes, vec3(z, s.texture_layer), level).r;
    return c * (1.0 - ink);
}

#endif
