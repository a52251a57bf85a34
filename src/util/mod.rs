//! The lowest layer: the crate's error type, option names, bounded input reads,
//! the memory budget and all-or-nothing output writes. Imports nothing else from the crate.

pub mod budget;
pub mod error;
pub mod input;
pub mod names;
pub mod output;
