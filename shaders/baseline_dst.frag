#version 460
#extension GL_GOOGLE_include_directive : require
#include "common.glsl"
#include "pass.glsl"

// Dynamic Solid Textures (Benard et al. 2009) in their 2D (UV) form, one hatch
// texture per style layer (src/baseline/dst.rs): four octaves of the layer's
// texture at 2^(i-1) x / 2^floor(log2 z), z the screen-space UV footprint over F,
// weighted s/2, 1/2 - s/6, 1/3 - s/6, 1/6 - s/6 with s = fract(log2 z). Each
// layer's blend is thresholded against its tone threshold (the table calibrated so
// that the mean ink is the tone), with a one-pixel ramp; the layers' inks compose.

#include "varyings.glsl"
layout(location = 0) out vec4 out_color;

#include "lighting.glsl"

vec2 reduce2(vec2 x) {
    precise vec2 r = x - 2.0 * floor(x * 0.5);
    return r;
}

float table_at(int i) {
    return baseline_tone[i / 4][i % 4];
}

// Layer l's threshold at tone t, linear between the table's samples.
float threshold(int l, float t) {
    const int samples = int(DST_TONE_SAMPLES);
    const int per_layer = ((samples + 3) / 4) * 4;
    float x = clamp(t, 0.0, 1.0) * float(samples - 1);
    int i = min(int(floor(x)), samples - 2);
    float f = x - float(i);
    int base = 4 + l * per_layer;
    return mix(table_at(base + i), table_at(base + i + 1), f);
}

void main() {
    vec2 dx = dFdx(in_uv);
    vec2 dy = dFdy(in_uv);
    // UV units per pixel, scaled so that one texture repeat spans 1/F pixels at s = 0.
    float z = max(max(length(dx), length(dy)) / frame.density, TINY);
    float level = clamp(log2(z), -frame.level_limit, frame.level_limit);
    float n = floor(level);
    float s = level - n;
    // The base position mod 2 (the coarsest octave's period): UV and origins, each
    // scaled by 2^-n exactly and reduced.
    int k = -int(n);
    precise vec2 base = reduce2(ldexp(in_uv, ivec2(k)));
    base = reduce2(base + reduce2(ldexp(in_uv_origin.xy, ivec2(k))) + reduce2(ldexp(in_uv_origin.zw, ivec2(k))));
    base = reduce2(base + reduce2(ldexp(frame.uv_origin.xy, ivec2(k))) + reduce2(ldexp(frame.uv_origin.zw, ivec2(k))));
    if (any(isnan(base)) || any(isinf(base))) {
        base = vec2(0.0);
    }
    vec2 gx = ldexp(dx, ivec2(k));
    vec2 gy = ldexp(dy, ivec2(k));
    float w[4] = float[4](s / 2.0, 0.5 - s / 6.0, 1.0 / 3.0 - s / 6.0, 1.0 / 6.0 - s / 6.0);
    float tone = tone_at(in_normal, in_world, base_color_at(in_color, in_material_uv));
    int layers = int(baseline_tone[0].x);
    float c = 1.0;
    for (int l = 0; l < layers; ++l) {
        float ink = 0.0;
        for (int i = 0; i < 4; ++i) {
            float octave = exp2(float(i - 1));
            ink += w[i] * (1.0 - textureGrad(hatch, vec3(fract(base * octave), float(l)), gx * octave, gy * octave).r);
        }
        float th = threshold(l, tone);
        float edge = max(fwidth(ink), 1e-3);
        c *= 1.0 - smoothstep(th - edge, th + edge, ink);
    }
    out_color = vec4(vec3(c), 1.0);
}
