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
//! # Guide: the passes in your engine
//!
//! This is the flow of `examples/host_engine.rs`, which plays a host engine.
//!
//! 1. **Device.** Enable what [`gpu::Requirements`] lists (Vulkan 1.3 with
//!    [`gpu::Requirements::features13`], [`gpu::Requirements::DEVICE_EXTENSIONS`])
//!    on your device, then borrow it: `unsafe { Context::from_raw(&entry, instance,
//!    physical, device, family, queue, debug_utils_enabled) }`. (Headless tools use
//!    [`gpu::Context::new`] instead, which owns everything and can turn on the
//!    validation layer with synchronization validation.)
//! 2. **Style.** A [`style::Style`] holds the density `F` and per layer a de Bruijn
//!    [`seeds::SeedSet`], stroke angle, size, tone range and stroke texture
//!    ([`style::Style::cross_hatch`], [`style::Preset`], [`style::Style::from_file`]).
//! 3. **Resources, once per style**, outside any recording:
//!    [`seed_gpu::SeedBuffers`] (bit strings and seed table),
//!    [`stroke::TextureArray::new`] (stroke textures), and for the coverage path a
//!    [`coverage::CoverageTexture`] from a [`coverage::CoveragePlan`]; the per-layer
//!    table [`hatch::layer_params`] and per-frame [`hatch::frame_params`] go into two
//!    storage buffers you own.
//! 4. **Passes, once**: [`coverage::CoverageBuildPass`],
//!    [`coverage::CoverageCompactPass`] and [`hatch::HatchPass`] (brute force or
//!    coverage variant, for your color format).
//! 5. **Record** into your command buffer: when the style changed,
//!    [`coverage::CoverageTexture::record`] (both compute passes, the barrier between
//!    them and the barrier to fragment reads); then, inside your dynamic rendering,
//!    [`hatch::HatchPass::record`] with a [`hatch::HatchIo`] of raw handles. Each
//!    pass lists its reads and writes in `ACCESSES`, as [`gpu::ResourceAccess`]
//!    values, for your render graph; [`gpu::barrier`] has sync2 helpers otherwise.
//! 6. **Submit** yourself. Nothing in rptam waits or submits while recording.
//!
//! Without an engine, [`hatch::Renderer`] does all of this headless (and
//! [`hatch::Hatcher`] records it into any target, as the viewer does with its
//! swapchain); it rebuilds style resources and the coverage only when the style
//! changes and never builds coverage on the brute-force path.
//!
//! The method and its formulas: `docs/hatching.md`, `docs/coverage.md`,
//! `docs/seeds.md`; measured figures: `BENCHMARKS.md`.

#![deny(unsafe_op_in_unsafe_fn)]
#![warn(missing_docs)]

pub mod baseline;
pub mod camera;
pub mod coverage;
pub mod error;
pub mod gpu;
pub mod hatch;
pub mod layout;
pub mod mesh;
pub mod model;
pub mod names;
pub mod output;
pub mod plane;
pub mod reference;
pub mod scene;
pub mod seed_gpu;
pub mod seeds;
pub mod shaders;
pub mod smoke;
pub mod stroke;
pub mod style;

pub use error::{Error, Result};
