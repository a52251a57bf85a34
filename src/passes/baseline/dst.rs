//! The Dynamic Solid Textures baseline (Bénard et al. 2009, 2D form) from the
//! style's own strokes, and its tone calibration.
//!
//! Each of the style's layers gets one hatch texture: the layer's seed tile at
//! rptam's dense level and level fraction 0 (its seeds, stroke texture, angle and
//! size `F e`, every stroke at full ink), one UV unit at level 0, which the shader
//! spans over `1/F` pixels, as the hatching does. The shader blends four octaves of
//! each layer's texture (`baseline_dst.frag`) and thresholds the blend; a layer's
//! threshold depends on the tone, from [`Dst::thresholds`]: per tone, the layers
//! are driven as the hatching drives them (layer `l` covers `c a_l(t)` of the page,
//! `a_l` its tone fraction) with `c` chosen so that the thresholded layers' mean
//! ink, measured on the blended octaves themselves, equals the tone.

use super::tam::{splat, Rng, ShapeDesc};
use crate::gpu::layout::{BASELINE_TONE_VEC4S, DST_TONE_SAMPLES, MAX_LAYERS};
use crate::method::calibration::tone_fraction;
use crate::method::stroke::{StrokeLevel, StrokeTexture};
use crate::method::style::Style;

fn smoothstep(e0: f64, e1: f64, x: f64) -> f64 {
    let t = ((x - e0) / (e1 - e0)).clamp(0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}

/// The DST textures and thresholds of one style.
#[derive(Clone, Debug)]
pub struct Dst {
    /// One hatch texture per layer (values: paper brightness, 1 = white).
    pub textures: Vec<StrokeTexture>,
    /// Per layer and tone sample (`DST_TONE_SAMPLES` over tone 0..=1), the
    /// blended ink above which a pixel is covered.
    pub thresholds: Vec<Vec<f64>>,
    texels_per_px: f64,
}

/// The octave weights at octave fraction `s` (octaves at scale 2^(i-1)).
pub fn octave_weights(s: f64) -> [f64; 4] {
    [
        s / 2.0,
        0.5 - s / 6.0,
        1.0 / 3.0 - s / 6.0,
        1.0 / 6.0 - s / 6.0,
    ]
}

/// Texels per side of a layer's hatch texture (as the TAM's finest level).
fn texels(style: &Style) -> u32 {
    super::tam::tile_texels(style)
}

/// The layer's seed tile at level fraction 0: every stroke at full ink.
fn layer_texture(style: &Style, l: usize, stroke: &StrokeTexture, size: u32) -> StrokeTexture {
    let layer = &style.layers[l];
    let shape = ShapeDesc {
        rotation: layer.angle_deg.to_radians().sin_cos(),
        length: layer.stroke_px[0] * style.density,
        width_texels: None,
        width: layer.stroke_px[1] * style.density,
        texture: l,
    };
    let mut ink = vec![1.0f32; (size * size) as usize];
    for i in 0..layer.seeds.len() {
        splat(&shape, stroke, layer.seeds.seed_f64(i), size, |t, a| {
            ink[t] = (f64::from(ink[t]) * (1.0 - a)) as f32;
        });
    }
    StrokeTexture::from_level0(StrokeLevel {
        width: size,
        height: size,
        ink,
    })
}

/// Trilinear lookup of brightness at `lod` (the GPU's filter, repeat wrap, f64).
fn trilinear(texture: &StrokeTexture, z: [f64; 2], lod: f64) -> f64 {
    let max = (texture.levels.len() - 1) as f64;
    let lod = lod.clamp(0.0, max);
    let lo = lod.floor();
    let f = lod - lo;
    let at = |level: usize| {
        let l = &texture.levels[level];
        let (w, h) = (f64::from(l.width), f64::from(l.height));
        let tx = z[0] * w - 0.5;
        let ty = z[1] * h - 0.5;
        let (x0, y0) = (tx.floor(), ty.floor());
        let (fx, fy) = (tx - x0, ty - y0);
        let px = |x: f64, y: f64| {
            let xi = (x as i64).rem_euclid(i64::from(l.width)) as u32;
            let yi = (y as i64).rem_euclid(i64::from(l.height)) as u32;
            f64::from(l.ink[(yi * l.width + xi) as usize])
        };
        let top = px(x0, y0) * (1.0 - fx) + px(x0 + 1.0, y0) * fx;
        let bottom = px(x0, y0 + 1.0) * (1.0 - fx) + px(x0 + 1.0, y0 + 1.0) * fx;
        top * (1.0 - fy) + bottom * fy
    };
    let a = at(lo as usize);
    if f > 0.0 {
        a * (1.0 - f) + at((lo as usize + 1).min(max as usize)) * f
    } else {
        a
    }
}

impl Dst {
    /// Builds the textures and calibrates the thresholds of `style` (`strokes`:
    /// its layers' stroke textures).
    pub fn new(style: &Style, strokes: &[StrokeTexture]) -> Self {
        let size = texels(style);
        let textures: Vec<StrokeTexture> = (0..style.layers.len())
            .map(|l| layer_texture(style, l, &strokes[l], size))
            .collect();
        let texels_per_px = f64::from(size) * style.density;
        let mut dst = Self {
            textures,
            thresholds: Vec::new(),
            texels_per_px,
        };
        dst.thresholds = dst.calibrate(style);
        dst
    }

    /// The blended ink of layer `l` at base position `x` (in [0, 2)^2) and octave
    /// fraction `s`, as the shader blends it.
    pub fn blend(&self, l: usize, x: [f64; 2], s: f64) -> f64 {
        let w = octave_weights(s);
        let mut ink = 0.0;
        for (i, w) in w.iter().enumerate() {
            let k = (i as f64 - 1.0).exp2();
            let z = [(x[0] * k).rem_euclid(1.0), (x[1] * k).rem_euclid(1.0)];
            let lod = (s.exp2() * self.texels_per_px * k).log2();
            ink += w * (1.0 - trilinear(&self.textures[l], z, lod));
        }
        ink
    }

    /// Per layer, per tone sample, the threshold: measured on jittered samples of
    /// the blend over two tiles and the octave fraction, each with the shader's
    /// one-pixel ramp (`fwidth` of the blend, from the blend one pixel on).
    fn calibrate(&self, style: &Style) -> Vec<Vec<f64>> {
        const GRID: usize = 80;
        const FRACTIONS: usize = 6;
        const STEPS: usize = 512;
        let mut rng = Rng::new(11);
        let layers = style.layers.len();
        // Per sample and layer: the blend and its ramp half-width.
        let mut samples: Vec<Vec<(f64, f64)>> = vec![Vec::new(); layers];
        for j in 0..GRID * GRID * FRACTIONS {
            let (cell, f) = (j / FRACTIONS, j % FRACTIONS);
            let (cx, cy) = ((cell % GRID) as f64, (cell / GRID) as f64);
            let x = [
                2.0 * (cx + rng.next()) / GRID as f64,
                2.0 * (cy + rng.next()) / GRID as f64,
            ];
            let s = (f as f64 + rng.next()) / FRACTIONS as f64;
            // One pixel in base coordinates: 2^s F.
            let px = s.exp2() * style.density;
            for (l, out) in samples.iter_mut().enumerate() {
                let b = self.blend(l, x, s);
                let bx = self.blend(l, [x[0] + px, x[1]], s);
                let by = self.blend(l, [x[0], x[1] + px], s);
                out.push((b, ((bx - b).abs() + (by - b).abs()).max(1e-3)));
            }
        }
        let n = samples[0].len();
        let soft = |th: f64, (b, e): (f64, f64)| smoothstep(th - e, th + e, b);
        // Per layer, its coverage over a grid of thresholds (falling).
        let grid: Vec<f64> = (0..=STEPS)
            .map(|i| -0.05 + 1.1 * i as f64 / STEPS as f64)
            .collect();
        let coverage: Vec<Vec<f64>> = samples
            .iter()
            .map(|layer| {
                grid.iter()
                    .map(|&th| layer.iter().map(|&p| soft(th, p)).sum::<f64>() / n as f64)
                    .collect()
            })
            .collect();
        // The threshold at which layer `l` covers `c`, between grid points.
        let threshold = |l: usize, c: f64| -> f64 {
            if c <= 0.0 {
                return 2.0;
            }
            let cov = &coverage[l];
            match cov.iter().position(|&v| v <= c) {
                Some(0) => grid[0],
                Some(i) => {
                    let (a, b) = (cov[i - 1], cov[i]);
                    let f = if a > b { (a - c) / (a - b) } else { 0.0 };
                    grid[i - 1] + f * (grid[i] - grid[i - 1])
                }
                None => grid[STEPS],
            }
        };
        let mean_ink = |thresholds: &[f64]| -> f64 {
            (0..n)
                .map(|j| {
                    1.0 - (0..layers)
                        .map(|l| 1.0 - soft(thresholds[l], samples[l][j]))
                        .product::<f64>()
                })
                .sum::<f64>()
                / n as f64
        };
        let mut table = vec![Vec::with_capacity(DST_TONE_SAMPLES as usize); layers];
        for k in 0..DST_TONE_SAMPLES {
            let t = f64::from(k) / f64::from(DST_TONE_SAMPLES - 1);
            let fractions: Vec<f64> = style
                .layers
                .iter()
                .map(|l| tone_fraction(t, l.tone_range))
                .collect();
            let at = |c: f64| -> Vec<f64> {
                (0..layers)
                    .map(|l| threshold(l, (c * fractions[l]).min(1.0)))
                    .collect()
            };
            let (mut lo, mut hi) = (0.0, 1.0 / fractions.iter().cloned().fold(1e-6, f64::max));
            for _ in 0..24 {
                let mid = 0.5 * (lo + hi);
                if mean_ink(&at(mid)) < t {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            let c = if t <= 0.0 { 0.0 } else { 0.5 * (lo + hi) };
            for (l, th) in at(c).into_iter().enumerate() {
                table[l].push(th);
            }
        }
        table
    }

    /// The thresholds as the DST pass's uniform (`BASELINE_TONE_VEC4S` vec4s):
    /// vec4 0 holds the layer count, then per layer its `DST_TONE_SAMPLES`
    /// thresholds, padded to whole vec4s.
    pub fn uniform(&self) -> Vec<f32> {
        let per_layer = (DST_TONE_SAMPLES as usize).div_ceil(4) * 4;
        let mut table = vec![0.0f32; 4 * BASELINE_TONE_VEC4S as usize];
        table[0] = self.textures.len().min(MAX_LAYERS as usize) as f32;
        for (l, thresholds) in self.thresholds.iter().take(MAX_LAYERS as usize).enumerate() {
            for (k, &t) in thresholds.iter().enumerate() {
                table[4 + l * per_layer + k] = t as f32;
            }
        }
        table
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dst_thresholds_reach_the_tone_and_follow_the_style() {
        let style = Style::cross_hatch(16, 2, 1).unwrap();
        let strokes: Vec<StrokeTexture> = style
            .layers
            .iter()
            .map(|l| StrokeTexture::load(&l.stroke).unwrap())
            .collect();
        let dst = Dst::new(&style, &strokes);
        assert_eq!(dst.textures.len(), 2);
        // Thresholds fall with the tone (more is covered), and the second layer
        // covers nothing below its range.
        for l in 0..2 {
            assert!(dst.thresholds[l].windows(2).all(|w| w[1] <= w[0]));
        }
        assert_eq!(dst.thresholds[1][4], 2.0);
        // The layer's strokes: at level fraction 0 the finest octave's weight is 0,
        // the texture's mean ink is that of its strokes.
        let mut turned = style.clone();
        turned.layers[0].angle_deg += 45.0;
        let other = Dst::new(&turned, &strokes);
        assert_ne!(
            other.textures[0].levels[0].ink,
            dst.textures[0].levels[0].ink
        );
        assert_eq!(
            other.textures[1].levels[0].ink,
            dst.textures[1].levels[0].ink
        );
    }
}
