//! What the coverage path's hatching pass does at each pixel of the plane, counted
//! on the CPU with the data the GPU reads: the layers a pixel reaches (the shader's
//! layer loop up to its exit), the seeds the coverage texture lists there (each is
//! evaluated), and those whose stroke rectangle contains the pixel (the stroke
//! texture is sampled and composited). `rptam bench --cost-model` fits the GPU time
//! of the pass to these counts.
//!
//! The evaluation is [`super::shade_point_with`]'s (analytic level of detail), in
//! f64, over the seeds of the CPU mirror of the coverage build
//! ([`crate::reference::coverage`], bit for bit the GPU's) in the shader's order:
//! layers as [`crate::method::reach::shaded_layers`] lists them, stopping at the first
//! one whose tone fraction is zero, seeds in ascending ID, stopping at the first
//! one beyond the tone (`beyond_tone`: its tone fade and every later one's is 0). Its composite is kept
//! too, so a caller can check that the counted evaluation is the image the GPU drew.
//! Pixels within f32 rounding of a texel or stroke border may count differently
//! from the GPU; they are a vanishing fraction.

use glam::DVec2;

use super::plane_point;

use crate::method::calibration::{tone_fraction, Calibration};
use crate::method::coverage::{CoverageDesc, CoveragePlan};
use crate::method::reach::layer_mask;
use crate::method::reach::shaded_layers;
use crate::method::settings::HatchSettings;
use crate::method::shading::{level_analytic, seed_space, tone, LayerShape, SurfacePoint};
use crate::method::stroke::StrokeTexture;
use crate::method::style::Fade;
use crate::method::style::Style;
use crate::reference::coverage::build_masks;
use crate::scene::plane::PlaneView;

/// The seeds the coverage texture lists at every texel of every layer, ascending
/// (the order the shader evaluates them in, from the ID list or, where the list
/// overflows, from the bitmask).
#[derive(Clone, Debug, PartialEq)]
pub struct TexelSeeds {
    resolution: u32,
    /// `[layer][texel]`, texel = y * resolution + x.
    ids: Vec<Vec<Vec<u16>>>,
}

impl TexelSeeds {
    /// The lists of `style`'s coverage texture built with `desc` (CPU mirror of
    /// the GPU build).
    pub fn new(style: &Style, desc: &CoverageDesc) -> crate::Result<Self> {
        let plan = CoveragePlan::new(style, desc)?;
        let sets: Vec<_> = style.layers.iter().map(|l| l.seeds.clone()).collect();
        let masks = build_masks(&plan, &sets);
        let texels = (desc.resolution * desc.resolution) as usize;
        let ids = plan
            .layers
            .iter()
            .map(|layer| {
                let wpt = layer.words_per_texel as usize;
                (0..texels)
                    .map(|texel| {
                        let words = &masks[layer.mask_offset as usize + texel * wpt..][..wpt];
                        (0..wpt * 32)
                            .filter(|&b| words[b / 32] >> (b % 32) & 1 == 1)
                            .map(|b| b as u16)
                            .collect()
                    })
                    .collect()
            })
            .collect();
        Ok(Self {
            resolution: desc.resolution,
            ids,
        })
    }

    /// The longest list of any texel of any layer.
    pub fn max_ids(&self) -> usize {
        self.ids.iter().flatten().map(Vec::len).max().unwrap_or(0)
    }

    /// The seeds listed where seed-space position `xs` (in [0, 2)) falls, as the
    /// shader finds its texel: `floor(fract(xs) * res) & (res - 1)`.
    fn at(&self, layer: usize, xs: DVec2) -> &[u16] {
        let res = self.resolution;
        let cell = |v: f64| ((v - v.floor()) * f64::from(res)).floor() as u32 & (res - 1);
        &self.ids[layer][(cell(xs.y) * res + cell(xs.x)) as usize]
    }
}

/// One pixel's work: for each layer it reaches, in shading order, one entry per
/// listed seed (in list order): true where the seed's stroke rectangle contains
/// the pixel (a textured hit).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct PixelWork {
    /// The pixel shows the plane (the fragment shader runs there).
    pub covered: bool,
    /// Per reached layer, per candidate seed: textured hit or not.
    pub layers: Vec<Vec<bool>>,
}

/// Sums of the four quantities of the cost model, in lane-iterations: per pixel,
/// or per group of lanes where every iteration any lane runs is paid by all.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct WorkTotals {
    /// Covered pixels (lanes that run the shader).
    pub pixels: f64,
    /// Reached layers (pixel-layers with tone fraction > 0).
    pub layers: f64,
    /// Listed seeds evaluated.
    pub candidates: f64,
    /// Seeds whose stroke rectangle contains the pixel.
    pub hits: f64,
}

impl WorkTotals {
    /// The four counts in the cost model's order (pixels, layers, candidates, hits).
    pub fn to_array(self) -> [f64; 4] {
        [self.pixels, self.layers, self.candidates, self.hits]
    }
}

/// The work of a whole image, and the intensity its evaluation composites.
#[derive(Clone, Debug, PartialEq)]
pub struct WorkImage {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// Per pixel, row-major, row 0 at the top.
    pub pixels: Vec<PixelWork>,
    /// Intensity per pixel (what [`super::render_plane`] computes, here from the
    /// listed seeds only).
    pub value: Vec<f64>,
}

impl WorkImage {
    /// The counts summed over pixels.
    pub fn totals(&self) -> WorkTotals {
        let mut t = WorkTotals::default();
        for p in self.pixels.iter().filter(|p| p.covered) {
            t.pixels += 1.0;
            t.layers += p.layers.len() as f64;
            for seeds in &p.layers {
                t.candidates += seeds.len() as f64;
                t.hits += seeds.iter().filter(|&&h| h).count() as f64;
            }
        }
        t
    }

    /// The counts for SIMD groups of `gw x gh` pixels (aligned to the image's
    /// origin) whose loops run until every covered lane is done: a group with any
    /// covered pixel pays for all its lanes; each layer iteration, seed iteration
    /// and textured hit (a seed iteration where any lane hits) that any lane runs
    /// is paid by all `gw * gh` lanes. Uncovered lanes run nothing.
    pub fn group_totals(&self, gw: u32, gh: u32) -> WorkTotals {
        let lanes = f64::from(gw * gh);
        let mut t = WorkTotals::default();
        for gy in (0..self.height).step_by(gh as usize) {
            for gx in (0..self.width).step_by(gw as usize) {
                let group: Vec<&PixelWork> = (gy..(gy + gh).min(self.height))
                    .flat_map(|y| (gx..(gx + gw).min(self.width)).map(move |x| (x, y)))
                    .map(|(x, y)| &self.pixels[(y * self.width + x) as usize])
                    .filter(|p| p.covered)
                    .collect();
                if group.is_empty() {
                    continue;
                }
                t.pixels += 1.0;
                let layers = group.iter().map(|p| p.layers.len()).max().unwrap_or(0);
                t.layers += layers as f64;
                for j in 0..layers {
                    let seeds = group
                        .iter()
                        .filter_map(|p| p.layers.get(j).map(Vec::len))
                        .max()
                        .unwrap_or(0);
                    t.candidates += seeds as f64;
                    t.hits += (0..seeds)
                        .filter(|&k| {
                            group
                                .iter()
                                .any(|p| p.layers.get(j).and_then(|s| s.get(k)) == Some(&true))
                        })
                        .count() as f64;
                }
            }
        }
        WorkTotals {
            pixels: t.pixels * lanes,
            layers: t.layers * lanes,
            candidates: t.candidates * lanes,
            hits: t.hits * lanes,
        }
    }
}

/// Counts the coverage path's work at every pixel of the plane scene (analytic
/// level of detail, the pass's own UV origin handling as [`super::render_plane`]).
pub fn plane_work(
    view: &PlaneView,
    style: &Style,
    strokes: &[StrokeTexture],
    settings: &HatchSettings,
    seeds: &TexelSeeds,
    width: u32,
    height: u32,
) -> WorkImage {
    let camera = view.camera(width, height);
    let rays = camera.rays();
    let calibration = Calibration::of(style, strokes, settings);
    // Every layer: the counts stop at the first layer a pixel does not reach, so
    // they are the same for the hatcher's shorter list of the layers some pixel
    // reaches (`hatch::Reach`).
    let order = shaded_layers(style, layer_mask(style.layers.len()));
    let n = (width * height) as usize;
    let (mut pixels, mut value) = (Vec::with_capacity(n), Vec::with_capacity(n));
    for y in 0..height {
        for x in 0..width {
            let Some(p) = view.hit(&rays, f64::from(x), f64::from(y)) else {
                pixels.push(PixelWork::default());
                value.push(1.0);
                continue;
            };
            let point = plane_point(view, p);
            let (work, v) = pixel_work(
                style,
                strokes,
                settings,
                &calibration,
                &camera,
                &point,
                &order,
                seeds,
            );
            pixels.push(work);
            value.push(v);
        }
    }
    WorkImage {
        width,
        height,
        pixels,
        value,
    }
}

/// One pixel: the shader's `main` and `shade_layer` (coverage variant) with
/// counting.
#[allow(clippy::too_many_arguments)]
fn pixel_work(
    style: &Style,
    strokes: &[StrokeTexture],
    settings: &HatchSettings,
    calibration: &Calibration,
    camera: &crate::scene::camera::Camera,
    point: &SurfacePoint,
    order: &[usize],
    seeds: &TexelSeeds,
) -> (PixelWork, f64) {
    let mut work = PixelWork {
        covered: true,
        layers: Vec::new(),
    };
    let target = tone(
        point.normal,
        point.color,
        camera.toward_eye(point.world),
        settings,
    );
    if target <= 0.0 {
        return (work, 1.0);
    }
    let warped = calibration.warp(target);
    let mut c = 1.0;
    for &l in order {
        let layer = &style.layers[l];
        let a = tone_fraction(warped, layer.tone_range);
        if a <= 0.0 {
            break;
        }
        let (s, co) = layer.angle_deg.to_radians().sin_cos();
        let level = level_analytic(
            camera,
            point,
            DVec2::new(-s, co),
            style.density,
            settings.level_limit,
        );
        let (m, xs) = seed_space(level, DVec2::ZERO, point.uv);
        let a = calibration.drive(l, level.floor(), a, m);
        let shape = LayerShape::new(
            layer,
            &strokes[l],
            style.density,
            level.floor(),
            m,
            settings,
        );
        let mut hits = Vec::new();
        let count = layer.seeds.len();
        for &id in seeds.at(l, xs) {
            let i = usize::from(id);
            if beyond_tone(&shape, i, a, settings) {
                // The shader's loop exit: IDs ascend, and so do their ranks from
                // the ID whose rank is 0 on, so no later seed has ink; below it
                // (ranks rank_shift..N) a later ID of rank 0.. may.
                if shape.rank_shift == 0 || i >= count - shape.rank_shift {
                    break;
                }
                continue;
            }
            let delta = xs - DVec2::from(layer.seeds.seed_f64(i)) + 0.5;
            let w = delta.floor();
            let o = delta - w - 0.5;
            let surv = layer.seeds.survivor_bits(i);
            let survives =
                w.x.rem_euclid(2.0) as u8 == surv[0] && w.y.rem_euclid(2.0) as u8 == surv[1];
            let f = shape.fade(i, survives, a, m, settings);
            let ink = if f > 0.0 {
                shape.ink_inside(o, f, settings.modulate)
            } else {
                None
            };
            hits.push(ink.is_some());
            c *= 1.0 - ink.unwrap_or(0.0);
        }
        work.layers.push(hits);
    }
    (work, c * (1.0 - calibration.fill(target)))
}

/// The shader's `beyond_tone`: seed `i` and every seed of a higher tone rank have
/// tone fade 0 at tone fraction `a` (their batch starts at or beyond it).
fn beyond_tone(shape: &LayerShape<'_>, i: usize, a: f64, settings: &HatchSettings) -> bool {
    let slots = &shape.tone_slots;
    settings.tone_fade != Fade::Simultaneous
        && (shape.rank(i) / slots.batch) as f64 >= a * slots.slots
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pixel(layers: &[&[bool]]) -> PixelWork {
        PixelWork {
            covered: true,
            layers: layers.iter().map(|s| s.to_vec()).collect(),
        }
    }

    /// The counted evaluation (listed seeds only, stopping at the first one
    /// beyond the tone) composites what brute force does, and the loop exit
    /// really drops seeds part way through a layer's tone.
    #[test]
    fn counted_work_is_the_brute_force_image() {
        let style = Style::cross_hatch(16, 4, 1).unwrap();
        let strokes: Vec<StrokeTexture> = style
            .layers
            .iter()
            .map(|l| StrokeTexture::load(&l.stroke).unwrap())
            .collect();
        let (w, h) = (40, 24);
        let view = crate::reference::tone_ramp::RampView {
            tilt_deg: 30.0,
            lod_fraction: 0.5,
        }
        .plane(&style, h);
        let seeds = TexelSeeds::new(&style, &CoverageDesc::default()).unwrap();
        let base = HatchSettings {
            tone_curve: crate::method::settings::ToneCurve::Raw,
            tone_fade: Fade::Sequential,
            // The counted evaluation takes the analytic level of detail; the plane
            // reference follows `lod`, so both use that one.
            lod: crate::gpu::layout::LodMode::Analytic,
            ..HatchSettings::default()
        };
        let mut candidates = Vec::new();
        for tone in [0.13, 0.245] {
            let settings = crate::reference::tone_ramp::constant_tone(&base, tone);
            let work = plane_work(&view, &style, &strokes, &settings, &seeds, w, h);
            let brute = super::super::render_plane(&view, &style, &strokes, &settings, w, h);
            for (a, b) in work.value.iter().zip(&brute.value) {
                assert!((a - b).abs() < 1e-9, "{a} vs {b}");
            }
            let t = work.totals();
            assert_eq!(t.layers, t.pixels, "one layer reached");
            assert!(t.hits > 0.0 && t.hits <= t.candidates);
            candidates.push(t.candidates);
        }
        // Tone fraction 0.52 against 0.98 of the first layer: the same lists,
        // fewer seeds evaluated before the exit.
        assert!(candidates[0] < 0.8 * candidates[1], "{candidates:?}");
    }

    #[test]
    fn group_counts_pay_the_longest_lane() {
        // A 2x1 image: one pixel reaches two layers (3 and 1 seeds), the other one
        // layer (1 seed, a hit at k = 0; the first pixel hits at k = 2).
        let image = WorkImage {
            width: 2,
            height: 1,
            pixels: vec![pixel(&[&[false, false, true], &[false]]), pixel(&[&[true]])],
            value: vec![1.0; 2],
        };
        let per_pixel = image.totals();
        assert_eq!(per_pixel.to_array(), [2.0, 3.0, 5.0, 2.0]);
        // One group of two lanes: 2 layer iterations, 3 + 1 seed iterations, hits
        // at (0, 0) and (0, 2): every count times two lanes.
        let grouped = image.group_totals(2, 1);
        assert_eq!(grouped.to_array(), [2.0, 4.0, 8.0, 4.0]);
        // Groups of one lane are the pixels.
        assert_eq!(image.group_totals(1, 1), per_pixel);
    }
}
