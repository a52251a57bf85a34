// The one declaration of every pass: what it binds, in which stages, and how it
// accesses each resource, in the order the pass makes the accesses.
//
// This file is `include!`d twice, and read by one interpreter both times: the
// `pass_interfaces!` macro of decl.rs turns each pass into a `PassInterface`
// constant, in the library (src/gpu/layout/mod.rs), where the descriptor set
// layout and the exported access list are derived from it,
// and in build.rs, where the same constants become the GLSL declarations of each
// pass's bindings and push constants (the `pass.glsl` a shader includes), so the
// shaders never write a binding themselves. build.rs also writes, from the same
// constants, each pass's descriptors as a Rust struct with one typed field per
// binding and a typed handle of the pass (`gpu::bindings::HATCH_BRUTE`, a
// `Pass<HatchBrute>`), which its pipeline is made from: a pass binds its resources
// by field name, so a misspelt, missing or wrongly typed binding does not compile.
// A pass whose descriptors are those of an earlier pass shares its struct.
//
// Syntax, one pass:
//
//     /// doc
//     compute|raster pass NAME "debug name" push(var: PushStruct)  // push optional
//         // or push(var: PushStruct in STAGES): only those stages see it
//         shaders(MODULE, ...) {  // the modules compiled against it
//         resource: kind(args) = "glsl";  // a descriptor (bindings: in this order)
//         resource: kind(args);                   // a fixed-function access
//         ..GROUP;                                // a group's lines, in place
//     }
//
// A group, in the `resource_groups!` block before the passes, is a block of
// resource lines that several passes share, written once:
//
//     /// doc
//     group NAME { resource: kind(args) = "glsl"; ..OTHER_GROUP; ... }
//
// `..NAME;` in a pass (or in another group) stands for the group's lines exactly
// as if they were written out there: the same resources in the same order, so
// the same binding numbers (a group's descriptors are numbered in each pass that
// names it, from where it stands). So the hatching passes write `..HATCHING;`
// (the coverage ones `..COVERAGE_LISTS;` too) and only what differs.
//
// The modules are rows of the shader module table at the end of this file,
// `NAME = "source" (MACRO = "value", ...);`: one typed handle of `gpu::shaders` per
// row (a `Module<Vertex>`, `Module<Fragment>` or `Module<Compute>`), a source file
// compiled once per variant; a pipeline refuses a module its pass does not name. A module named by several passes
// (the raster passes' vertex shader) must see the same declarations for its stage
// in each; build.rs checks that, that every row is named by a pass and that every
// file in `shaders/` has a row.
//
// Descriptor kinds: `storage(STAGES, READ | WRITE | READ_WRITE)` with the GLSL
// block's contents ("uint masks[]"), `sampled(STAGES)` with the GLSL sampler type
// and name ("sampler2DArray strokes"), `texel(STAGES)` with the GLSL texel buffer
// type and name ("usamplerBuffer lists"), `uniform(STAGES)` with the std140
// block's contents (a fixed size: "vec4 table[N]"). Fixed-function accesses: `fill()` (a
// vkCmdFillBuffer before the shader access), `vertex()`, `index()`,
// `color_attachment()`, `depth_attachment()`. STAGES: COMPUTE, VERTEX, FRAGMENT,
// VERTEX_FRAGMENT. A resource that appears twice is accessed twice, in that order
// (the pass records the barrier between them itself). Resource names are shared
// between passes: the same name is the same resource in a host's render graph.

resource_groups! {
    /// What every raster pass over the scene's mesh reads: its vertex and index
    /// buffers and the frame parameters (`HatchFrame`: transforms, light,
    /// density, modes) both stages see.
    group MESH_DRAW {
        vertices: vertex();
        indices: index();
        frame: uniform(VERTEX_FRAGMENT) = "HatchFrame frame";
    }

    /// What every hatching pass reads: the mesh draw, the layers, the seed table,
    /// the stroke textures, the base color and the tone calibration.
    group HATCHING {
        ..MESH_DRAW;
        hatch_layers: uniform(FRAGMENT) = "HatchLayer layers[MAX_LAYERS]";
        seed_table: texel(FRAGMENT) = "samplerBuffer seed_table";
        strokes: sampled(FRAGMENT) = "sampler2DArray strokes";
        base_color_texture: sampled(FRAGMENT) = "sampler2DArray base_color_texture";
        calibration: storage(FRAGMENT, READ) = "float calibration[]";
    }

    /// What the coverage hatching passes read besides: the coverage layers, each
    /// coverage texel's seed bitmasks (`COVERAGE_BUILD`) and its compacted seed
    /// ID lists (`COVERAGE_COMPACT`).
    group COVERAGE_LISTS {
        coverage_layers: uniform(FRAGMENT) = "CoverageLayer cov_layers[MAX_LAYERS]";
        masks: texel(FRAGMENT) = "usamplerBuffer masks";
        lists: texel(FRAGMENT) = "usamplerBuffer lists";
    }
}

pass_interfaces! {
    /// Smoke test: a flat triangle from push constants.
    raster pass SMOKE_TRIANGLE "smoke triangle" push(p: SmokeTriangleParams)
        shaders(SMOKE_TRIANGLE_VERT, SMOKE_TRIANGLE_FRAG) {
        depth: depth_attachment();
        color: color_attachment();
    }

    /// Smoke test: `atomicOr` of one bit per input value.
    compute pass SMOKE_OR "smoke atomic or" push(p: SmokeOrParams)
        shaders(SMOKE_OR_COMP) {
        values: storage(COMPUTE, READ) = "uint values[]";
        words: storage(COMPUTE, READ_WRITE) = "uint words[]";
    }

    /// Reconstructs the seeds of one layer from their bit strings.
    compute pass SEED_CHECK "seed check" push(strings: SeedStrings)
        shaders(SEED_CHECK_COMP) {
        seed_words: storage(COMPUTE, READ) = "uint seed_words[]";
        results: storage(COMPUTE, WRITE) = "SeedCheckResult results[]";
    }

    /// Coverage pass 1: clears the bitmasks, then ORs each seed's bit into every
    /// texel its maximal footprint overlaps.
    compute pass COVERAGE_BUILD "coverage build" push(params: CoverageParams)
        shaders(COVERAGE_BUILD_COMP) {
        seed_words: storage(COMPUTE, READ) = "uint seed_words[]";
        seed_strings: storage(COMPUTE, READ) = "SeedStrings strings[]";
        coverage_layers: storage(COMPUTE, READ) = "CoverageLayer layers[]";
        masks: fill();
        masks: storage(COMPUTE, READ_WRITE) = "uint masks[]";
    }

    /// Coverage pass 2: compacts the bitmasks into ID lists, gathering statistics.
    compute pass COVERAGE_COMPACT "coverage compact" push(params: CoverageParams)
        shaders(COVERAGE_COMPACT_COMP) {
        coverage_layers: storage(COMPUTE, READ) = "CoverageLayer layers[]";
        masks: storage(COMPUTE, READ) = "uint masks[]";
        lists: storage(COMPUTE, WRITE) = "uint lists[]";
        stats: fill();
        stats: storage(COMPUTE, READ_WRITE) = "CoverageStats stats[]";
    }

    /// The hatching pass, brute force: every seed of every layer.
    raster pass HATCH_BRUTE "hatch (brute force)" push(draw: HatchDraw in FRAGMENT)
        shaders(HATCH_VERT, HATCH_SIGNED_VERT, HATCH_BRUTE_FRAG, HATCH_BRUTE_SIGNED_FRAG) {
        ..HATCHING;
        depth: depth_attachment();
        color: color_attachment();
    }

    /// The hatching pass, coverage: only the seeds the coverage texture lists.
    raster pass HATCH_COVERAGE "hatch (coverage)" push(draw: HatchDraw in FRAGMENT)
        shaders(HATCH_VERT, HATCH_SIGNED_VERT, HATCH_COVERAGE_FRAG, HATCH_COVERAGE_SIGNED_FRAG) {
        ..HATCHING;
        ..COVERAGE_LISTS;
        depth: depth_attachment();
        color: color_attachment();
    }

    /// The hatching pass, brute force, also writing the outline surface.
    raster pass HATCH_BRUTE_OUTLINED "hatch (brute force, outlined)" push(draw: HatchDraw in FRAGMENT)
        shaders(HATCH_VERT, HATCH_SIGNED_VERT, HATCH_BRUTE_OUTLINED_FRAG, HATCH_BRUTE_OUTLINED_SIGNED_FRAG) {
        ..HATCHING;
        depth: depth_attachment();
        color: color_attachment();
        surface: color_attachment();
    }

    /// The hatching pass, coverage, also writing the outline surface.
    raster pass HATCH_COVERAGE_OUTLINED "hatch (coverage, outlined)" push(draw: HatchDraw in FRAGMENT)
        shaders(HATCH_VERT, HATCH_SIGNED_VERT, HATCH_COVERAGE_OUTLINED_FRAG, HATCH_COVERAGE_OUTLINED_SIGNED_FRAG) {
        ..HATCHING;
        ..COVERAGE_LISTS;
        depth: depth_attachment();
        color: color_attachment();
        surface: color_attachment();
    }

    /// Outlines: silhouettes and creases found in the surface the outlined hatching
    /// pass wrote, multiplied onto the color attachment (a fullscreen triangle in
    /// the caller's second rendering, color only, loaded).
    raster pass OUTLINE "outline" push(params: OutlineParams)
        shaders(OUTLINE_VERT, OUTLINE_R1_FRAG, OUTLINE_R2_FRAG, OUTLINE_WIDE_FRAG) {
        surface: sampled(FRAGMENT) = "sampler2D surface";
        color: color_attachment();
    }

    /// The hatching pass of a frame no layer and no fill reaches: the same geometry
    /// writing paper white (`Reach::is_paper`).
    raster pass HATCH_PAPER "hatch (paper white)"
        shaders(HATCH_VERT, HATCH_SIGNED_VERT, HATCH_PAPER_FRAG) {
        ..MESH_DRAW;
        depth: depth_attachment();
        color: color_attachment();
    }

    /// Baseline: the same geometry writing a constant tone (the cost of rasterizing).
    raster pass BASELINE_FLOOR "baseline floor"
        shaders(HATCH_VERT, BASELINE_FLOOR_FRAG) {
        ..MESH_DRAW;
        depth: depth_attachment();
        color: color_attachment();
    }

    /// Baseline: Tonal Art Maps.
    raster pass BASELINE_TAM "baseline tam"
        shaders(HATCH_VERT, BASELINE_TAM_FRAG) {
        ..MESH_DRAW;
        baseline_texture: sampled(FRAGMENT) = "sampler2DArray tam";
        base_color_texture: sampled(FRAGMENT) = "sampler2DArray base_color_texture";
        depth: depth_attachment();
        color: color_attachment();
    }

    /// Baseline: Dynamic Solid Textures, 2D form.
    raster pass BASELINE_DST "baseline dst"
        shaders(HATCH_VERT, BASELINE_DST_FRAG) {
        ..MESH_DRAW;
        baseline_texture: sampled(FRAGMENT) = "sampler2DArray hatch";
        base_color_texture: sampled(FRAGMENT) = "sampler2DArray base_color_texture";
        tone_table: uniform(FRAGMENT) = "vec4 baseline_tone[BASELINE_TONE_VEC4S]";
        depth: depth_attachment();
        color: color_attachment();
    }
}

shader_modules! {
    SMOKE_TRIANGLE_VERT = "smoke_triangle.vert";
    SMOKE_TRIANGLE_FRAG = "smoke_triangle.frag";
    SMOKE_OR_COMP = "smoke_or.comp";
    SEED_CHECK_COMP = "seed_check.comp";
    COVERAGE_BUILD_COMP = "coverage_build.comp";
    COVERAGE_COMPACT_COMP = "coverage_compact.comp";
    HATCH_VERT = "hatch.vert" (TANGENT_SIGNED = "0");
    HATCH_SIGNED_VERT = "hatch.vert" (TANGENT_SIGNED = "1");
    HATCH_BRUTE_FRAG = "hatch.frag" (HATCH_COVERAGE = "0", HATCH_OUTLINE = "0", TANGENT_SIGNED = "0");
    HATCH_BRUTE_SIGNED_FRAG = "hatch.frag" (HATCH_COVERAGE = "0", HATCH_OUTLINE = "0", TANGENT_SIGNED = "1");
    HATCH_COVERAGE_FRAG = "hatch.frag" (HATCH_COVERAGE = "1", HATCH_OUTLINE = "0", TANGENT_SIGNED = "0");
    HATCH_COVERAGE_SIGNED_FRAG = "hatch.frag" (HATCH_COVERAGE = "1", HATCH_OUTLINE = "0", TANGENT_SIGNED = "1");
    HATCH_BRUTE_OUTLINED_FRAG = "hatch.frag" (HATCH_COVERAGE = "0", HATCH_OUTLINE = "1", TANGENT_SIGNED = "0");
    HATCH_BRUTE_OUTLINED_SIGNED_FRAG = "hatch.frag" (HATCH_COVERAGE = "0", HATCH_OUTLINE = "1", TANGENT_SIGNED = "1");
    HATCH_COVERAGE_OUTLINED_FRAG = "hatch.frag" (HATCH_COVERAGE = "1", HATCH_OUTLINE = "1", TANGENT_SIGNED = "0");
    HATCH_COVERAGE_OUTLINED_SIGNED_FRAG = "hatch.frag" (HATCH_COVERAGE = "1", HATCH_OUTLINE = "1", TANGENT_SIGNED = "1");
    OUTLINE_VERT = "outline.vert";
    OUTLINE_R1_FRAG = "outline.frag" (OUTLINE_REACH = "1");
    OUTLINE_R2_FRAG = "outline.frag" (OUTLINE_REACH = "2");
    OUTLINE_WIDE_FRAG = "outline.frag" (OUTLINE_REACH = "0");
    HATCH_PAPER_FRAG = "baseline_floor.frag" (FLOOR_TONE = "1.0");
    BASELINE_FLOOR_FRAG = "baseline_floor.frag" (FLOOR_TONE = "0.5");
    BASELINE_TAM_FRAG = "baseline_tam.frag";
    BASELINE_DST_FRAG = "baseline_dst.frag";
}
