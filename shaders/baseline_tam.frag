#version 460
#extension GL_GOOGLE_include_directive : require
#include "common.glsl"
#include "pass.glsl"

// Tonal Art Maps (Praun et al. 2001): the pixel's tone picks the two nearest of the
// TAM_TONES nested hatch images and blends them; hardware mipmapping picks the level.
// Tone 0 is paper white; layer k of the array holds tone (k + 1) / TAM_TONES.

layout(location = 0) in vec3 in_world;
layout(location = 1) in vec3 in_normal;
layout(location = 2) in vec2 in_uv;
layout(location = 5) in vec4 in_color;
layout(location = 6) in vec3 in_material_uv;
layout(location = 0) out vec4 out_color;

#include "lighting.glsl"

void main() {
    // Sampled in uniform control flow (implicit derivatives choose the mip level).
    vec2 uv = in_uv;
    float t = tone_at(in_normal, in_world, base_color_at(in_color, in_material_uv)) * float(TAM_TONES);
    float lo = floor(t);
    float f = t - lo;
    // Both lookups unconditionally, so the implicit derivatives are defined.
    float lo_sample = texture(tam, vec3(uv, max(lo - 1.0, 0.0))).r;
    float hi_sample = texture(tam, vec3(uv, min(lo, float(TAM_TONES) - 1.0))).r;
    float lo_value = lo < 1.0 ? 1.0 : lo_sample;
    float c = lo >= float(TAM_TONES) ? hi_sample : mix(lo_value, hi_sample, f);
    out_color = vec4(vec3(c), 1.0);
}
