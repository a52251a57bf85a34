#version 460
#extension GL_GOOGLE_include_directive : require
// Hatching pass, brute force: every seed of every layer (see include/hatch_fragment.glsl).
#define HATCH_COVERAGE 0
#include "hatch_fragment.glsl"
