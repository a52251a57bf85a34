//! What a host drives: the per-style frame resources, [`Hatcher`] (records into a
//! host's command buffers), [`Renderer`] (headless) and the view mesh.

mod renderer;
mod resources;
pub mod view_mesh;

pub use renderer::{
    Draw, Frame, FrameSkips, FrameTimings, Hatcher, HatcherDesc, Prepared, Renderer,
};
pub use resources::{CoverageUpdate, StyleResources};
