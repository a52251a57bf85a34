// Tone from lighting and materials, shared by the hatching pass and the TAM and DST
// baselines. Needs `frame` (a HatchFrame) and `base_color_texture`.
#ifndef RPTAM_LIGHTING_GLSL
#define RPTAM_LIGHTING_GLSL

const float TINY = 1e-30;

// sRGB-encoded to linear, by the formula (`srgb_to_linear` in src/scene/material.rs).
vec3 decode_srgb(vec3 e) {
    return mix(e / 12.92, pow((e + 0.055) / 1.055, vec3(2.4)), greaterThan(e, vec3(0.04045)));
}

// The base colour images are packed one after another, row-major each, into one
// store of texels read in order along the rows of the array's layers, layer
// after layer (written by `GpuBaseColor::new`, src/scene/material.rs): no image
// is padded to another's size, so an 8192 x 1 image next to a 1 x 8192 one takes
// 16384 texels. Texel 0 holds the image count, texels 1 + 2k and 2 + 2k image k's
// offset and its size and wrap modes.
// (i / d, i % d) for 0 <= i < 2^31 and 0 < d where the quotient is below 2^20
// (a layer or a row of the store): the float quotient is within 1 of it, and one
// correction step makes it exact, without an integer division (lavapipe divides
// integers lane by lane).
ivec2 div_rem(int i, int d) {
    int q = int(float(i) / float(d));
    int r = i - q * d;
    q += r < 0 ? -1 : (r >= d ? 1 : 0);
    return ivec2(q, i - q * d);
}

vec4 packed_texel(int i) {
    ivec3 size = textureSize(base_color_texture, 0);
    ivec2 layer = div_rem(i, size.x * size.y);
    ivec2 row = div_rem(layer.y, size.x);
    return texelFetch(base_color_texture, ivec3(row.y, row.x, layer.x), 0);
}

// Texel `i`'s bytes (the UNORM value times 255 is exact).
uvec4 packed_bytes(int i) {
    return uvec4(round(packed_texel(i) * 255.0));
}

// Texel `i`'s bytes as a little-endian 32-bit number (below 2^31).
int packed_word(int i) {
    uvec4 b = packed_bytes(i);
    return int(b.r | (b.g << 8) | (b.b << 16) | (b.a << 24));
}

// Image k: its size (x, y), wrap modes (z along u, w along v: 0 repeat, 1 clamp
// to edge, 2 mirrored repeat) and the index of its texel (0, 0) in the store.
struct ImageInfo {
    ivec4 size_wrap;
    int offset;
};

ImageInfo image_info(int image) {
    uvec4 b = packed_bytes(2 + 2 * image);
    ImageInfo info;
    info.size_wrap = ivec4(int(b.r | ((b.g & 31u) << 8)) + 1, int(b.b | ((b.a & 31u) << 8)) + 1,
                           int(b.g >> 6), int(b.a >> 6));
    info.offset = packed_word(1 + 2 * image);
    return info;
}

// Index `i` (a whole number) wrapped into 0..n-1 by `mode` (as `sample` in
// src/scene/material.rs: rem_euclid, clamp, mirror). One integer remainder, of a
// non-negative operand (GLSL leaves negative ones undefined), for every mode and
// sign: lavapipe runs every side of a branch and divides lane by lane.
int wrap_texel(float i, int n, int mode) {
    int k = int(clamp(i, -1073741824.0, 1073741824.0));
    int period = mode == 2 ? 2 * n : n;
    int r = (k >= 0 ? k : -k - 1) % period;
    int m = k >= 0 ? r : period - 1 - r;
    m = m < n ? m : period - 1 - m;
    return mode == 1 ? clamp(k, 0, n - 1) : m;
}

// Texel (x, y) of an image (whole numbers, any range: the image's wrap modes
// apply over its size), decoded.
vec3 base_texel(vec2 xy, ImageInfo info) {
    ivec4 s = info.size_wrap;
    ivec2 t = ivec2(wrap_texel(xy.x, s.x, s.z), wrap_texel(xy.y, s.y, s.w));
    return decode_srgb(packed_texel(info.offset + t.y * s.x + t.x).rgb);
}

// The surface's base colour (linear RGB): the frame's factor x the vertex colour x
// the base colour texture at the vertex's (u, v, image), one mip level; a negative
// image is no texture. The texture (sRGB-encoded texels in a UNORM view) is fetched
// texel by texel, wrapped over its image's own size, decoded and filtered here,
// bilinear or nearest as frame.base_color.w says: drivers decode and filter sRGB
// approximately (src/scene/material.rs). Needs `base_color_texture`. Mirrored by the
// f64 mesh reference (`SurfacePoint::color` times the settings' factor,
// `BaseColorTextures::sample`).
vec3 base_color_at(vec4 color, vec3 material_uv) {
    vec3 texel = vec3(1.0);
    if (material_uv.z >= 0.0) {
        // Clamped to the images, as the CPU lookup does.
        float image = min(floor(material_uv.z + 0.5), float(packed_word(0) - 1));
        ImageInfo info = image_info(int(image));
        vec2 size = vec2(info.size_wrap.xy);
        vec2 t = material_uv.xy * size;
        // One set of four taps for all three cases (lavapipe 22.3 runs every side
        // of a branch, so separate branches cost six): bilinear around t - 1/2;
        // nearest, the texel floor(t) with weights 0; a NaN or infinite
        // coordinate, texel 0 with weights 0. mix(a, b, 0) is a exactly.
        // The filter flag is read so that lavapipe does not specialize the shader
        // on the uniform at every draw (see `opaque` in hatching.glsl: it leaks
        // memory).
        bool bilinear = (gl_FragCoord.x < -1.0 ? 0.0 : frame.base_color.w) > 0.5;
        vec2 s = t - 0.5;
        vec2 i = bilinear ? floor(s) : floor(t);
        vec2 f = bilinear ? s - i : vec2(0.0);
        if (any(isnan(t)) || any(isinf(t))) {
            i = vec2(0.0);
            f = vec2(0.0);
        }
        vec3 top = mix(base_texel(i, info), base_texel(i + vec2(1.0, 0.0), info), f.x);
        vec3 bottom = mix(base_texel(i + vec2(0.0, 1.0), info), base_texel(i + vec2(1.0), info), f.x);
        texel = mix(top, bottom, f.y);
    }
    return frame.base_color.rgb * color.rgb * texel;
}

// Ink amount from lighting and the surface's base colour (linear RGB): 0 = paper
// white, 1 = full strokes. Diffuse (Lambert with an ambient term, times the base
// colour's luminance) plus a Blinn-Phong highlight where the surface faces the
// light; mirrored by `tone` in src/reference/mod.rs.
float tone_at(vec3 normal, vec3 world, vec3 base_color) {
    float len = length(normal);
    vec3 n = len > TINY ? normal / len : vec3(0.0, 0.0, 1.0);
    float n_l = dot(n, frame.light.xyz);
    float lambert = max(n_l, 0.0);
    float lum = dot(base_color, vec3(0.2126, 0.7152, 0.0722));
    float light = lum * (frame.light.w + (1.0 - frame.light.w) * lambert);
    if (frame.specular.x > 0.0 && n_l > 0.0) {
        // frame.eye: a point (w = 1; perspective) or the direction towards an
        // orthographic camera (w = 0).
        vec3 v = frame.eye.xyz - world * frame.eye.w;
        float vlen = length(v);
        vec3 h = frame.light.xyz + (vlen > TINY ? v / vlen : n);
        float hlen = length(h);
        float n_h = hlen > TINY ? max(dot(n, h / hlen), 0.0) : 0.0;
        light += frame.specular.x * pow(n_h, frame.specular.y);
    }
    return clamp(1.0 - light, 0.0, 1.0);
}

#endif
