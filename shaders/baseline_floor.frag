#version 460
#extension GL_GOOGLE_include_directive : require
#include "common.glsl"
#include "pass.glsl"

// The floor of every benchmark: the same geometry writing a constant color, so each
// figure can be read against the cost of just rasterizing the scene. build.rs
// compiles it twice: the floor (FLOOR_TONE 0.5) and the hatching of a frame that no
// layer reaches (1.0, paper white: the hatcher's HATCH_PAPER pass).
layout(location = 0) out vec4 out_color;

void main() {
    out_color = vec4(vec3(FLOOR_TONE), 1.0);
}
