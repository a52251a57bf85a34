//! The artistic parameters of the hatching: density, and per layer its seed set,
//! stroke angle and stroke size.

use crate::gpu::layout::OutlineParams;
use crate::method::seeds::{self, SeedSet};
use crate::method::stroke::StrokeSource;
use crate::util::error::{quote, shorten, Error, Result};
use crate::util::names::named;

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
        let max = crate::gpu::layout::MAX_LAYERS as usize;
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
    /// Pencil cross-hatching: 4 layers at 45/135/90/0 degrees, 30 x 4 px strokes,
    /// F = 1/80, interleaved fading (a quarter of the strokes in transition).
    Pencil,
    /// Ink cross-hatching: longer strokes (40 x 4 px), F = 1/96, sequential fading.
    Ink,
    /// Sparse: 2 layers of long strokes, 16 seeds each, with the fill for the dark
    /// tones.
    Sparse,
}

named!(Preset, "style preset", {
    Pencil => "pencil",
    Ink => "ink",
    Sparse => "sparse",
});

pub use crate::gpu::layout::{Fade, Modulate};

/// Depth jump (relative to the inverse depth) that makes a silhouette where one
/// part of the surface is in front of another, on top of twice the local step.
pub const DEPTH_JUMP: f64 = 0.01;

/// Widest line, in pixels.
pub const MAX_WIDTH_PX: f64 = 8.0;

/// The outline of a style: line width and crease angle.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Outline {
    /// Line width in pixels (0.25 to 8).
    #[serde(default = "default_width")]
    pub width_px: f64,
    /// Neighbouring normals further apart than this angle (degrees, 0 to 180; 180:
    /// no creases) make a crease line.
    #[serde(default = "default_crease")]
    pub crease_deg: f64,
}

fn default_width() -> f64 {
    1.5
}

fn default_crease() -> f64 {
    40.0
}

impl Default for Outline {
    /// 1.5-pixel lines, creases above 40 degrees.
    fn default() -> Self {
        Self {
            width_px: default_width(),
            crease_deg: default_crease(),
        }
    }
}

impl Outline {
    /// Checks the ranges; `what` names the value in the error.
    pub fn validate(&self, what: &str) -> Result<()> {
        if !(0.25..=MAX_WIDTH_PX).contains(&self.width_px) {
            return Err(Error::invalid(
                format!("{what}.width_px"),
                format!("{} is outside 0.25..={MAX_WIDTH_PX}", self.width_px),
            ));
        }
        if !(self.crease_deg > 0.0 && self.crease_deg <= 180.0) {
            return Err(Error::invalid(
                format!("{what}.crease_deg"),
                format!("{} is outside (0, 180]", self.crease_deg),
            ));
        }
        Ok(())
    }

    /// The outline pass's push constants.
    pub fn params(&self) -> OutlineParams {
        OutlineParams {
            width_px: self.width_px as f32,
            crease_cos: self.crease_deg.to_radians().cos() as f32,
            depth_jump: DEPTH_JUMP as f32,
            _pad0: 0,
        }
    }

    /// How many pixels around each pixel the edge search reaches:
    /// ceil(width_px / 2), at least 1. The outline shader has a module for reach 1
    /// and 2 (lines up to 4 pixels wide) and one for wider lines.
    pub fn reach(&self) -> u32 {
        ((self.width_px * 0.5).ceil() as u32).max(1)
    }
}

/// Margin (seed-space units) added to footprints so that f32 rounding in the build
/// and in the shading can never make the coverage miss a stroke. Texels are at
/// least 1/1024 wide, so the margin adds far less than a texel.
pub const FOOTPRINT_MARGIN: f64 = 1.0 / (1u64 << 20) as f64;

/// The footprint of a layer's largest stroke in seed space.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StrokeFit {
    /// The stroke direction (cos, sin of the layer angle).
    pub dir: [f64; 2],
    /// Half length and half width (density F times the stroke size).
    pub half: [f64; 2],
    /// Half extents of its axis-aligned box, margin included.
    pub aabb: [f64; 2],
}

/// The stroke-fit rule of layer `i`: its largest stroke (F times the stroke size, at
/// its angle) must fit in a seed tile, or the nearest-instance rule would cut it.
/// Depends on the style's values only, so it is checked before any seed set is
/// built (style files) as well as by the coverage plan.
pub fn stroke_fit(
    i: usize,
    density: f64,
    stroke_px: [f64; 2],
    angle_deg: f64,
) -> Result<StrokeFit> {
    let theta = angle_deg.to_radians();
    let dir = [theta.cos(), theta.sin()];
    let half = [density * stroke_px[0], density * stroke_px[1]];
    let aabb = [
        half[0] * dir[0].abs() + half[1] * dir[1].abs() + FOOTPRINT_MARGIN,
        half[0] * dir[1].abs() + half[1] * dir[0].abs() + FOOTPRINT_MARGIN,
    ];
    if aabb[0] > 0.5 || aabb[1] > 0.5 {
        return Err(Error::invalid(
            format!("layer {i} stroke size"),
            format!(
                "the largest stroke (2 F e = {:.3} x {:.3} of a seed tile at {} degrees) does not fit in the \
                 seed tile, so the nearest-instance rule would cut it: lower the density F ({}) or the \
                 stroke size {:?} px so that F * length stays below about 0.5",
                2.0 * half[0],
                2.0 * half[1],
                angle_deg,
                density,
                stroke_px
            ),
        ));
    }
    Ok(StrokeFit { dir, half, aabb })
}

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
    /// Fraction of a layer's strokes in transition at any moment for
    /// [`Fade::Interleaved`] (0..=1; one stroke at least, all at 1).
    pub interleave: f64,
    /// A flat wash under the strokes for tones beyond what the strokes reach
    /// (calibrated tones only).
    pub tone_fill: bool,
    /// Direction towards the light (`None`: the scene's default light).
    pub light_dir: Option<[f64; 3]>,
    /// Ambient light (`None`: the scene's default).
    pub ambient: Option<f64>,
    /// Silhouette and crease lines (`None`: as the scene or command line says).
    pub outline: Option<Outline>,
}

impl Default for StyleLook {
    /// Simultaneous fading of opacity over tone and level of detail, the scene's
    /// light.
    fn default() -> Self {
        Self {
            tone_fade: Fade::Simultaneous,
            lod_fade: Fade::Simultaneous,
            modulate: Modulate::Opacity,
            interleave: 0.25,
            tone_fill: false,
            light_dir: None,
            ambient: None,
            outline: None,
        }
    }
}

impl Preset {
    /// The preset's style (with `seeds` per layer where the preset does not fix it).
    pub fn style(self, seeds_per_layer: u64, rng_seed: u64) -> Result<(Style, StyleLook)> {
        match self {
            // Stroke sizes and densities are chosen so that the strokes alone
            // reach a mean ink of 0.95 at tone 1 (docs/styles.md).
            Preset::Pencil => {
                let mut style = Style::cross_hatch(seeds_per_layer, 4, rng_seed)?;
                style.density = 1.0 / 80.0;
                for l in &mut style.layers {
                    l.stroke_px = [30.0, 4.0];
                }
                style.validate()?;
                // A quarter of the strokes in transition at a time: whole strokes
                // that come and go, as in a drawing, without popping.
                Ok((
                    style,
                    StyleLook {
                        tone_fade: Fade::Interleaved,
                        lod_fade: Fade::Interleaved,
                        ..StyleLook::default()
                    },
                ))
            }
            Preset::Ink => {
                let mut style = Style::cross_hatch(seeds_per_layer, 4, rng_seed)?;
                style.density = 1.0 / 96.0;
                for l in &mut style.layers {
                    l.stroke_px = [40.0, 4.0];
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
                // Its few strokes reach little ink: the fill shades the dark tones.
                Ok((
                    style,
                    StyleLook {
                        tone_fill: true,
                        ..StyleLook::default()
                    },
                ))
            }
        }
    }
}

/// One layer of a style file.
#[derive(Clone, Debug, serde::Deserialize)]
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

/// The JSON of a style file (docs/styles.md).
#[derive(Clone, Debug, serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct StyleJson {
    density: f64,
    layers: Vec<LayerFile>,
    #[serde(default)]
    tone_fade: Option<Fade>,
    #[serde(default)]
    lod_fade: Option<Fade>,
    #[serde(default)]
    modulate: Option<Modulate>,
    #[serde(default)]
    interleave: Option<f64>,
    #[serde(default)]
    fill: Option<bool>,
    #[serde(default)]
    light_dir: Option<[f64; 3]>,
    #[serde(default)]
    ambient: Option<f64>,
    #[serde(default)]
    outline: Option<Outline>,
}

/// A style file parsed and checked (every count, range and field) before any work:
/// [`StyleFile::build`] then makes its seed sets. `Style::from_file` does both.
#[derive(Clone, Debug)]
pub struct StyleFile {
    /// The file's name in errors.
    name: String,
    json: StyleJson,
}

impl StyleFile {
    /// Parses and checks a style file's text; `name` names it in errors. Counts
    /// (layers, seeds per layer, candidates) are checked here, before any seed set
    /// is built; strings from the text are repeated in errors cut to 200 characters.
    pub fn parse(text: &str, name: &str) -> Result<Self> {
        let in_file = |what: String, why: String| Error::invalid(format!("style file {what}"), why);
        let json: StyleJson = serde_json::from_str(text)
            .map_err(|e| in_file(name.to_string(), shorten(&e.to_string())))?;
        let max = crate::gpu::layout::MAX_LAYERS as usize;
        if json.layers.is_empty() || json.layers.len() > max {
            return Err(in_file(
                format!("{name}: layers"),
                format!("{} layers; expected 1 to {max}", json.layers.len()),
            ));
        }
        for (i, l) in json.layers.iter().enumerate() {
            let field = |f: &str| format!("{name}: layers[{i}].{f}");
            seeds::order_for_count(l.seeds).map_err(|e| in_file(field("seeds"), e.to_string()))?;
            seeds::check_candidates(l.candidates)
                .map_err(|e| in_file(field("candidates"), e.to_string()))?;
        }
        let file = Self {
            name: name.to_string(),
            json,
        };
        // Every other value, on a style with placeholder seed sets.
        file.style_with(
            |_, _| Ok(SeedSet::from_digits(vec![0, 1, 2, 3])?),
            |_, _| Ok(StrokeSource::Pencil),
        )?;
        if let Some(a) = file.json.ambient.filter(|a| !(0.0..=1.0).contains(a)) {
            return Err(in_file(
                format!("{name}: ambient"),
                format!("{a} is outside 0..=1"),
            ));
        }
        if let Some(o) = &file.json.outline {
            o.validate(&format!("style file {name}: outline"))?;
        }
        if let Some(q) = file
            .json
            .interleave
            .filter(|q| !(q.is_finite() && (0.0..=1.0).contains(q)))
        {
            return Err(in_file(
                format!("{name}: interleave"),
                format!("{q} is outside 0..=1 (the fraction of strokes in transition)"),
            ));
        }
        if let Some(l) = file.json.light_dir {
            let len = l.iter().map(|v| v * v).sum::<f64>().sqrt();
            if !(len.is_finite() && len > 0.0) {
                return Err(in_file(
                    format!("{name}: light_dir"),
                    format!("{l:?} has no direction: expected a finite, non-zero vector"),
                ));
            }
        }
        Ok(file)
    }

    /// Builds the seed sets (best of `candidates` per layer) and finds the stroke PNGs,
    /// relative to `dir` (the file's folder). The stroke-fit rule and every stroke
    /// PNG (read and decoded) are checked first: seed selection of 8 layers of 1024
    /// seeds takes minutes.
    pub fn build(&self, dir: &std::path::Path) -> Result<(Style, StyleLook)> {
        for (i, l) in self.json.layers.iter().enumerate() {
            if l.stroke_px.iter().all(|&e| e.is_finite() && e > 0.0)
                && self.json.density.is_finite()
                && l.angle_deg.is_finite()
            {
                stroke_fit(i, self.json.density, l.stroke_px, l.angle_deg).map_err(|e| {
                    let why = match e {
                        Error::InvalidInput { why, .. } => why,
                        other => other.to_string(),
                    };
                    Error::invalid(
                        format!("style file {}: layers[{i}].stroke_px", self.name),
                        why,
                    )
                })?;
            }
            if let Some(p) = l.stroke.as_deref().filter(|&p| p != "pencil") {
                let full = dir.join(p);
                if full.is_file() {
                    crate::method::stroke::StrokeTexture::from_png(&full).map_err(|e| {
                        Error::invalid(
                            format!("style file {}: layers[{i}].stroke", self.name),
                            format!("cannot be used as a stroke: {e}"),
                        )
                    })?;
                }
            }
        }
        let style = self.style_with(
            |i, l| {
                let order = seeds::order_for_count(l.seeds)?;
                let (set, _) =
                    seeds::select_best(order, l.candidates, l.rng_seed.unwrap_or(i as u64 + 1))?;
                Ok(set)
            },
            |i, p| {
                let full = dir.join(p);
                if full.is_file() {
                    Ok(StrokeSource::Png(full))
                } else {
                    Err(Error::invalid(
                        format!("style file {}: layers[{i}].stroke", self.name),
                        format!(
                            "{} is not a readable PNG file",
                            quote(&full.display().to_string())
                        ),
                    ))
                }
            },
        )?;
        let d = StyleLook::default();
        let j = &self.json;
        let look = StyleLook {
            tone_fade: j.tone_fade.unwrap_or(d.tone_fade),
            lod_fade: j.lod_fade.unwrap_or(d.lod_fade),
            modulate: j.modulate.unwrap_or(d.modulate),
            interleave: j.interleave.unwrap_or(d.interleave),
            tone_fill: j.fill.unwrap_or(d.tone_fill),
            light_dir: j.light_dir,
            ambient: j.ambient,
            outline: j.outline,
        };
        Ok((style, look))
    }

    /// The style with each layer's seed set and PNG stroke from the given functions,
    /// validated.
    fn style_with(
        &self,
        seeds: impl Fn(usize, &LayerFile) -> Result<SeedSet>,
        png: impl Fn(usize, &str) -> Result<StrokeSource>,
    ) -> Result<Style> {
        let mut layers = Vec::with_capacity(self.json.layers.len());
        for (i, l) in self.json.layers.iter().enumerate() {
            let stroke = match l.stroke.as_deref() {
                None | Some("pencil") => StrokeSource::Pencil,
                Some(p) => png(i, p)?,
            };
            layers.push(LayerStyle {
                seeds: seeds(i, l)?,
                angle_deg: l.angle_deg,
                stroke_px: l.stroke_px,
                tone_range: l.tone_range,
                stroke,
            });
        }
        let style = Style {
            density: self.json.density,
            layers,
        };
        style
            .validate()
            .map_err(|e| Error::invalid(format!("style file {}", self.name), e.to_string()))?;
        Ok(style)
    }
}

impl Style {
    /// Reads a style file (JSON; see docs/styles.md): [`StyleFile::parse`], then
    /// [`StyleFile::build`]. Errors name the file and the field. Relative stroke PNG
    /// paths are relative to the file.
    pub fn from_file(path: &std::path::Path) -> Result<(Style, StyleLook)> {
        let name = path.display().to_string();
        let text = read_style_text(path).map_err(|source| Error::Io {
            action: "read",
            path: name.clone(),
            source,
        })?;
        let dir = path.parent().unwrap_or(std::path::Path::new("."));
        StyleFile::parse(&text, &name)?.build(dir)
    }
}

/// The most bytes of a style file (a full 8-layer style is under 2 KB).
pub const MAX_STYLE_FILE_BYTES: u64 = 1 << 20;

/// A style file's text: a regular file of at most [`MAX_STYLE_FILE_BYTES`].
fn read_style_text(path: &std::path::Path) -> std::io::Result<String> {
    crate::util::input::read_text(path, MAX_STYLE_FILE_BYTES)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn corpus(name: &str) -> std::path::PathBuf {
        std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("tests/corpus")
            .join(name)
    }

    /// Counts past the limits are refused before any seed set is built (1000 layers of
    /// 1024 seeds took 17 minutes to refuse).
    #[test]
    fn counts_are_checked_before_any_work() {
        for (name, expected) in [
            (
                "style_1000_layers.json",
                "style_1000_layers.json: layers: 1000 layers; expected 1 to 8",
            ),
            (
                "style_too_many_candidates.json",
                "style_too_many_candidates.json: layers[1].candidates: candidate count (best of M) 1000000 is too large (expected 1 to 64)",
            ),
        ] {
            let start = std::time::Instant::now();
            let error = Style::from_file(&corpus(name)).unwrap_err().to_string();
            assert!(error.contains(expected), "{name}: {error}");
            assert!(start.elapsed().as_secs_f64() < 1.0, "{name}: {:?}", start.elapsed());
        }
    }

    #[test]
    fn parse_errors_name_the_field_and_cut_long_input() {
        let long = "x".repeat(100_000);
        let text = format!(r#"{{"density": 0.01, "tone_fade": "{long}", "layers": []}}"#);
        let error = StyleFile::parse(&text, "s.json").unwrap_err().to_string();
        assert!(error.len() < 1000, "{} bytes", error.len());
        assert!(
            error.starts_with("invalid style file s.json: unknown variant `xxx"),
            "{error}"
        );
        let text = r#"{"density": 0.01, "layers": [{"seeds": 60, "angle_deg": 0, "stroke_px": [30, 3], "tone_range": [0, 1]}]}"#;
        let error = StyleFile::parse(text, "s.json").unwrap_err().to_string();
        assert_eq!(
            error,
            "invalid style file s.json: layers[0].seeds: seed count 60 is not a power of 4 (expected 4, 16, 64, 256 or 1024)"
        );
        let text = r#"{"density": 0.01, "ambient": 2, "layers": [{"seeds": 16, "angle_deg": 0, "stroke_px": [30, 3], "tone_range": [0.5, 0.2]}]}"#;
        let error = StyleFile::parse(text, "s.json").unwrap_err().to_string();
        assert!(error.contains("layer 0 tone range"), "{error}");
    }

    #[test]
    fn the_shipped_styles_parse_and_build() {
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("styles");
        for entry in std::fs::read_dir(&dir).unwrap() {
            let path = entry.unwrap().path();
            if path.extension().is_some_and(|e| e == "json") {
                let (style, _) = Style::from_file(&path).unwrap();
                assert!(!style.layers.is_empty());
            }
        }
    }
}
