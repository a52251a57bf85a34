#version 460
#extension GL_GOOGLE_include_directive : require
#include "common.glsl"
#include "pass.glsl"

layout(location = 0) out vec4 color;

void main() {
    color = p.color;
}
