// The one declaration of every pass: what it binds, in which stages, and how it
// accesses each resource, in the order the pass makes the accesses.
//
// This file is `include!`d twice, and read by one interpreter both times: the
// `pass_interfaces!` macro of decl.rs turns each pass into a `PassInterface`
// constant, in the library (src/gpu/layout/mod.rs), where the descriptor set
// layout, the descriptor writes and the exported access list are derived from it,
// and in build.rs, where the same constants become the GLSL declarations of each
// pass's bindings and push constants (the `pass.glsl` a shader includes), so the
// shaders never write a binding themselves.
//
// Syntax, one pass:
//
//     /// doc
//     compute|raster pass NAME "debug name" push(var: PushStruct) {  // push optional
//         resource: kind(args) @ BINDING = "glsl";  // a descriptor
//         resource: kind(args);                   // a fixed-function access
//     }
//
// Descriptor kinds: `storage(STAGES, READ | WRITE | READ_WRITE)` with the GLSL
// block's contents ("uint masks[]"), `sampled(STAGES)` with the GLSL sampler type
// and name ("sampler2DArray strokes"), `uniform(STAGES)` with the std140 block's
// contents (a fixed size: "vec4 table[N]"). Fixed-function accesses: `fill()` (a
// vkCmdFillBuffer before the shader access), `vertex()`, `index()`,
// `color_attachment()`, `depth_attachment()`. STAGES: COMPUTE, VERTEX, FRAGMENT,
// VERTEX_FRAGMENT. A resource that appears twice is accessed twice, in that order
// (the pass records the barrier between them itself). Resource names are shared
// between passes: the same name is the same resource in a host's render graph.

pass_interfaces! {
    /// Smoke test: a flat triangle from push constants.
    raster pass SMOKE_TRIANGLE "smoke triangle" push(p: SmokeTriangleParams) {
        depth: depth_attachment();
        color: color_attachment();
    }

    /// Smoke test: `atomicOr` of one bit per input value.
    compute pass SMOKE_OR "smoke atomic or" push(p: SmokeOrParams) {
        values: storage(COMPUTE, READ) @ SMOKE_OR_INPUT_BINDING = "uint values[]";
        words: storage(COMPUTE, READ_WRITE) @ SMOKE_OR_OUTPUT_BINDING = "uint words[]";
    }

    /// Reconstructs the seeds of one layer from their bit strings.
    compute pass SEED_CHECK "seed check" push(strings: SeedStrings) {
        seed_words: storage(COMPUTE, READ) @ SEED_WORDS_BINDING = "uint seed_words[]";
        results: storage(COMPUTE, WRITE) @ SEED_CHECK_OUTPUT_BINDING = "SeedCheckResult results[]";
    }

    /// Coverage pass 1: clears the bitmasks, then ORs each seed's bit into every
    /// texel its maximal footprint overlaps.
    compute pass COVERAGE_BUILD "coverage build" push(params: CoverageParams) {
        seed_words: storage(COMPUTE, READ) @ SEED_WORDS_BINDING = "uint seed_words[]";
        seed_strings: storage(COMPUTE, READ) @ SEED_STRINGS_BINDING = "SeedStrings strings[]";
        coverage_layers: storage(COMPUTE, READ) @ COVERAGE_LAYERS_BINDING = "CoverageLayer layers[]";
        masks: fill();
        masks: storage(COMPUTE, READ_WRITE) @ COVERAGE_MASK_BINDING = "uint masks[]";
    }

    /// Coverage pass 2: compacts the bitmasks into ID lists, gathering statistics.
    compute pass COVERAGE_COMPACT "coverage compact" push(params: CoverageParams) {
        coverage_layers: storage(COMPUTE, READ) @ COVERAGE_LAYERS_BINDING = "CoverageLayer layers[]";
        masks: storage(COMPUTE, READ) @ COVERAGE_MASK_BINDING = "uint masks[]";
        lists: storage(COMPUTE, WRITE) @ COVERAGE_LISTS_BINDING = "uint lists[]";
        stats: fill();
        stats: storage(COMPUTE, READ_WRITE) @ COVERAGE_STATS_BINDING = "CoverageStats stats[]";
    }

    /// The hatching pass, brute force: every seed of every layer.
    raster pass HATCH_BRUTE "hatch (brute force)" {
        vertices: vertex();
        indices: index();
        frame: uniform(VERTEX_FRAGMENT) @ HATCH_FRAME_BINDING = "HatchFrame frame";
        hatch_layers: uniform(FRAGMENT) @ HATCH_LAYERS_BINDING = "HatchLayer layers[MAX_LAYERS]";
        seed_table: texel(FRAGMENT) @ SEED_TABLE_BINDING = "samplerBuffer seed_table";
        strokes: sampled(FRAGMENT) @ HATCH_STROKES_BINDING = "sampler2DArray strokes";
        base_color_texture: sampled(FRAGMENT) @ HATCH_BASE_COLOR_BINDING = "sampler2DArray base_color_texture";
        calibration: uniform(FRAGMENT) @ HATCH_CALIBRATION_BINDING = "vec4 calibration[CALIBRATION_VEC4S]";
        depth: depth_attachment();
        color: color_attachment();
    }

    /// The hatching pass, coverage: only the seeds the coverage texture lists.
    raster pass HATCH_COVERAGE "hatch (coverage)" {
        vertices: vertex();
        indices: index();
        frame: uniform(VERTEX_FRAGMENT) @ HATCH_FRAME_BINDING = "HatchFrame frame";
        hatch_layers: uniform(FRAGMENT) @ HATCH_LAYERS_BINDING = "HatchLayer layers[MAX_LAYERS]";
        seed_table: texel(FRAGMENT) @ SEED_TABLE_BINDING = "samplerBuffer seed_table";
        strokes: sampled(FRAGMENT) @ HATCH_STROKES_BINDING = "sampler2DArray strokes";
        base_color_texture: sampled(FRAGMENT) @ HATCH_BASE_COLOR_BINDING = "sampler2DArray base_color_texture";
        calibration: uniform(FRAGMENT) @ HATCH_CALIBRATION_BINDING = "vec4 calibration[CALIBRATION_VEC4S]";
        coverage_layers: uniform(FRAGMENT) @ COVERAGE_LAYERS_BINDING = "CoverageLayer cov_layers[MAX_LAYERS]";
        masks: texel(FRAGMENT) @ COVERAGE_MASK_BINDING = "usamplerBuffer masks";
        lists: texel(FRAGMENT) @ COVERAGE_LISTS_BINDING = "usamplerBuffer lists";
        depth: depth_attachment();
        color: color_attachment();
    }

    /// The hatching pass, brute force, also writing the outline surface.
    raster pass HATCH_BRUTE_OUTLINED "hatch (brute force, outlined)" {
        vertices: vertex();
        indices: index();
        frame: uniform(VERTEX_FRAGMENT) @ HATCH_FRAME_BINDING = "HatchFrame frame";
        hatch_layers: uniform(FRAGMENT) @ HATCH_LAYERS_BINDING = "HatchLayer layers[MAX_LAYERS]";
        seed_table: texel(FRAGMENT) @ SEED_TABLE_BINDING = "samplerBuffer seed_table";
        strokes: sampled(FRAGMENT) @ HATCH_STROKES_BINDING = "sampler2DArray strokes";
        base_color_texture: sampled(FRAGMENT) @ HATCH_BASE_COLOR_BINDING = "sampler2DArray base_color_texture";
        calibration: uniform(FRAGMENT) @ HATCH_CALIBRATION_BINDING = "vec4 calibration[CALIBRATION_VEC4S]";
        depth: depth_attachment();
        color: color_attachment();
        surface: color_attachment();
    }

    /// The hatching pass, coverage, also writing the outline surface.
    raster pass HATCH_COVERAGE_OUTLINED "hatch (coverage, outlined)" {
        vertices: vertex();
        indices: index();
        frame: uniform(VERTEX_FRAGMENT) @ HATCH_FRAME_BINDING = "HatchFrame frame";
        hatch_layers: uniform(FRAGMENT) @ HATCH_LAYERS_BINDING = "HatchLayer layers[MAX_LAYERS]";
        seed_table: texel(FRAGMENT) @ SEED_TABLE_BINDING = "samplerBuffer seed_table";
        strokes: sampled(FRAGMENT) @ HATCH_STROKES_BINDING = "sampler2DArray strokes";
        base_color_texture: sampled(FRAGMENT) @ HATCH_BASE_COLOR_BINDING = "sampler2DArray base_color_texture";
        calibration: uniform(FRAGMENT) @ HATCH_CALIBRATION_BINDING = "vec4 calibration[CALIBRATION_VEC4S]";
        coverage_layers: uniform(FRAGMENT) @ COVERAGE_LAYERS_BINDING = "CoverageLayer cov_layers[MAX_LAYERS]";
        masks: texel(FRAGMENT) @ COVERAGE_MASK_BINDING = "usamplerBuffer masks";
        lists: texel(FRAGMENT) @ COVERAGE_LISTS_BINDING = "usamplerBuffer lists";
        depth: depth_attachment();
        color: color_attachment();
        surface: color_attachment();
    }

    /// Outlines: silhouettes and creases found in the surface the outlined hatching
    /// pass wrote, multiplied onto the color attachment (a fullscreen triangle in
    /// the caller's second rendering, color only, loaded).
    raster pass OUTLINE "outline" push(params: OutlineParams) {
        surface: sampled(FRAGMENT) @ OUTLINE_SURFACE_BINDING = "sampler2D surface";
        color: color_attachment();
    }

    /// The hatching pass of a frame no layer and no fill reaches: the same geometry
    /// writing paper white (`Reach::is_paper`).
    raster pass HATCH_PAPER "hatch (paper white)" {
        vertices: vertex();
        indices: index();
        frame: uniform(VERTEX_FRAGMENT) @ HATCH_FRAME_BINDING = "HatchFrame frame";
        depth: depth_attachment();
        color: color_attachment();
    }

    /// Baseline: the same geometry writing a constant tone (the cost of rasterizing).
    raster pass BASELINE_FLOOR "baseline floor" {
        vertices: vertex();
        indices: index();
        frame: uniform(VERTEX_FRAGMENT) @ HATCH_FRAME_BINDING = "HatchFrame frame";
        depth: depth_attachment();
        color: color_attachment();
    }

    /// Baseline: Tonal Art Maps.
    raster pass BASELINE_TAM "baseline tam" {
        vertices: vertex();
        indices: index();
        frame: uniform(VERTEX_FRAGMENT) @ HATCH_FRAME_BINDING = "HatchFrame frame";
        baseline_texture: sampled(FRAGMENT) @ BASELINE_TEXTURE_BINDING = "sampler2DArray tam";
        base_color_texture: sampled(FRAGMENT) @ HATCH_BASE_COLOR_BINDING = "sampler2DArray base_color_texture";
        depth: depth_attachment();
        color: color_attachment();
    }

    /// Baseline: Dynamic Solid Textures, 2D form.
    raster pass BASELINE_DST "baseline dst" {
        vertices: vertex();
        indices: index();
        frame: uniform(VERTEX_FRAGMENT) @ HATCH_FRAME_BINDING = "HatchFrame frame";
        baseline_texture: sampled(FRAGMENT) @ BASELINE_TEXTURE_BINDING = "sampler2DArray hatch";
        base_color_texture: sampled(FRAGMENT) @ HATCH_BASE_COLOR_BINDING = "sampler2DArray base_color_texture";
        tone_table: uniform(FRAGMENT) @ BASELINE_TONE_BINDING = "vec4 baseline_tone[BASELINE_TONE_VEC4S]";
        depth: depth_attachment();
        color: color_attachment();
    }
}
