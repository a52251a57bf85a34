//! Tonal Art Map generation (Praun, Hoppe, Webb, Finkelstein 2001), from the same
//! stroke texture the hatching uses.
//!
//! `TAM_TONES` tones x `levels` mip levels of toroidal hatch images, nested: every
//! stroke of an image appears in all darker images and in all finer levels of the
//! same tone. Each tone is filled coarse to fine: at a level, the best of
//! `candidates` random strokes (the one adding the most ink, i.e. overlapping the
//! least) is inserted, into that level and every finer one, until the level reaches
//! the tone's ink. The darker half of the tones adds cross strokes.

use crate::gpu::layout::TAM_TONES;
use crate::method::stroke::{StrokeLevel, StrokeTexture};

/// How to generate a TAM.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TamDesc {
    /// Texels per side of the finest level (a power of two).
    pub finest: u32,
    /// Mip levels generated (the GPU chain continues below by box filtering).
    pub levels: u32,
    /// Random candidates per inserted stroke.
    pub candidates: u32,
    /// Stroke length as a fraction of the tile.
    pub stroke_length: f64,
    /// Stroke width in texels (the same at every level, as in TAMs).
    pub stroke_width_texels: f64,
    /// Random seed.
    pub rng_seed: u64,
}

impl Default for TamDesc {
    fn default() -> Self {
        Self {
            finest: 256,
            levels: 4,
            candidates: 8,
            stroke_length: 0.3,
            stroke_width_texels: 2.5,
            rng_seed: 7,
        }
    }
}

/// The generated TAM: `tones[k]` is tone `(k + 1) / TAM_TONES`, finest level first.
#[derive(Clone, Debug)]
pub struct Tam {
    /// Per tone, the generated levels (values are paper brightness: 1 = white).
    pub tones: Vec<Vec<StrokeLevel>>,
    /// Every inserted stroke in order, with the tone and level it was chosen at.
    strokes: Vec<(Stroke, usize, usize)>,
    desc: TamDesc,
}

#[derive(Clone, Copy, Debug)]
struct Stroke {
    centre: [f64; 2],
    angle: f64,
}

struct Rng(u64);

impl Rng {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// Visits the texels a stroke covers in a `size x size` toroidal image, with the
/// stroke's ink there.
fn for_each_texel(
    stroke: &Stroke,
    size: u32,
    desc: &TamDesc,
    texture: &StrokeTexture,
    mut f: impl FnMut(usize, f64),
) {
    let s = f64::from(size);
    let (len, width) = (desc.stroke_length * s, desc.stroke_width_texels);
    let (sin, cos) = stroke.angle.sin_cos();
    let half =
        0.5 * (len * cos.abs() + width * sin.abs()).max(len * sin.abs() + width * cos.abs()) + 1.0;
    let (cx, cy) = (stroke.centre[0] * s, stroke.centre[1] * s);
    let mip = (f64::from(texture.levels[0].width) / len)
        .log2()
        .round()
        .max(0.0) as usize;
    for y in (cy - half).floor() as i64..=(cy + half).ceil() as i64 {
        for x in (cx - half).floor() as i64..=(cx + half).ceil() as i64 {
            let (dx, dy) = (x as f64 + 0.5 - cx, y as f64 + 0.5 - cy);
            let z = [
                (dx * cos + dy * sin) / len + 0.5,
                (-dx * sin + dy * cos) / width + 0.5,
            ];
            if !(0.0..=1.0).contains(&z[0]) || !(0.0..=1.0).contains(&z[1]) {
                continue;
            }
            let ink = texture.sample(mip, z);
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

fn mean_ink(level: &StrokeLevel) -> f64 {
    level.ink.iter().map(|&c| 1.0 - f64::from(c)).sum::<f64>() / level.ink.len() as f64
}

/// Generates the TAM.
pub fn generate(desc: &TamDesc, texture: &StrokeTexture) -> Tam {
    let sizes: Vec<u32> = (0..desc.levels)
        .map(|l| (desc.finest >> l).max(1))
        .collect();
    // levels[0] is the finest; brightness 1 = white paper.
    let mut levels: Vec<StrokeLevel> = sizes
        .iter()
        .map(|&s| StrokeLevel {
            width: s,
            height: s,
            ink: vec![1.0; (s * s) as usize],
        })
        .collect();
    let mut rng = Rng(desc.rng_seed.max(1).wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1);
    let mut tones = Vec::with_capacity(TAM_TONES as usize);
    let mut inserted = Vec::new();
    for k in 0..TAM_TONES {
        let target = f64::from(k + 1) / f64::from(TAM_TONES) * 0.92;
        for l in (0..levels.len()).rev() {
            let mut guard = 0;
            while mean_ink(&levels[l]) < target && guard < 20_000 {
                guard += 1;
                let cross = k >= TAM_TONES / 2 && rng.next() < 0.5;
                let base = if cross { 135f64 } else { 45f64 }.to_radians();
                let mut best: Option<(f64, Stroke)> = None;
                for _ in 0..desc.candidates.max(1) {
                    let stroke = Stroke {
                        centre: [rng.next(), rng.next()],
                        angle: base + (rng.next() - 0.5) * 0.15,
                    };
                    let mut added = 0.0;
                    for_each_texel(&stroke, sizes[l], desc, texture, |i, ink| {
                        added += f64::from(levels[l].ink[i]) * ink
                    });
                    if best.is_none_or(|(a, _)| added > a) {
                        best = Some((added, stroke));
                    }
                }
                let Some((_, stroke)) = best else { break };
                inserted.push((stroke, k as usize, l));
                // Into this level and every finer one (nesting across levels).
                for (f, level) in levels.iter_mut().enumerate().take(l + 1) {
                    for_each_texel(&stroke, sizes[f], desc, texture, |i, ink| {
                        level.ink[i] = (f64::from(level.ink[i]) * (1.0 - ink)) as f32;
                    });
                }
            }
        }
        tones.push(levels.clone());
    }
    Tam {
        tones,
        strokes: inserted,
        desc: *desc,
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
        mean_ink(&self.tones[k][l])
    }

    /// The TAM nesting, checked: every image equals the strokes chosen at its tone
    /// or a lighter one and at its level or a coarser one, drawn in order. So every
    /// stroke of an image appears in all darker images and all finer levels.
    pub fn is_nested(&self, texture: &StrokeTexture) -> bool {
        self.tones.iter().enumerate().all(|(k, levels)| {
            levels.iter().enumerate().all(|(l, image)| {
                let mut redrawn = vec![1.0f32; image.ink.len()];
                for (stroke, tone, level) in &self.strokes {
                    if *tone <= k && *level >= l {
                        for_each_texel(stroke, image.width, &self.desc, texture, |i, ink| {
                            redrawn[i] = (f64::from(redrawn[i]) * (1.0 - ink)) as f32;
                        });
                    }
                }
                redrawn == image.ink
            })
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tam_is_nested_and_reaches_its_tones() {
        let desc = TamDesc {
            finest: 64,
            levels: 3,
            ..TamDesc::default()
        };
        let tam = generate(&desc, &StrokeTexture::pencil());
        assert_eq!(tam.tones.len(), TAM_TONES as usize);
        assert!(
            tam.is_nested(&StrokeTexture::pencil()),
            "strokes of lighter tones and coarser levels reappear"
        );
        for l in 0..3 {
            let inks: Vec<f64> = (0..TAM_TONES as usize).map(|k| tam.ink(k, l)).collect();
            assert!(
                inks.windows(2).all(|w| w[1] > w[0]),
                "level {l}: tones darken: {inks:?}"
            );
            for (k, ink) in inks.iter().enumerate() {
                let target = (k + 1) as f64 / f64::from(TAM_TONES) * 0.92;
                assert!(
                    (ink - target).abs() < 0.08,
                    "tone {k} level {l}: ink {ink} vs {target}"
                );
            }
        }
        // Every level of every tone is a full mip chain for the GPU.
        assert!(tam.textures().iter().all(|t| t
            .levels
            .last()
            .is_some_and(|l| l.width == 1 && l.height == 1)));
    }
}
