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
