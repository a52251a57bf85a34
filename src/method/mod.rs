//! The method without a GPU: seed sets, stroke textures, styles, the tone
//! calibration and the reach of a draw (which layers a pixel can need).

pub mod calibration;
pub mod reach;
pub mod seeds;
pub mod stroke;
pub mod style;
