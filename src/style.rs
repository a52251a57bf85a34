//! The artistic parameters of the hatching: density, and per layer its seed set,
//! stroke angle and stroke size.

use crate::error::{Error, Result};
use crate::seeds::{self, SeedSet};
use crate::stroke::StrokeSource;

/// One hatching layer.
#[derive(Clone, Debug, PartialEq)]
pub struct LayerStyle {
    /// The layer's seed set (its own de Bruijn sequence).
    pub seeds: SeedSet,
    /// Stroke direction in seed space, degrees counter-clockwise from the u axis.
    pub angle_deg: f64,
    /// Stroke size `e` on screen at the dense level (m = 0): (length, width) in pixels.
    pub stroke_px: [f64; 2],
    /// The part [from, to] of the tone range (0 = white, 1 = full ink) this layer
    /// covers: below `from` it costs nothing, above `to` it is fully drawn.
    pub tone_range: [f64; 2],
    /// The stroke texture.
    pub stroke: StrokeSource,
}

/// A complete hatching style.
#[derive(Clone, Debug, PartialEq)]
pub struct Style {
    /// `F`: seed-space length per viewport pixel. A seed tile (N seeds) spans `1/F`
    /// pixels on screen at an exact level; lower F means denser strokes.
    pub density: f64,
    /// The layers, drawn in order.
    pub layers: Vec<LayerStyle>,
}

impl Style {
    /// The default cross-hatching: `layers` layers of `seeds_per_layer` seeds at
    /// angles 45, 135, 90 and 0 degrees (repeating), pencil strokes 30 x 3 px,
    /// F = 1/96, the tone range split evenly over the layers.
    pub fn cross_hatch(seeds_per_layer: u64, layers: u32, rng_seed: u64) -> Result<Self> {
        let order = seeds::order_for_count(seeds_per_layer)?;
        let sets = seeds::layer_sets(layers, order, 8, rng_seed)?;
        const ANGLES: [f64; 4] = [45.0, 135.0, 90.0, 0.0];
        let layers = sets
            .into_iter()
            .enumerate()
            .map(|(i, seeds)| LayerStyle {
                seeds,
                angle_deg: ANGLES[i % 4],
                stroke_px: [30.0, 3.0],
                tone_range: [
                    i as f64 / f64::from(layers),
                    (i + 1) as f64 / f64::from(layers),
                ],
                stroke: StrokeSource::Pencil,
            })
            .collect();
        let style = Self {
            density: 1.0 / 96.0,
            layers,
        };
        style.validate()?;
        Ok(style)
    }

    /// Checks every value; errors name the layer and field.
    pub fn validate(&self) -> Result<()> {
        if !(self.density.is_finite() && self.density > 0.0) {
            return Err(Error::invalid(
                "style density F",
                format!("{} is not a positive number", self.density),
            ));
        }
        let max = crate::layout::MAX_LAYERS as usize;
        if self.layers.is_empty() || self.layers.len() > max {
            return Err(Error::invalid(
                "style layers",
                format!("{} layers; expected 1 to {max}", self.layers.len()),
            ));
        }
        for (i, layer) in self.layers.iter().enumerate() {
            let [t0, t1] = layer.tone_range;
            if !(t0.is_finite()
                && t1.is_finite()
                && (0.0..=1.0).contains(&t0)
                && (0.0..=1.0).contains(&t1)
                && t0 < t1)
            {
                return Err(Error::invalid(
                    format!("layer {i} tone range"),
                    format!(
                        "{:?} must be [from, to] with 0 <= from < to <= 1",
                        layer.tone_range
                    ),
                ));
            }
            if !layer.angle_deg.is_finite() {
                return Err(Error::invalid(
                    format!("layer {i} angle"),
                    "must be a finite number of degrees",
                ));
            }
            if !layer.stroke_px.iter().all(|&e| e.is_finite() && e > 0.0) {
                return Err(Error::invalid(
                    format!("layer {i} stroke size"),
                    format!(
                        "{:?} must be two positive pixel sizes (length, width)",
                        layer.stroke_px
                    ),
                ));
            }
        }
        Ok(())
    }

    /// Largest seed count of any layer.
    pub fn max_seeds(&self) -> usize {
        self.layers.iter().map(|l| l.seeds.len()).max().unwrap_or(0)
    }
}
