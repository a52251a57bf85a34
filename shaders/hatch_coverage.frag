#version 460
#extension GL_GOOGLE_include_directive : require
// Hatching pass, coverage: only the listed seeds (see include/hatch_fragment.glsl).
#define HATCH_COVERAGE 1
#include "hatch_fragment.glsl"
