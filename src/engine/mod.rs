//! What a host drives: the per-style frame resources, [`Hatcher`] (records into a
//! host's command buffers), [`Renderer`] (headless) and the view mesh.

mod prepass;
mod renderer;
mod resources;
pub mod view_mesh;

pub use prepass::{
    hidden_shaded, prepass_pays, DEPTH_FRAGMENT_NS, SHADE_FRAGMENT_NS, SHADE_LAYER_NS, TRIANGLE_NS,
};
pub use renderer::{
    Frame, FrameSkips, FrameTimings, Hatcher, HatcherDesc, HeldView, Prepared, Renderer,
};
pub use resources::{CoverageUpdate, StyleResources};
