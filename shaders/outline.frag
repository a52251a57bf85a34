#version 460
#extension GL_GOOGLE_include_directive : require
// The outline pass: silhouette and crease lines from the surface image (unit
// normal, 1 / view depth; 0 where the background shows) that the outlined
// hatching pass wrote. The rule is src/outline/mod.rs's, and
// src/outline/reference.rs evaluates the same rule in f64:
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

// The surface at pixel p; w = -1 outside the image.
vec4 surface_at(ivec2 p) {
    ivec2 size = textureSize(surface, 0);
    if (any(lessThan(p, ivec2(0))) || any(greaterThanEqual(p, size))) {
        return vec4(0.0, 0.0, 0.0, -1.0);
    }
    return texelFetch(surface, p, 0);
}

bool is_edge(ivec2 a, ivec2 e) {
    vec4 sa = surface_at(a);
    vec4 sb = surface_at(a + e);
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
    vec4 s0 = surface_at(a - e);
    vec4 s3 = surface_at(a + 2 * e);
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
    ivec2 p = ivec2(gl_FragCoord.xy);
    float half_width = 0.5 * params.width_px;
    int r = int(params.reach);
    float ink = 0.0;
    for (int dy = -r - 1; dy <= r; ++dy) {
        for (int dx = -r - 1; dx <= r; ++dx) {
            ivec2 a = p + ivec2(dx, dy);
            // The side between a and a + (1, 0): x = dx + 1/2, y in dy -+ 1/2.
            if (dy >= -r && is_edge(a, ivec2(1, 0))) {
                float d = length(vec2(abs(float(dx) + 0.5), max(abs(float(dy)) - 0.5, 0.0)));
                ink = max(ink, clamp(half_width + 0.5 - d, 0.0, 1.0));
            }
            // The side between a and a + (0, 1).
            if (dx >= -r && is_edge(a, ivec2(0, 1))) {
                float d = length(vec2(max(abs(float(dx)) - 0.5, 0.0), abs(float(dy) + 0.5)));
                ink = max(ink, clamp(half_width + 0.5 - d, 0.0, 1.0));
            }
        }
    }
    if (ink <= 0.0) {
        discard;
    }
    out_color = vec4(vec3(1.0 - ink), 1.0);
}
