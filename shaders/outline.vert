#version 460
#extension GL_GOOGLE_include_directive : require
// The outline pass's fullscreen triangle (no vertex buffer).
#include "common.glsl"
#include "pass.glsl"

void main() {
    vec2 v = vec2(float((gl_VertexIndex << 1) & 2), float(gl_VertexIndex & 2));
    gl_Position = vec4(v * 2.0 - 1.0, 0.5, 1.0);
}
