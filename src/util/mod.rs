//! The lowest layer: the crate's error type, option names, bounded input reads and
//! all-or-nothing output writes. Imports nothing else from the crate.

pub mod error;
pub(crate) mod input;
pub mod names;
pub mod output;
