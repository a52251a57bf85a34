#version 460
#extension GL_GOOGLE_include_directive : require
#include "common.glsl"
#include "pass.glsl"

// Dynamic Solid Textures (Benard et al. 2009) in their 2D (UV) form: four octaves of
// a hatch texture at 2^(i-1) x / 2^floor(log2 z), z the screen-space UV footprint,
// weighted s/2, 1/2 - s/6, 1/3 - s/6, 1/6 - s/6 with s = fract(log2 z), and the
// blend thresholded against the tone.

layout(location = 0) in vec3 in_world;
layout(location = 1) in vec3 in_normal;
layout(location = 2) in vec2 in_uv;
layout(location = 5) in vec4 in_color;
layout(location = 6) in vec3 in_material_uv;
layout(location = 0) out vec4 out_color;

#include "lighting.glsl"

void main() {
    vec2 uv = in_uv;
    vec2 dx = dFdx(uv);
    vec2 dy = dFdy(uv);
    // UV units per pixel, scaled so that one texture repeat spans 1/F pixels at s = 0.
    float z = max(max(length(dx), length(dy)) / frame.density, TINY);
    float level = clamp(log2(z), -frame.level_limit, frame.level_limit);
    float n = floor(level);
    float s = level - n;
    vec2 base = ldexp(uv, ivec2(-int(n)));
    vec2 gx = ldexp(dx, ivec2(-int(n)));
    vec2 gy = ldexp(dy, ivec2(-int(n)));
    float w[4] = float[4](s / 2.0, 0.5 - s / 6.0, 1.0 / 3.0 - s / 6.0, 1.0 / 6.0 - s / 6.0);
    float ink = 0.0;
    for (int i = 0; i < 4; ++i) {
        float k = exp2(float(i - 1));
        ink += w[i] * (1.0 - textureGrad(hatch, vec3(fract(base * k), 0.0), gx * k, gy * k).r);
    }
    // The octave blend has less contrast than one octave (the known DST artefact);
    // threshold it against the tone, with a one-pixel ramp.
    float tone = tone_at(in_normal, in_world, base_color_at(in_color, in_material_uv));
    float edge = max(fwidth(ink), 1e-3);
    float covered = smoothstep(1.0 - tone - edge, 1.0 - tone + edge, ink);
    out_color = vec4(vec3(1.0 - covered), 1.0);
}
