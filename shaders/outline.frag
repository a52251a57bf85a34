#version 460
#extension GL_GOOGLE_include_directive : require
// The outline pass: silhouette and crease lines from the surface image (unit
// normal, 1 / view depth; 0 where the background shows) that the outlined
// hatching pass wrote. The rule is src/passes/outline/mod.rs's, and
// src/reference/outline.rs evaluates the same rule in f64:
//
// - an edge lies on the side shared by two neighbouring pixels a and b = a + e
//   when exactly one of them shows the background (a silhouette against the
//   background), when their normals differ by more than the crease angle (a
//   crease), or when the inverse depth jumps between them by more than twice the
//   smaller of the steps on either side plus `depth_jump` times the larger inverse
//   depth (a silhouette in front of other geometry: on a plane the inverse depth is
//   affine in screen space, so the steps equal the jump and nothing is marked);
// - a pixel's ink is the coverage of a line of `width_px` centred on the nearest
//   edge segment: clamp(width_px / 2 + 1/2 - distance, 0, 1) (box-filtered);
// - pixels outside the image take part in no edge.
#include "common.glsl"
#include "pass.glsl"

layout(location = 0) out vec4 out_color;

// The search reach ceil(width_px / 2). Modules with OUTLINE_REACH 1 or 2 (build.rs
// compiles one each) have it as a constant: the loops unroll and every texel of
// the window around the pixel is fetched once into registers. OUTLINE_REACH 0 is
// the module for wider lines: the reach comes from the width at run time and each
// test fetches its texels (an unrolled window that large takes lavapipe seconds to
// compile).
#if OUTLINE_REACH > 0
const int R = OUTLINE_REACH;
// The window: pixel offsets -R-2 ..= R+2 on both axes, at index offset + R + 2.
const int S = 2 * R + 5;
vec4 win[S][S];

// Loads the window around pixel p (in main, so that the loops unroll with it).
#define LOAD(p, size) \
    for (int y = 0; y < S; ++y) { \
        for (int x = 0; x < S; ++x) { \
            ivec2 q = p + ivec2(x - R - 2, y - R - 2); \
            bool inside = all(greaterThanEqual(q, ivec2(0))) && all(lessThan(q, size)); \
            win[y][x] = inside ? texelFetch(surface, clamp(q, ivec2(0), size - 1), 0) \
                               : vec4(0.0, 0.0, 0.0, -1.0); \
        } \
    }

// The surface at offset q from the pixel; w = -1 outside the image.
vec4 at(ivec2 q) {
    return win[q.y + R + 2][q.x + R + 2];
}
#else
int R;
ivec2 pixel;
ivec2 image_size;

#define LOAD(p, size) \
    R = int(ceil(0.5 * params.width_px)); \
    pixel = p; \
    image_size = size;

// The surface at offset q from the pixel; w = -1 outside the image.
vec4 at(ivec2 q) {
    ivec2 p = pixel + q;
    if (any(lessThan(p, ivec2(0))) || any(greaterThanEqual(p, image_size))) {
        return vec4(0.0, 0.0, 0.0, -1.0);
    }
    return texelFetch(surface, p, 0);
}
#endif

bool is_edge(ivec2 a, ivec2 e) {
    vec4 sa = at(a);
    vec4 sb = at(a + e);
    if (sa.w < 0.0 || sb.w < 0.0) {
        return false;
    }
    bool ga = sa.w > 0.0;
    bool gb = sb.w > 0.0;
    if (ga != gb) {
        return true;
    }
    if (!ga) {
        return false;
    }
    if (dot(sa.xyz, sb.xyz) < params.crease_cos) {
        return true;
    }
    vec4 s0 = at(a - e);
    vec4 s3 = at(a + 2 * e);
    float step_ = 0.0;
    if (s0.w > 0.0 && s3.w > 0.0) {
        step_ = min(abs(sa.w - s0.w), abs(s3.w - sb.w));
    } else if (s0.w > 0.0) {
        step_ = abs(sa.w - s0.w);
    } else if (s3.w > 0.0) {
        step_ = abs(s3.w - sb.w);
    }
    return abs(sa.w - sb.w) > 2.0 * step_ + params.depth_jump * max(sa.w, sb.w);
}

void main() {
    LOAD(ivec2(gl_FragCoord.xy), textureSize(surface, 0));
    float half_width = 0.5 * params.width_px;
    float ink = 0.0;
    // Only sides whose line would add ink are tested.
    for (int dy = -R - 1; dy <= R; ++dy) {
        for (int dx = -R - 1; dx <= R; ++dx) {
            ivec2 a = ivec2(dx, dy);
            // The side between a and a + (1, 0): x = dx + 1/2, y in dy -+ 1/2.
            if (dy >= -R) {
                float d = length(vec2(abs(float(dx) + 0.5), max(abs(float(dy)) - 0.5, 0.0)));
                float cover = clamp(half_width + 0.5 - d, 0.0, 1.0);
                if (cover > ink && is_edge(a, ivec2(1, 0))) {
                    ink = cover;
                }
            }
            // The side between a and a + (0, 1).
            if (dx >= -R) {
                float d = length(vec2(max(abs(float(dx)) - 0.5, 0.0), abs(float(dy) + 0.5)));
                float cover = clamp(half_width + 0.5 - d, 0.0, 1.0);
                if (cover > ink && is_edge(a, ivec2(0, 1))) {
                    ink = cover;
                }
            }
        }
    }
    if (ink <= 0.0) {
        discard;
    }
    out_color = vec4(vec3(1.0 - ink), 1.0);
}
