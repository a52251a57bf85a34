//! Tonal Art Map generation (Praun, Hoppe, Webb, Finkelstein 2001), from the style's
//! own layers: their stroke textures, sizes, angles and tone ranges, at its density.
//!
//! `TAM_TONES` tones x `levels` mip levels of toroidal hatch images, nested: every
//! stroke of an image appears in all darker images and in all finer levels of the
//! same tone. The tile is one UV unit, [`tile_texels`] texels at the finest level:
//! at the view where one UV unit spans `1/F` pixels (rptam's level 0), the finest
//! level is seen at about one texel per pixel and its strokes have the style's size
//! `e` in pixels. As in TAMs, a stroke keeps its length as a fraction of the tile at
//! every level (`e_0 F` of the tile) and its width in texels (`e_1` pixels' worth).
//!
//! Each tone `t = (k + 1) / TAM_TONES` is filled coarse to fine. The style's layers
//! share the ink as the hatching shares it: layer `l` is driven by its tone fraction
//! `a_l(t)` ([`crate::method::calibration::tone_fraction`]) and aims at ink `c a_l(t)`, `c`
//! chosen so that the layers' inks compose to `t`. At a level, the layer furthest
//! below its aim gets the best of `candidates` random strokes of its own (the one
//! adding the most ink to that layer, i.e. overlapping it the least), inserted into
//! that level and every finer one, until the level's composite mean ink reaches
//! `t`. Where the strokes cannot get there (dark tones), a flat wash makes up the
//! rest, as rptam's tone fill does, so every image's mean ink is its tone.

use crate::gpu::layout::TAM_TONES;
use crate::method::calibration::tone_fraction;
use crate::method::stroke::{StrokeTexture, STROKE_SIZE};
use crate::method::style::Style;

/// How to generate a TAM (the strokes come from the style).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TamDesc {
    /// Texels per side of the finest level (a power of two); `None`: from the
    /// style's density ([`tile_texels`]).
    pub finest: Option<u32>,
    /// Most mip levels generated (coarser ones stop at 32 texels; the GPU chain
    /// continues below by box filtering).
    pub levels: u32,
    /// Random candidates per inserted stroke.
    pub candidates: u32,
    /// Random seed.
    pub rng_seed: u64,
}

impl Default for TamDesc {
    fn default() -> Self {
        Self {
            finest: None,
            levels: 4,
            candidates: 8,
            rng_seed: 7,
        }
    }
}

/// The most ink a layer aims at alone before the wash makes up the rest.
const LAYER_INK_CAP: f64 = 0.85;

/// Texels per side of the finest level for `style`: the power of two nearest to
/// `1/F` (one UV unit at rptam's level 0), within 64..=512.
pub fn tile_texels(style: &Style) -> u32 {
    let ideal = (1.0 / style.density).log2().round().clamp(6.0, 9.0);
    1u32 << ideal as u32
}

/// The generated TAM: `tones[k]` is tone `(k + 1) / TAM_TONES`, finest level first.
#[derive(Clone, Debug)]
pub struct Tam {
    /// Per tone, the generated levels (values are paper brightness: 1 = white).
    pub tones: Vec<Vec<crate::method::stroke::StrokeLevel>>,
    /// Every inserted stroke in order, with the tone and level it was chosen at.
    strokes: Vec<Inserted>,
    /// Per tone and level, the wash multiplied in after the strokes.
    wash: Vec<Vec<f64>>,
    shapes: Vec<ShapeDesc>,
    sizes: Vec<u32>,
}

#[derive(Clone, Copy, Debug)]
struct Inserted {
    layer: usize,
    centre: [f64; 2],
    tone: usize,
    level: usize,
}

/// A layer's strokes in tile units: what [`splat`] draws.
#[derive(Clone, Copy, Debug)]
pub(crate) struct ShapeDesc {
    /// (sin, cos) of the stroke angle.
    pub rotation: (f64, f64),
    /// Length as a fraction of the tile.
    pub length: f64,
    /// Width as a fraction of the finest level's tile; `None`: also a fraction
    /// of the tile at every level (scaled with it).
    pub width_texels: Option<f64>,
    /// Width as a fraction of the tile, where `width_texels` is `None`.
    pub width: f64,
    /// Index of the layer's stroke texture.
    pub texture: usize,
}

impl ShapeDesc {
    /// Length and width in texels of a `size`-texel tile.
    fn texels(&self, size: u32) -> (f64, f64) {
        let s = f64::from(size);
        (self.length * s, self.width_texels.unwrap_or(self.width * s))
    }
}

/// A xorshift generator (the TAM's random strokes).
pub(crate) struct Rng(u64);

impl Rng {
    pub(crate) fn new(seed: u64) -> Self {
        Self(seed.max(1).wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1)
    }

    pub(crate) fn next(&mut self) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// Visits the texels a stroke centred at `centre` (tile units) covers in a
/// `size x size` toroidal image, with the stroke's ink alpha there: the hatching's
/// stroke evaluation (stroke texture at the mip level of its size, the one-texel
/// border ramp) on the texel grid.
pub(crate) fn splat(
    shape: &ShapeDesc,
    texture: &StrokeTexture,
    centre: [f64; 2],
    size: u32,
    mut f: impl FnMut(usize, f64),
) {
    let s = f64::from(size);
    let (len, width) = shape.texels(size);
    let (sin, cos) = shape.rotation;
    let half =
        0.5 * (len * cos.abs() + width * sin.abs()).max(len * sin.abs() + width * cos.abs()) + 1.0;
    let (cx, cy) = (centre[0] * s, centre[1] * s);
    let [tw, th] = STROKE_SIZE;
    let lod = 0.5 * ((f64::from(tw) / len).log2() + (f64::from(th) / width).log2());
    let mip = (lod + 0.5)
        .floor()
        .clamp(0.0, (texture.levels.len() - 1) as f64) as usize;
    for y in (cy - half).floor() as i64..=(cy + half).ceil() as i64 {
        for x in (cx - half).floor() as i64..=(cx + half).ceil() as i64 {
            let (dx, dy) = (x as f64 + 0.5 - cx, y as f64 + 0.5 - cy);
            let z = [
                (cos * dx + sin * dy) / len + 0.5,
                (-sin * dx + cos * dy) / width + 0.5,
            ];
            if !(0.0..=1.0).contains(&z[0]) || !(0.0..=1.0).contains(&z[1]) {
                continue;
            }
            let edge = (z[0].min(1.0 - z[0]) * len).min(z[1].min(1.0 - z[1]) * width);
            let ink = (2.0 * edge).clamp(0.0, 1.0) * texture.sample(mip, z);
            if ink > 0.0 {
                let (tx, ty) = (
                    x.rem_euclid(i64::from(size)) as usize,
                    y.rem_euclid(i64::from(size)) as usize,
                );
                f(ty * size as usize + tx, ink);
            }
        }
    }
}

/// The layers' aims at tone `t`: ink `min(c a_l, cap)` each, with `c` such that
/// `1 - prod_l (1 - aim_l) = t` (or every aim at the cap where that is short).
pub(crate) fn layer_aims(style: &Style, t: f64, cap: f64) -> Vec<f64> {
    let fractions: Vec<f64> = style
        .layers
        .iter()
        .map(|l| tone_fraction(t, l.tone_range))
        .collect();
    let aims = |c: f64| -> Vec<f64> { fractions.iter().map(|a| (c * a).min(cap)).collect() };
    let composite = |aims: &[f64]| 1.0 - aims.iter().map(|a| 1.0 - a).product::<f64>();
    let (mut lo, mut hi) = (0.0, 1e3);
    for _ in 0..80 {
        let mid = 0.5 * (lo + hi);
        if composite(&aims(mid)) < t {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    aims(hi)
}

/// The layers' stroke shapes for a TAM tile of `finest` texels.
fn shapes(style: &Style, finest: u32) -> Vec<ShapeDesc> {
    let texels_per_px = f64::from(finest) * style.density;
    style
        .layers
        .iter()
        .enumerate()
        .map(|(i, layer)| ShapeDesc {
            rotation: layer.angle_deg.to_radians().sin_cos(),
            length: layer.stroke_px[0] * style.density,
            width_texels: Some(layer.stroke_px[1] * texels_per_px),
            width: layer.stroke_px[1] * style.density,
            texture: i,
        })
        .collect()
}

fn ink_of(brightness: &[f32]) -> f64 {
    brightness.iter().map(|&c| 1.0 - f64::from(c)).sum::<f64>() / brightness.len() as f64
}

/// Generates the TAM of `style` (`strokes`: its layers' stroke textures).
pub fn generate(style: &Style, strokes: &[StrokeTexture], desc: &TamDesc) -> Tam {
    let finest = desc.finest.unwrap_or_else(|| tile_texels(style)).max(1);
    let levels = (0..desc.levels.max(1))
        .take_while(|&l| l == 0 || finest >> l >= 32)
        .count();
    let sizes: Vec<u32> = (0..levels).map(|l| (finest >> l).max(1)).collect();
    let shapes = shapes(style, finest);
    let layers = style.layers.len();
    // Per level: each layer's own image and the composite (brightness, 1 = paper),
    // with running sums of their ink.
    let blank = |s: u32| vec![1.0f32; (s * s) as usize];
    let mut own: Vec<Vec<Vec<f32>>> = sizes
        .iter()
        .map(|&s| (0..layers).map(|_| blank(s)).collect())
        .collect();
    let mut composite: Vec<Vec<f32>> = sizes.iter().map(|&s| blank(s)).collect();
    let mut own_ink = vec![vec![0.0f64; layers]; levels];
    let mut composite_ink = vec![0.0f64; levels];
    let mut rng = Rng::new(desc.rng_seed);
    let mut tones = Vec::with_capacity(TAM_TONES as usize);
    let mut wash = Vec::with_capacity(TAM_TONES as usize);
    let mut inserted = Vec::new();
    for k in 0..TAM_TONES as usize {
        let t = (k + 1) as f64 / f64::from(TAM_TONES);
        let aims = layer_aims(style, t, LAYER_INK_CAP);
        for l in (0..levels).rev() {
            let texels = f64::from(sizes[l] * sizes[l]);
            let mut saturated = vec![false; layers];
            loop {
                if composite_ink[l] / texels >= t {
                    break;
                }
                // The layer furthest below its aim; past every aim, the most driven
                // layer still below the cap.
                let open = |j: &usize| !saturated[*j] && aims[*j] > 0.0;
                let below = (0..layers)
                    .filter(open)
                    .map(|j| (j, aims[j] - own_ink[l][j] / texels))
                    .filter(|&(_, d)| d > 0.0)
                    .max_by(|a, b| a.1.total_cmp(&b.1));
                let pick = below.map(|(j, _)| j).or_else(|| {
                    (0..layers)
                        .filter(open)
                        .filter(|&j| own_ink[l][j] / texels < LAYER_INK_CAP)
                        .max_by(|&a, &b| aims[a].total_cmp(&aims[b]))
                });
                let Some(j) = pick else { break };
                let (shape, texture) = (&shapes[j], &strokes[shapes[j].texture]);
                let mut best: Option<(f64, [f64; 2])> = None;
                let mut area = 0.0;
                for _ in 0..desc.candidates.max(1) {
                    let centre = [rng.next(), rng.next()];
                    let (mut added, mut full) = (0.0, 0.0);
                    splat(shape, texture, centre, sizes[l], |i, ink| {
                        added += f64::from(own[l][j][i]) * ink;
                        full += ink;
                    });
                    area = full;
                    if best.is_none_or(|(a, _)| added > a) {
                        best = Some((added, centre));
                    }
                }
                let Some((added, centre)) = best else { break };
                // A layer whose best stroke adds next to nothing is full.
                if added <= 0.05 * area {
                    saturated[j] = true;
                    continue;
                }
                inserted.push(Inserted {
                    layer: j,
                    centre,
                    tone: k,
                    level: l,
                });
                // Into this level and every finer one (nesting across levels).
                for f in 0..=l {
                    let (image, mixed) = (&mut own[f][j], &mut composite[f]);
                    let (mut own_added, mut mixed_added) = (0.0, 0.0);
                    splat(shape, texture, centre, sizes[f], |i, ink| {
                        let before = image[i];
                        image[i] = (f64::from(before) * (1.0 - ink)) as f32;
                        own_added += f64::from(before - image[i]);
                        let before = mixed[i];
                        mixed[i] = (f64::from(before) * (1.0 - ink)) as f32;
                        mixed_added += f64::from(before - mixed[i]);
                    });
                    own_ink[f][j] += own_added;
                    composite_ink[f] += mixed_added;
                }
            }
        }
        // The wash: what the strokes leave short of the tone, per level.
        let washes: Vec<f64> = composite
            .iter()
            .map(|image| {
                let ink = ink_of(image);
                if ink < t {
                    1.0 - (1.0 - t) / (1.0 - ink)
                } else {
                    0.0
                }
            })
            .collect();
        tones.push(
            composite
                .iter()
                .zip(&sizes)
                .zip(&washes)
                .map(|((image, &s), &w)| crate::method::stroke::StrokeLevel {
                    width: s,
                    height: s,
                    ink: image
                        .iter()
                        .map(|&c| (f64::from(c) * (1.0 - w)) as f32)
                        .collect(),
                })
                .collect(),
        );
        wash.push(washes);
    }
    Tam {
        tones,
        strokes: inserted,
        wash,
        shapes,
        sizes,
    }
}

impl Tam {
    /// Each tone as a full mip chain for the GPU.
    pub fn textures(&self) -> Vec<StrokeTexture> {
        self.tones
            .iter()
            .map(|levels| StrokeTexture::from_levels(levels.clone()))
            .collect()
    }

    /// Mean ink of tone `k` at level `l`.
    pub fn ink(&self, k: usize, l: usize) -> f64 {
        ink_of(&self.tones[k][l].ink)
    }

    /// Generated levels per tone.
    pub fn levels(&self) -> usize {
        self.sizes.len()
    }

    /// Strokes inserted for each layer.
    pub fn strokes_per_layer(&self) -> Vec<usize> {
        let mut counts = vec![0; self.shapes.len()];
        for s in &self.strokes {
            counts[s.layer] += 1;
        }
        counts
    }

    /// The TAM nesting, checked: every image equals the strokes chosen at its tone
    /// or a lighter one and at its level or a coarser one, drawn in order, times
    /// its wash. So every stroke of an image appears in all darker images and all
    /// finer levels.
    pub fn is_nested(&self, strokes: &[StrokeTexture]) -> bool {
        self.tones.iter().enumerate().all(|(k, levels)| {
            levels.iter().enumerate().all(|(l, image)| {
                let mut redrawn = vec![1.0f32; image.ink.len()];
                for s in &self.strokes {
                    if s.tone <= k && s.level >= l {
                        let shape = &self.shapes[s.layer];
                        splat(
                            shape,
                            &strokes[shape.texture],
                            s.centre,
                            image.width,
                            |i, ink| {
                                redrawn[i] = (f64::from(redrawn[i]) * (1.0 - ink)) as f32;
                            },
                        );
                    }
                }
                let w = self.wash[k][l];
                redrawn
                    .iter()
                    .zip(&image.ink)
                    .all(|(&r, &c)| (f64::from(r) * (1.0 - w)) as f32 == c)
            })
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn style_textures(style: &Style) -> Vec<StrokeTexture> {
        style
            .layers
            .iter()
            .map(|l| StrokeTexture::load(&l.stroke).unwrap())
            .collect()
    }

    #[test]
    fn tam_is_nested_and_each_image_has_its_tone() {
        let style = Style::cross_hatch(16, 2, 1).unwrap();
        let strokes = style_textures(&style);
        let desc = TamDesc {
            finest: Some(64),
            levels: 2,
            ..TamDesc::default()
        };
        let tam = generate(&style, &strokes, &desc);
        assert_eq!(tam.tones.len(), TAM_TONES as usize);
        assert_eq!(tam.levels(), 2);
        assert!(
            tam.is_nested(&strokes),
            "strokes of lighter tones and coarser levels reappear"
        );
        for l in 0..tam.levels() {
            for k in 0..TAM_TONES as usize {
                let target = (k + 1) as f64 / f64::from(TAM_TONES);
                let ink = tam.ink(k, l);
                assert!(
                    (ink - target).abs() < 0.01,
                    "tone {k} level {l}: ink {ink} vs {target}"
                );
            }
        }
        // Both layers drew strokes (the second layer's range starts at tone 1/2).
        assert!(tam.strokes_per_layer().iter().all(|&n| n > 0));
        assert!(tam.textures().iter().all(|t| t
            .levels
            .last()
            .is_some_and(|l| l.width == 1 && l.height == 1)));
    }

    #[test]
    fn tam_strokes_follow_the_style() {
        // Negative control of the old fixed TAM: a layer's angle and stroke size
        // reach the images.
        let style = Style::cross_hatch(16, 1, 1).unwrap();
        let strokes = style_textures(&style);
        let desc = TamDesc {
            finest: Some(64),
            levels: 1,
            ..TamDesc::default()
        };
        let base = generate(&style, &strokes, &desc);
        let mut turned = style.clone();
        turned.layers[0].angle_deg += 45.0;
        let mut wider = style.clone();
        wider.layers[0].stroke_px[1] *= 2.0;
        for other in [turned, wider] {
            let tam = generate(&other, &strokes, &desc);
            assert_ne!(tam.tones[2][0].ink, base.tones[2][0].ink);
        }
        // Wider strokes: fewer of them for the same tone.
        let mut wider = style.clone();
        wider.layers[0].stroke_px[1] *= 2.0;
        let n_wide = generate(&wider, &strokes, &desc).strokes_per_layer()[0];
        let n_base = base.strokes_per_layer()[0];
        assert!(n_wide * 3 < n_base * 2, "{n_wide} vs {n_base}");
    }

    #[test]
    fn layer_aims_compose_to_the_tone() {
        let style = Style::cross_hatch(16, 2, 1).unwrap();
        for t in [0.1, 0.4, 0.7] {
            let aims = layer_aims(&style, t, 1.0);
            let composite = 1.0 - aims.iter().map(|a| 1.0 - a).product::<f64>();
            assert!((composite - t).abs() < 1e-9, "{t}: {aims:?}");
        }
        // Below the second layer's range, the first does it alone.
        let aims = layer_aims(&style, 0.3, 1.0);
        assert_eq!(aims[1], 0.0);
    }
}
