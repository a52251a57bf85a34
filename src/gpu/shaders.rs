//! SPIR-V of every shader in `shaders/`, compiled by build.rs.
//!
//! Each constant is a `&[u32]`, so the words are 4-byte aligned by construction.

include!(concat!(env!("OUT_DIR"), "/shaders.rs"));
