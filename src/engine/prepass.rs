//! Whether the depth pre-pass pays for a frame ([`HatchSettings::depth_prepass`]):
//! it draws the geometry once more (depth only, a constant colour) so that the
//! hatching shader runs once per visible pixel; without it the hatching shades
//! every fragment that passes the depth test when it is drawn, hidden ones
//! included. The image is the same either way, so the choice is by cost alone.
//!
//! The estimate ([`Overdraw`]): with depth complexity `d` (fragments per covered
//! pixel) drawn in no particular depth order, a pixel's `k`-th fragment passes the
//! depth test with probability `1/k`, so about `covered * (H(d) - 1) ~ covered *
//! ln d` hidden fragments are shaded without the pre-pass. The pre-pass costs a
//! pass over the triangles and their fragments. The costs per triangle and per
//! fragment are lavapipe's (Mesa 22.3.6), measured with `rptam bench --scaling`
//! (see BENCHMARKS.md): on hardware GPUs geometry is far cheaper next to the
//! hatching shader, so the rule errs towards the pre-pass there.
//!
//! [`HatchSettings::depth_prepass`]: super::HatchSettings::depth_prepass

use crate::scene::mesh::Overdraw;

/// The pre-pass's cost per triangle, in nanoseconds (vertex shading, setup and
/// binning of a triangle; lavapipe).
pub const TRIANGLE_NS: f64 = 100.0;
/// The pre-pass's cost per fragment (depth test and a constant colour), ns.
pub const DEPTH_FRAGMENT_NS: f64 = 20.0;
/// The hatching shader's cost per fragment with no layer shaded (the tone, the
/// paper), ns.
pub const SHADE_FRAGMENT_NS: f64 = 150.0;
/// What each shaded layer adds to the hatching shader per fragment, ns. With the
/// two above, 4 layers cost 5.5 triangles of the pre-pass per hidden fragment: the
/// measured break-even lies between 16k and 262k triangles for the teapot and
/// between 262k and 1M for the torus at 640x400 (BENCHMARKS.md), which bounds the
/// ratio to 4.7..6.8 by the estimate of the hidden fragments.
pub const SHADE_LAYER_NS: f64 = 100.0;

/// The hidden fragments the hatching shades without the pre-pass, estimated from
/// `overdraw` (see the module documentation).
pub fn hidden_shaded(overdraw: &Overdraw) -> f64 {
    overdraw.covered * overdraw.depth_complexity().ln()
}

/// Whether the pre-pass costs less than the hidden fragments it saves the hatching
/// shader, which shades `layers` layers.
pub fn prepass_pays(overdraw: &Overdraw, layers: u32) -> bool {
    let saved = hidden_shaded(overdraw) * (SHADE_FRAGMENT_NS + f64::from(layers) * SHADE_LAYER_NS);
    let cost = overdraw.triangles as f64 * TRIANGLE_NS + overdraw.fragments * DEPTH_FRAGMENT_NS;
    saved > cost
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pays_with_overdraw_not_with_geometry() {
        // A few large triangles stacked 4 deep over 100k pixels: pays.
        let stacked = Overdraw {
            triangles: 8,
            fragments: 400_000.0,
            covered: 100_000.0,
        };
        assert!(prepass_pays(&stacked, 4));
        // No overdraw: never pays, however cheap the geometry.
        let flat = Overdraw {
            fragments: 100_000.0,
            ..stacked
        };
        assert!(!prepass_pays(&flat, 4));
        // A million triangles, twice over the same pixels: does not pay.
        let dense = Overdraw {
            triangles: 1 << 20,
            fragments: 200_000.0,
            covered: 100_000.0,
        };
        assert!(!prepass_pays(&dense, 4));
        // Nothing covered: nothing to save.
        assert!(!prepass_pays(&Overdraw::default(), 4));
    }
}
