#version 460
#extension GL_GOOGLE_include_directive : require
#include "common.glsl"
#include "pass.glsl"


void main() {
    vec2 v = gl_VertexIndex == 0 ? p.v0 : (gl_VertexIndex == 1 ? p.v1 : p.v2);
    gl_Position = vec4(v, 0.5, 1.0);
}
