#version 460
#extension GL_GOOGLE_include_directive : require
#include "common.glsl"
#include "pass.glsl"

// Tonal Art Maps (Praun et al. 2001), built from the style's layers
// (src/baseline/tam.rs): the pixel's tone picks the two nearest of the TAM_TONES
// nested hatch images and blends them; mipmapping picks the level. Tone 0 is paper
// white; layer k of the array holds tone (k + 1) / TAM_TONES, whose mean ink is
// that tone. The tile is one UV unit, fixed on the surface: the mesh's UV plus the
// triangle's and the frame's origins, reduced mod 2 (the period divides it), with
// the derivatives of the mesh's own UV (the origins are constant).

#include "varyings.glsl"
layout(location = 0) out vec4 out_color;

#include "lighting.glsl"

vec2 reduce2(vec2 x) {
    precise vec2 r = x - 2.0 * floor(x * 0.5);
    return r;
}

void main() {
    vec2 dx = dFdx(in_uv);
    vec2 dy = dFdy(in_uv);
    precise vec2 uv = reduce2(in_uv);
    uv = reduce2(uv + reduce2(in_uv_origin.xy) + reduce2(in_uv_origin.zw));
    uv = reduce2(uv + reduce2(frame.uv_origin.xy) + reduce2(frame.uv_origin.zw));
    if (any(isnan(uv)) || any(isinf(uv))) {
        uv = vec2(0.0);
    }
    float t = tone_at(in_normal, in_world, base_color_at(in_color, in_material_uv)) * float(TAM_TONES);
    float lo = floor(t);
    float f = t - lo;
    float lo_sample = textureGrad(tam, vec3(uv, max(lo - 1.0, 0.0)), dx, dy).r;
    float hi_sample = textureGrad(tam, vec3(uv, min(lo, float(TAM_TONES) - 1.0)), dx, dy).r;
    float lo_value = lo < 1.0 ? 1.0 : lo_sample;
    float c = lo >= float(TAM_TONES) ? hi_sample : mix(lo_value, hi_sample, f);
    out_color = vec4(vec3(c), 1.0);
}
