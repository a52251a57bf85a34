//! The method without a GPU: seed sets, stroke textures, styles, the frame settings,
//! the coverage texture's plan, the CPU mirror of the shading, the tone calibration
//! and the reach of a draw (which layers a pixel can need).

pub mod calibration;
pub mod coverage;
pub mod reach;
pub mod seeds;
pub mod settings;
pub mod shading;
pub mod stroke;
pub mod style;
