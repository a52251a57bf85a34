#version 460
#extension GL_GOOGLE_include_directive : require
#include "common.glsl"

layout(push_constant, std430) uniform Push { SmokeTriangleParams p; };
layout(location = 0) out vec4 color;

void main() {
    color = p.color;
}
