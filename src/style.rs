//! The artistic parameters of the hatching: density, and per layer its seed set,
//! stroke angle and stroke size.

use crate::error::{Error, Result};
use crate::names::named;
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

/// The named styles (`--preset`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
pub enum Preset {
    /// Pencil cross-hatching: 4 layers at 45/135/90/0 degrees, 30 x 3 px strokes.
    Pencil,
    /// Ink cross-hatching: thinner, longer strokes, denser, sequential fading.
    Ink,
    /// Sparse: 2 layers of long strokes, 16 seeds each.
    Sparse,
}

named!(Preset, "style preset", {
    Pencil => "pencil",
    Ink => "ink",
    Sparse => "sparse",
});

pub use crate::layout::{Fade, Modulate};

/// Fading modes and lighting a style file may set alongside the layers. The
/// hatching reads them through `HatchSettings::apply_look`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StyleLook {
    /// Fading over tone.
    pub tone_fade: Fade,
    /// Fading over level of detail.
    pub lod_fade: Fade,
    /// What fading modulates.
    pub modulate: Modulate,
    /// Direction towards the light (`None`: the scene's default light).
    pub light_dir: Option<[f64; 3]>,
    /// Ambient light (`None`: the scene's default).
    pub ambient: Option<f64>,
}

impl Default for StyleLook {
    /// Simultaneous fading of opacity over tone and level of detail, the scene's
    /// light.
    fn default() -> Self {
        Self {
            tone_fade: Fade::Simultaneous,
            lod_fade: Fade::Simultaneous,
            modulate: Modulate::Opacity,
            light_dir: None,
            ambient: None,
        }
    }
}

impl Preset {
    /// The preset's style (with `seeds` per layer where the preset does not fix it).
    pub fn style(self, seeds_per_layer: u64, rng_seed: u64) -> Result<(Style, StyleLook)> {
        match self {
            Preset::Pencil => Ok((
                Style::cross_hatch(seeds_per_layer, 4, rng_seed)?,
                StyleLook::default(),
            )),
            Preset::Ink => {
                let mut style = Style::cross_hatch(seeds_per_layer, 4, rng_seed)?;
                style.density = 1.0 / 112.0;
                for l in &mut style.layers {
                    l.stroke_px = [40.0, 2.0];
                }
                style.validate()?;
                Ok((
                    style,
                    StyleLook {
                        tone_fade: Fade::Sequential,
                        lod_fade: Fade::Sequential,
                        ..StyleLook::default()
                    },
                ))
            }
            Preset::Sparse => {
                let mut style = Style::cross_hatch(16, 2, rng_seed)?;
                style.density = 1.0 / 128.0;
                for l in &mut style.layers {
                    l.stroke_px = [48.0, 3.5];
                }
                style.validate()?;
                Ok((style, StyleLook::default()))
            }
        }
    }
}

/// One layer of a style file.
#[derive(Debug, serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct LayerFile {
    seeds: u64,
    angle_deg: f64,
    stroke_px: [f64; 2],
    tone_range: [f64; 2],
    #[serde(default)]
    stroke: Option<String>,
    #[serde(default)]
    rng_seed: Option<u64>,
    #[serde(default = "default_candidates")]
    candidates: u32,
}

fn default_candidates() -> u32 {
    8
}

/// A style file (JSON), documented in docs/styles.md.
#[derive(Debug, serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct StyleFile {
    density: f64,
    layers: Vec<LayerFile>,
    #[serde(default)]
    tone_fade: Option<Fade>,
    #[serde(default)]
    lod_fade: Option<Fade>,
    #[serde(default)]
    modulate: Option<Modulate>,
    #[serde(default)]
    light_dir: Option<[f64; 3]>,
    #[serde(default)]
    ambient: Option<f64>,
}

impl Style {
    /// Reads a style file (JSON; see docs/styles.md). Errors name the file and the
    /// field. Relative stroke PNG paths are relative to the file.
    pub fn from_file(path: &std::path::Path) -> Result<(Style, StyleLook)> {
        let where_ = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|source| Error::Io {
            action: "read",
            path: where_.clone(),
            source,
        })?;
        let file: StyleFile = serde_json::from_str(&text)
            .map_err(|e| Error::invalid(format!("style file {where_}"), e.to_string()))?;
        let dir = path.parent().unwrap_or(std::path::Path::new("."));
        let mut layers = Vec::with_capacity(file.layers.len());
        for (i, l) in file.layers.iter().enumerate() {
            let field = |f: &str| format!("style file {where_}: layers[{i}].{f}");
            let order = seeds::order_for_count(l.seeds)
                .map_err(|e| Error::invalid(field("seeds"), e.to_string()))?;
            let (set, _) =
                seeds::select_best(order, l.candidates, l.rng_seed.unwrap_or(i as u64 + 1))
                    .map_err(|e| Error::invalid(field("candidates"), e.to_string()))?;
            let stroke = match l.stroke.as_deref() {
                None | Some("pencil") => StrokeSource::Pencil,
                Some(p) => {
                    let full = dir.join(p);
                    if !full.is_file() {
                        return Err(Error::invalid(
                            field("stroke"),
                            format!("{} is not a readable PNG file", full.display()),
                        ));
                    }
                    StrokeSource::Png(full)
                }
            };
            layers.push(LayerStyle {
                seeds: set,
                angle_deg: l.angle_deg,
                stroke_px: l.stroke_px,
                tone_range: l.tone_range,
                stroke,
            });
        }
        let style = Style {
            density: file.density,
            layers,
        };
        style
            .validate()
            .map_err(|e| Error::invalid(format!("style file {where_}"), e.to_string()))?;
        let d = StyleLook::default();
        let look = StyleLook {
            tone_fade: file.tone_fade.unwrap_or(d.tone_fade),
            lod_fade: file.lod_fade.unwrap_or(d.lod_fade),
            modulate: file.modulate.unwrap_or(d.modulate),
            light_dir: file.light_dir,
            ambient: file.ambient,
        };
        if let Some(l) = look.light_dir {
            let len = l.iter().map(|v| v * v).sum::<f64>().sqrt();
            if !(len.is_finite() && len > 0.0) {
                return Err(Error::invalid(
                    format!("style file {where_}: light_dir"),
                    format!("{l:?} has no direction: expected a finite, non-zero vector"),
                ));
            }
        }
        if let Some(a) = look.ambient.filter(|a| !(0.0..=1.0).contains(a)) {
            return Err(Error::invalid(
                format!("style file {where_}: ambient"),
                format!("{a} is outside 0..=1"),
            ));
        }
        Ok((style, look))
    }
}
