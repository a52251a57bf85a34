#version 460
#extension GL_GOOGLE_include_directive : require
#include "common.glsl"
#include "pass.glsl"

// The floor of every benchmark: the same geometry writing a constant color, so each
// figure can be read against the cost of just rasterizing the scene.
layout(location = 0) out vec4 out_color;

void main() {
    out_color = vec4(0.5, 0.5, 0.5, 1.0);
}
