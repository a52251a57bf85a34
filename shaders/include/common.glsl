// Shared preamble: the generated interface (bindings, workgroup sizes, structs).
#ifndef RPTAM_COMMON_GLSL
#define RPTAM_COMMON_GLSL
#extension GL_GOOGLE_include_directive : require
#include "interface.glsl"
#endif
