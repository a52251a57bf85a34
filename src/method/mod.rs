//! The method without a GPU: seed sets, stroke textures, styles, the tone
//! calibration, the reach of a draw (which layers a pixel can need) and whether
//! a frame's depth pre-pass pays.

pub mod calibration;
pub mod prepass;
pub mod reach;
pub mod seeds;
pub mod stroke;
pub mod style;
