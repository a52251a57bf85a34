// The one source of truth for everything the shaders and the Rust code must agree
// on: workgroup sizes, table sizes, vertex inputs and GPU struct layouts (binding
// numbers follow from the order of the pass declarations, passes.rs).
//
// This file is `include!`d twice: by the library (src/gpu/layout/mod.rs), where the
// macros expand to Rust constants and `#[repr(C)]` structs with compile-time layout
// asserts, and by build.rs, where the same macros expand to GLSL `#define`s and
// struct declarations (the generated `interface.glsl`). Field types are spelled in
// GLSL (`uint`, `float`, `vec2`, `vec4`, `uvec4`, `mat4`); std430 rules apply and
// every field must sit at an offset that is a multiple of its std430 alignment,
// which the library checks at compile time, so both sides see the same bytes.
// `shader_enums!` defines the modes the shaders switch on: each becomes a Rust
// enum (with its names for style files and the command line) and GLSL constants
// `ENUM_VARIANT` (`FADE_SEQUENTIAL`); a new mode is a new variant here, a case in
// the shader and in the CPU reference, and a line in the docs.
// `shader_varyings!` declares what the raster passes' vertex shader hands their
// fragment shaders, in location order: build.rs generates both sides' declarations
// (`varyings.glsl`: `out_NAME` in a vertex shader, `in_NAME` in a fragment shader).
// `shader_vertex_inputs!` declares the raster passes' vertex shader inputs, in
// location order: build.rs generates their GLSL declarations (`vertex_inputs.glsl`:
// `in_NAME`, the name in snake case), and the library the locations the pipelines'
// vertex input reads each attribute at (`VertexLocation`). `NAME: type | MACRO
// OTHER: type` declares `OTHER` at the same location where the shader module is
// compiled with `MACRO` (its variant), `NAME: type | MACRO` no input there.
// `shader_specializations!` declares the shaders' specialization constants (bool,
// with the value a pipeline made without specialization gets), numbered in
// declaration order: build.rs generates their GLSL declarations (in
// `interface.glsl`: `layout(constant_id = N) const bool NAME`, the name in screaming
// snake case), and the library the IDs the pipelines specialize
// (`SpecConstant`, `GraphicsDesc::specialization`).
// Each macro is invoked once: add new items to the existing blocks.

shader_constants! {
    /// Workgroup size of the smoke-test atomic OR kernel.
    SMOKE_OR_WORKGROUP = 64;

    /// Workgroup size of the seed reconstruction check kernel.
    SEED_CHECK_WORKGROUP = 64;

    /// Invocations per (seed, layer) workgroup of the coverage build pass.
    COVERAGE_BUILD_WORKGROUP = 64;
    /// Workgroup side (x and y) of the coverage compaction pass.
    COVERAGE_COMPACT_WORKGROUP = 8;
    /// Largest supported coverage resolution (texels per side).
    COVERAGE_MAX_RESOLUTION = 1024;

    /// Samples of the tone warp over tone 0..=1.
    CALIBRATION_TONE_SAMPLES = 65;
    /// Samples of a layer's drive table over its tone fraction 0..=1.
    CALIBRATION_DRIVE_SAMPLES = 17;
    /// Samples of a layer's drive table over the level fraction 0..=1.
    CALIBRATION_LEVEL_SAMPLES = 17;
    /// Tones of the TAM baseline (Praun et al. use about 6).
    TAM_TONES = 6;
    /// Samples of a DST layer's threshold over tone 0..=1.
    DST_TONE_SAMPLES = 33;
    /// vec4s of the DST tone table: one for the layer count, then MAX_LAYERS
    /// layers of DST_TONE_SAMPLES thresholds padded to whole vec4s (9 each).
    BASELINE_TONE_VEC4S = 73;
    /// Most hatching layers a style may have.
    MAX_LAYERS = 8;

    /// Color attachment location of the outline surface in the outlined hatching pass.
    OUTLINE_SURFACE_LOCATION = 1;

}

shader_specializations! {
    /// A draw may sample a base colour texture (`base_color_at` in
    /// shaders/include/lighting.glsl). False for a scene without one: the
    /// compiler then removes the texture path, which lavapipe would otherwise run
    /// for every pixel although no vertex addresses a texture (its SIMD lanes run
    /// the untaken side of a branch).
    BaseColorTextures: bool = true;
}

shader_vertex_inputs! {
    /// Object-space position (three components).
    Position: vec3;
    /// Object-space normal, any length.
    Normal: vec3;
    /// The stroke parameterization (u, v), relative to `UvOrigin`.
    Uv: vec2;
    /// dP/du in object space; where `TANGENT_SIGNED` (a glTF tangent) the `vec4`
    /// tangent instead: xyz the unit tangent along +u, w the bitangent's sign.
    TangentU: vec3 | TANGENT_SIGNED Tangent: vec4;
    /// dP/dv in object space; none where `TANGENT_SIGNED`.
    TangentV: vec3 | TANGENT_SIGNED;
    /// Linear RGBA multiplied into the base colour.
    Color: vec4;
    /// Base colour texture coordinates and array layer.
    MaterialUv: vec3;
    /// The double-float origin (hi u, hi v, lo u, lo v) `Uv` is relative to.
    UvOrigin: vec4;
}

shader_varyings! {
    /// World position.
    smooth world: vec3;
    /// World normal, unnormalized (the cofactor transform of the vertex normal).
    smooth normal: vec3;
    /// The mesh's UV, relative to `uv_origin`.
    smooth uv: vec2;
    /// World dP/du (or, for a glTF tangent, its direction).
    smooth tangent_u: vec3;
    /// World dP/dv (or, for a glTF tangent, the bitangent's direction).
    smooth tangent_v: vec3;
    /// The vertex colour.
    smooth color: vec4;
    /// Base colour texture coordinates and layer.
    smooth material_uv: vec3;
    /// The triangle's UV origin, from its first vertex: added back in seed space.
    flat uv_origin: vec4;
}

shader_enums! {
    /// How the per-pixel level of detail is found.
    enum LodMode "level-of-detail mode" {
        /// From screen-space derivatives of UV (works on any mesh).
        Derivatives = 0 => "derivatives",
        /// From the tangent frame and the projection, exact at each pixel.
        Analytic = 1 => "analytic",
    }

    /// How strokes fade in (over tone) or out (over level of detail).
    enum Fade "fading" {
        /// All strokes together: smooth, but many half-transparent strokes.
        Simultaneous = 0 => "simultaneous",
        /// One stroke at a time (smoothstep per seed): each stroke drawn or absent.
        Sequential = 1 => "sequential",
        /// Between the two: batches of consecutive seeds, a fixed fraction of the
        /// strokes (the style's `interleave`) in transition at any moment.
        Interleaved = 2 => "interleaved",
    }

    /// What fading modulates.
    enum Modulate "modulation" {
        /// Stroke opacity.
        Opacity = 0 => "opacity",
        /// Stroke size.
        Size = 1 => "size",
    }
}

gpu_structs! {
    /// Per-frame parameters of the hatching pass.
    struct HatchFrame {
        /// World to clip space (Vulkan clip: y down, depth 0..1).
        view_proj: mat4,
        /// Object to world space.
        model: mat4,
        /// Direction towards the light (world, unit) in xyz; ambient term in w.
        light: vec4,
        /// Base color factor (rgb) multiplied with each vertex's colour and the base
        /// colour texture into the colour whose luminance the light scales; w: how
        /// the shader filters that texture ([`crate::scene::material::Filter::shader_flag`]:
        /// 1 bilinear, 0 nearest).
        base_color: vec4,
        /// Viewport width and height in pixels.
        viewport: vec2,
        /// Density F: seed-space length per viewport pixel.
        density: float,
        /// Number of entries in `layer_list`: the layers shaded this frame.
        layer_count: uint,
        /// [`LodMode`] (`LOD_MODE_*` in GLSL).
        lod_mode: uint,
        /// Coverage resolution (texels per side).
        coverage_resolution: uint,
        /// Coverage list words per texel.
        coverage_list_words: uint,
        /// Largest |M| (nesting level); levels are clamped to +-this.
        level_limit: float,
        /// UV origin added to the mesh's UVs, as a double-float: (hi.x, hi.y, lo.x,
        /// lo.y). Meshes may carry UVs relative to a point near the camera so that
        /// deep zooms keep their precision; the origin is added back in seed space,
        /// exactly (see shaders/hatch.frag).
        uv_origin: vec4,
        /// [`Fade`] over tone (`FADE_*` in GLSL).
        tone_fade: uint,
        /// [`Fade`] over level of detail.
        lod_fade: uint,
        /// [`Modulate`] (`MODULATE_*` in GLSL).
        modulate: uint,
        /// Fraction of a layer's strokes in transition for [`Fade::Interleaved`].
        interleave: float,
        /// Towards the camera, for the specular highlight and the outline's
        /// depth: a perspective camera's position (world) with w = 1; an
        /// orthographic camera's backward view axis with w = 0.
        eye: vec4,
        /// Specular highlight: (strength, Blinn-Phong exponent, 0, 0); strength 0
        /// turns it off.
        specular: vec4,
        /// The layers the pass shades, `layer_count` entries of 4 bits (entry k in
        /// bits 4k..4k+3), in ascending order of where their tone range starts
        /// ([`crate::method::reach::shaded_layers`]): a pixel stops at the first listed
        /// layer its tone does not reach, and an unlisted layer costs nothing.
        layer_list: uint,
        /// At most this many listed candidates per layer on the coverage path
        /// (the lowest IDs of the list; `u32::MAX`: all, exact).
        candidate_cap: uint,
        /// A pixel stops shading once its paper brightness is at most this (its
        /// ink saturated; -1: never, exact).
        stop_brightness: float,
        _pad0: uint,
    }

    /// Push constants of the hatching pass, one value per draw: a frame's mesh may
    /// be drawn in several draws (ranges of its indices), each with its own limit
    /// ([`crate::passes::hatch::LayerDraw`]).
    struct HatchDraw {
        /// The fragment shader shades at most this many entries of the frame's
        /// `layer_list` (`u32::MAX`: all): the draw's triangles cannot reach the
        /// later ones (their tone bound is below where those layers start), so
        /// the loop would stop there anyway.
        layer_limit: uint,
        _pad0: uint,
        _pad1: uint,
        _pad2: uint,
    }

    /// Per-layer parameters of the hatching pass.
    struct HatchLayer {
        /// Stroke rotation R, row-major (r00, r01, r10, r11): z = R o / size + 1/2.
        rotation: vec4,
        /// Stroke size e in pixels at the dense level: (length, width).
        stroke_px: vec2,
        /// The tone range [from, to] this layer covers.
        tone_range: vec2,
        /// Detail direction h in seed space (unit, perpendicular to the strokes).
        detail_dir: vec2,
        /// Layer of the stroke texture array.
        texture_layer: float,
        /// log2 of stroke-texture texels per screen pixel at full size.
        stroke_lod: float,
        /// Index of the layer's first seed in the seed table.
        seed_offset: uint,
        /// Seeds in the layer.
        seed_count: uint,
        _pad0: uint,
        _pad1: uint,
    }

    /// Push constants of both coverage passes.
    struct CoverageParams {
        /// Texels per side of each layer's coverage texture (a power of two).
        resolution: uint,
        /// Words per texel of the ID lists: one count word, then IDs two per word.
        list_words: uint,
        /// Number of layers.
        layer_count: uint,
        _pad0: uint,
    }

    /// The maximal stroke footprint of one layer in seed space, and where the layer's
    /// coverage data lives. Footprints are rectangles around each seed with axes
    /// `dir` (along the stroke) and `(-dir.y, dir.x)` (the detail direction).
    struct CoverageLayer {
        /// Unit vector along the stroke, (cos, sin) of the layer angle.
        dir: vec2,
        /// Half extents of the maximal footprint along `dir` and across it: `F e`
        /// (the m = 0 stroke `F e` doubled, halved) plus a rounding margin.
        half_size: vec2,
        /// Half extents of the footprint's axis-aligned bounding box.
        aabb_half: vec2,
        /// Offset (words) of the layer's bitmasks in the mask buffer.
        mask_offset: uint,
        /// Mask words per texel: max(1, N / 32).
        words_per_texel: uint,
        /// Offset (words) of the layer's ID lists in the list buffer.
        list_offset: uint,
        _pad0: uint,
        _pad1: uint,
        _pad2: uint,
    }

    /// Statistics the compaction pass gathers per layer.
    struct CoverageStats {
        /// Sum of list lengths over all texels.
        total_ids: uint,
        /// Longest list.
        max_ids: uint,
        /// Texels whose list exceeded the capacity (shaded from the bitmask).
        overflow_texels: uint,
        /// Texels no stroke touches.
        empty_texels: uint,
    }

    /// Push constants of the outline pass (see src/passes/outline/mod.rs for the rule).
    struct OutlineParams {
        /// Line width in pixels.
        width_px: float,
        /// Cosine of the crease angle: neighbouring normals closer than this to
        /// opposite make a crease line.
        crease_cos: float,
        /// Depth jump, relative to the inverse depth, that makes a silhouette on top
        /// of twice the local inverse-depth step.
        depth_jump: float,
        _pad0: uint,
    }

    /// Push constants of the smoke-test triangle: three NDC vertices and a color.
    struct SmokeTriangleParams {
        color: vec4,
        v0: vec2,
        v1: vec2,
        v2: vec2,
        _pad: vec2,
    }

    /// Push constants of the smoke-test atomic OR kernel.
    struct SmokeOrParams {
        value_count: uint,
        word_count: uint,
        _pad0: uint,
        _pad1: uint,
    }

    /// Where one layer's seed strings live in the seed word buffer.
    struct SeedStrings {
        /// Seeds in the layer, N = 4^K.
        seed_count: uint,
        /// 32-bit words per string: max(1, N / 32).
        word_count: uint,
        /// Offset (in words) of the u string.
        u_offset: uint,
        /// Offset (in words) of the v string.
        v_offset: uint,
    }

    /// Output of the seed check kernel for one seed.
    struct SeedCheckResult {
        /// 32-bit windows of the rotated u and v strings.
        window_u: uint,
        window_v: uint,
        /// The survivor bits (u_{i-1}, v_{i-1}) packed as u | v << 1.
        survivor: uint,
        _pad0: uint,
        /// The seed as the shader reconstructs it.
        position: vec2,
        _pad1: vec2,
    }
}
