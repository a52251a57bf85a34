// Tone from lighting, shared by the hatching pass and the baselines (TAM, DST,
// floor). Needs `frame` (a HatchFrame).
#ifndef RPTAM_LIGHTING_GLSL
#define RPTAM_LIGHTING_GLSL

const float TINY = 1e-30;

// Ink amount from lighting and the surface's base colour (linear RGB): 0 = paper
// white, 1 = full strokes.
float tone_at(vec3 normal, vec3 world, vec3 base_color) {
    float len = length(normal);
    vec3 n = len > TINY ? normal / len : vec3(0.0, 0.0, 1.0);
    float lambert = max(dot(n, frame.light.xyz), 0.0);
    float lum = dot(base_color, vec3(0.2126, 0.7152, 0.0722));
    float light = lum * (frame.light.w + (1.0 - frame.light.w) * lambert);
    return clamp(1.0 - light, 0.0, 1.0);
}

#endif
