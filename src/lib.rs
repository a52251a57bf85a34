//! # rptam: Recursive Procedural Tonal Art Maps on raw Vulkan
//!
//! Real-time procedural hatching after Szécsi and Szirányi, "Recursive Procedural
//! Tonal Art Maps" (WSCG 2014): self-similar seed sets from quaternary de Bruijn
//! sequences, a per-pixel level of detail that allows unbounded zoom, and a coverage
//! texture so that each pixel shades only the strokes that touch it.
//!
//! The crate is a thin Vulkan backend ([`gpu`]) plus passes that record into a
//! caller's command buffer and never submit, wait or allocate while recording.
//! Everything GPU-side has a CPU reference next to it.
//!
//! # Layers
//!
//! One module per layer, lowest first; a layer names only the layers below it
//! (`scripts/check-layers.sh` checks this in CI):
//!
//! | module | holds |
//! |---|---|
//! | [`gpu`] | the thin Vulkan backend; the GPU struct layouts and the pass declarations ([`gpu::layout`]) |
//! | [`scene`] | what is drawn: meshes and [`scene::mesh::Draw`], the BVH, camera, analytic plane, materials, model loading |
//! | [`method`] | the method without a GPU: seeds, strokes, styles, settings, the coverage plan, the CPU mirror of the shading, the calibration, the reach of a draw |
//! | [`passes`] | the GPU passes an engine records: seed buffers, coverage, hatching, outline, baselines |
//! | [`engine`] | what a host drives: [`engine::Hatcher`], [`engine::Renderer`], the per-style resources, the view mesh |
//! | [`reference`](mod@reference) | the CPU f64 renderers every GPU result is compared with (beside `engine`, above `method`) |
//!
//! Below them a hidden `util` layer (the error type, option names, bounded reads,
//! output files); above them the `rptam` tool (`src/cli/`, a separate binary).
//!
//! # Guide: the passes in your engine
//!
//! This is the flow of `examples/host_engine.rs`, which plays a host engine with
//! its own device, attachment formats, vertex buffers and two frames in flight.
//!
//! 1. **Device.** Enable what [`gpu::Requirements`] lists (Vulkan 1.3 with
//!    [`gpu::Requirements::features13`], [`gpu::Requirements::DEVICE_EXTENSIONS`])
//!    on your device, then borrow it: `unsafe { Context::from_raw(&entry, instance,
//!    physical, device, family, queue, debug_utils_enabled) }`. (Headless tools use
//!    [`gpu::Context::new`] instead, which owns everything and can turn on the
//!    validation layer with synchronization validation.)
//! 2. **Style.** A [`method::style::Style`] holds the density `F` and per layer a de Bruijn
//!    [`method::seeds::SeedSet`], stroke angle, size, tone range and stroke texture
//!    ([`method::style::Style::cross_hatch`], [`method::style::Preset`], [`method::style::Style::from_file`]).
//! 3. **The easy way: [`engine::Hatcher`].** Made once with a [`engine::HatcherDesc`]
//!    (your color and depth formats, your number of frames in flight). Per frame,
//!    after waiting for that frame slot's fence: `prepare` (rebuilds the style
//!    resources only when the style changes and plans the coverage build only when
//!    the style or coverage parameters change; never on the brute-force path),
//!    `record_coverage` outside your rendering, `record_draw` inside it, with a
//!    [`scene::mesh::Draw`] of your own vertex and index buffers ([`scene::mesh::MeshIo`], in the
//!    [`scene::mesh::Vertex`] layout). Resources replaced by a style change are destroyed
//!    only once no frame in flight can read them. With an outline
//!    ([`method::style::Outline`] in the settings), the hatching's rendering gets the
//!    outline surface as a second color attachment and `record_outline` follows it
//!    in a second rendering ([`gpu::Attachments::begin_outline_rendering`]).
//! 4. **The explicit way: the passes.** [`engine::StyleResources`] (seeds, strokes,
//!    layer table, coverage texture; a documented lifetime) plus the passes
//!    [`passes::coverage::CoverageBuildPass`], [`passes::coverage::CoverageCompactPass`] and
//!    [`passes::hatch::HatchPass`], each recorded by an `unsafe fn record` that never
//!    submits, waits or allocates. Each pass is declared once
//!    ([`gpu::interface::PassInterface`], in `src/gpu/layout/passes.rs`): its layout,
//!    its typed descriptor struct, its GLSL declarations and the access list
//!    [`gpu::interface::PassInterface::accesses`] all come from that declaration,
//!    so a render graph can place every barrier from it (as `tests/embedding.rs`
//!    does); [`gpu::barrier`] has sync2 helpers otherwise.
//! 5. **Submit** yourself. Nothing in rptam waits or submits while recording.
//!
//! Without an engine, [`engine::Renderer`] does all of this headless.
//!
//! The method and its formulas: `docs/hatching.md`, `docs/coverage.md`,
//! `docs/seeds.md`, and `docs/method.md` for the paper's method in this project's
//! words; measured figures: `BENCHMARKS.md`.

#![deny(unsafe_op_in_unsafe_fn)]
#![warn(missing_docs)]

// The layers, lowest first (README, "Layout"; scripts/check-layers.sh keeps a lower
// layer from naming a higher one). Each type has one documented path, in the layer
// that defines it; the crate root adds only `Error` and `Result`.
#[doc(hidden)]
pub mod util;

pub mod gpu;

pub mod scene;

pub mod method;

pub mod passes;

pub mod engine;

pub mod reference;

pub use util::error::{Error, Result};

// The option names of every layer, checked together (util::names cannot name the
// layers above it).
#[cfg(test)]
mod tests {
    use crate::gpu::layout::LodMode;
    use crate::method::settings::ShadingPath;
    use crate::method::style::{Fade, Modulate, Preset};
    use crate::passes::baseline::BaselineKind;
    use crate::util::names::Named;

    fn round_trips<
        T: Named + std::fmt::Display + std::str::FromStr + PartialEq + std::fmt::Debug,
    >() {
        for &v in T::ALL {
            assert_eq!(v.to_string(), v.name());
            assert_eq!(v.name().parse::<T>().ok(), Some(v));
        }
    }

    #[test]
    fn every_name_round_trips() {
        round_trips::<ShadingPath>();
        round_trips::<LodMode>();
        round_trips::<Fade>();
        round_trips::<Modulate>();
        round_trips::<Preset>();
        round_trips::<BaselineKind>();
    }

    #[test]
    fn names_match_the_style_file_spelling() {
        // Style files spell fading and modulation with serde's kebab-case names.
        for &f in Fade::ALL {
            assert_eq!(serde_json::to_string(&f).unwrap(), format!("\"{f}\""));
        }
        for &m in Modulate::ALL {
            assert_eq!(serde_json::to_string(&m).unwrap(), format!("\"{m}\""));
        }
    }

    #[test]
    fn unknown_names_list_the_choices() {
        let e = "zigzag".parse::<ShadingPath>().unwrap_err().to_string();
        assert_eq!(
            e,
            "invalid shading path: `zigzag` is not one of: brute-force, coverage"
        );
    }
}

// The module paths from before the layer folders, kept so that code written against
// them still compiles. Hidden from the docs; new code names the layer paths.
#[doc(hidden)]
pub use engine::view_mesh;
#[doc(hidden)]
pub use gpu::{layout, shaders, smoke};
#[doc(hidden)]
pub use method::{seeds, stroke, style};
#[doc(hidden)]
pub use passes::baseline;
#[doc(hidden)]
pub use reference::tone_ramp;
#[doc(hidden)]
pub use scene::{bvh, camera, material, mesh, model, plane};
#[doc(hidden)]
pub use util::{error, input, names, output};

/// The old `calibration` module.
#[doc(hidden)]
pub mod calibration {
    pub use crate::method::calibration::*;
    pub use crate::method::settings::ToneCurve;
}

/// The old `seed_gpu` module.
#[doc(hidden)]
pub mod seed_gpu {
    pub use crate::method::seeds::PackedSeeds;
    pub use crate::passes::seed_gpu::*;
}

/// The old `coverage` module: the coverage passes, their plan and their CPU reference.
#[doc(hidden)]
pub mod coverage {
    pub use crate::method::coverage::{CoverageDesc, CoveragePlan, FOOTPRINT_MARGIN};
    pub use crate::passes::coverage::*;
    /// The old `coverage::reference` module.
    pub mod reference {
        pub use crate::method::coverage::CoverageData;
        pub use crate::reference::coverage::*;
    }
}

/// The old `outline` module: the outline pass, its settings and its CPU reference.
#[doc(hidden)]
pub mod outline {
    pub use crate::method::style::{Outline, DEPTH_JUMP, MAX_WIDTH_PX};
    pub use crate::passes::outline::*;
    pub use crate::reference::outline as reference;
}

/// The old `hatch` module: the hatching pass, its settings, the reach of a draw and
/// the engine.
#[doc(hidden)]
pub mod hatch {
    pub use crate::engine::{
        hidden_shaded, prepass_pays, DEPTH_FRAGMENT_NS, SHADE_FRAGMENT_NS, SHADE_LAYER_NS,
        TRIANGLE_NS,
    };
    pub use crate::engine::{
        CoverageUpdate, Frame, FrameSkips, FrameTimings, Hatcher, HatcherDesc, HeldView, Prepared,
        Renderer, StyleResources,
    };
    pub use crate::gpu::layout::LodMode;
    pub use crate::method::reach::{layer_mask, shaded_layers, tone_bound, Reach, REACH_MARGIN};
    pub use crate::method::settings::{HatchSettings, ShadingPath, ToneCurve};
    pub use crate::method::style::{Fade, Modulate};
    pub use crate::passes::hatch::*;
    pub use crate::scene::mesh::Draw;
}
