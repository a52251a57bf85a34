//! Tone calibration: the mean ink of the hatching equals the target tone
//! (docs/hatching.md, "Tone reproduction").
//!
//! Left alone, a layer's ink is not its tone fraction: overlapping strokes darken
//! less than their sum, half-faded strokes count by their opacity or by their area,
//! the number of strokes in view changes across an octave of the level of detail,
//! and a stroke texture is not solid ink. The calibration is computed from the style
//! itself (seed sets, stroke textures, sizes, density, fading and modulation) when
//! the style is loaded, in two tables that the shader and the CPU reference
//! interpolate in the same way:
//!
//! 1. **Per layer, a drive table** `D_l(a, m)`: the tone fraction `a'` at which the
//!    layer alone puts mean ink `K_l a` on the page at level fraction `m`. `K_l` is
//!    the least mean ink the layer reaches at full drive over the octave, so the
//!    layer's ink becomes linear in `a` and the same at every level fraction. The
//!    mean ink of a layer at `(a', m)` is measured over one seed-space period
//!    (`[0, 2)^2`, which holds every seed and survivor parity) on a jittered grid,
//!    with the reference's own stroke evaluation ([`layer_mean_ink`]).
//! 2. **A tone warp** `W(t)`: the tone `t'` at which the composite ink of the
//!    linearized layers, `1 - prod_l (1 - K_l a_l(t'))`, equals `t` (layers use
//!    independent seed sets and angles, so their inks multiply on average). Tones
//!    beyond the most ink the style reaches map to full drive.
//!
//! 3. **Fill** (optional, `HatchSettings::tone_fill`): tones beyond the most ink
//!    the strokes reach get a flat wash under the strokes, so that the composite
//!    still equals the tone up to 1 (a sketch shaded with the side of the pencil).
//!
//! With [`ToneCurve::Raw`] the tables are the identity and there is no fill: the
//! behaviour before calibration, for comparison.

use std::sync::{Arc, Mutex};

use glam::DVec2;

use crate::gpu::layout::{
    CALIBRATION_DRIVE_SAMPLES, CALIBRATION_LEVEL_SAMPLES, CALIBRATION_TONE_SAMPLES,
};
use crate::method::settings::HatchSettings;
use crate::method::settings::ToneCurve;
use crate::method::shading::LayerShape;
use crate::method::stroke::StrokeTexture;
use crate::method::style::Modulate;
use crate::method::style::{LayerStyle, Style};

const TONES: usize = CALIBRATION_TONE_SAMPLES as usize;
const DRIVES: usize = CALIBRATION_DRIVE_SAMPLES as usize;
const LEVELS: usize = CALIBRATION_LEVEL_SAMPLES as usize;
// The largest table fits the uniform buffer the shader declares.
const _: () = assert!(
    1 + TONES + crate::gpu::layout::MAX_LAYERS as usize * LEVELS * DRIVES
        <= 4 * crate::gpu::layout::CALIBRATION_VEC4S as usize
);

/// The calibration of one style under one set of fading settings: the table the
/// hatching pass reads (`calibration[]`), and what it was made from.
#[derive(Clone, Debug, PartialEq)]
pub struct Calibration {
    /// The tone where the fill starts (1: no fill), the tone warp
    /// (`CALIBRATION_TONE_SAMPLES` values over tone 0..=1), then per layer its drive
    /// table, rows of `CALIBRATION_DRIVE_SAMPLES` tone fractions,
    /// one row per level fraction (`CALIBRATION_LEVEL_SAMPLES` over 0..=1).
    table: Vec<f32>,
    /// `K_l`: the mean ink each layer alone reaches at full drive (least over the
    /// octave); `None` when raw.
    layer_ink: Option<Vec<f64>>,
}

impl Calibration {
    /// The identity: tone fractions drive the fading directly.
    pub fn raw(layer_count: usize) -> Self {
        let mut table = vec![1.0f32];
        table.extend((0..TONES).map(|i| (i as f64 / (TONES - 1) as f64) as f32));
        for _ in 0..layer_count {
            for _ in 0..LEVELS {
                table.extend((0..DRIVES).map(|j| (j as f64 / (DRIVES - 1) as f64) as f32));
            }
        }
        Self {
            table,
            layer_ink: None,
        }
    }

    /// The calibration of `style` drawn with `strokes` (what the GPU samples) and
    /// the fading of `settings`, or the identity for [`ToneCurve::Raw`]. Computed
    /// once per style and settings, then shared: [`CalibrationSource::of`], then
    /// [`CalibrationSource::get`].
    pub fn of(style: &Style, strokes: &[StrokeTexture], settings: &HatchSettings) -> Arc<Self> {
        CalibrationSource::of(style, strokes).get(settings)
    }

    /// [`Calibration::of`] without the cache.
    pub fn compute(style: &Style, strokes: &[StrokeTexture], settings: &HatchSettings) -> Self {
        if settings.tone_curve == ToneCurve::Raw {
            return Self::raw(style.layers.len());
        }
        let drives: Vec<f64> = (0..DRIVES)
            .map(|j| j as f64 / (DRIVES - 1) as f64)
            .collect();
        // One layer per thread: the layers are independent.
        let per_layer: Vec<(f64, Vec<f32>)> = std::thread::scope(|scope| {
            let jobs: Vec<_> = style
                .layers
                .iter()
                .zip(strokes)
                .map(|(layer, stroke)| {
                    let drives = &drives;
                    scope.spawn(move || drive_table(layer, stroke, style.density, settings, drives))
                })
                .collect();
            jobs.into_iter()
                .map(|j| j.join().unwrap_or_else(|e| std::panic::resume_unwind(e)))
                .collect()
        });
        let (layer_ink, drive_tables): (Vec<f64>, Vec<Vec<f32>>) = per_layer.into_iter().unzip();
        let ranges: Vec<[f64; 2]> = style.layers.iter().map(|l| l.tone_range).collect();
        let composite = |t: f64| {
            1.0 - ranges
                .iter()
                .zip(&layer_ink)
                .map(|(r, k)| 1.0 - k * tone_fraction(t, *r))
                .product::<f64>()
        };
        let most = composite(1.0);
        let fill_from = if settings.tone_fill { most } else { 1.0 };
        let mut table = vec![fill_from as f32];
        table.extend((0..TONES).map(|i| {
            let t = i as f64 / (TONES - 1) as f64;
            if t >= most {
                return 1.0;
            }
            // Bisection on the monotone composite.
            let (mut lo, mut hi) = (0.0f64, 1.0f64);
            for _ in 0..60 {
                let mid = 0.5 * (lo + hi);
                if composite(mid) < t {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            hi as f32
        }));
        for t in drive_tables {
            table.extend(t);
        }
        Self {
            table,
            layer_ink: Some(layer_ink),
        }
    }

    /// The table the hatching pass reads.
    pub fn table(&self) -> &[f32] {
        &self.table
    }

    /// The mean ink each layer alone reaches at full drive (`None`: raw).
    pub fn layer_ink(&self) -> Option<&[f64]> {
        self.layer_ink.as_deref()
    }

    /// The most mean ink the strokes reach, at tone 1 (`None`: raw, unknown);
    /// with the fill the style reaches 1.
    pub fn max_ink(&self) -> Option<f64> {
        self.layer_ink
            .as_ref()
            .map(|k| 1.0 - k.iter().map(|k| 1.0 - k).product::<f64>())
    }

    /// The warped tone `t'` for a target tone (the shader's `warp_tone`).
    pub fn warp(&self, tone: f64) -> f64 {
        lerp_table(&self.table[1..1 + TONES], tone)
    }

    /// The fill's ink at a target tone (the shader's `fill_ink`): 0 up to the most
    /// the strokes reach, then what is left to reach the tone.
    pub fn fill(&self, tone: f64) -> f64 {
        let from = f64::from(self.table[0]);
        ((tone - from) / (1.0 - from).max(1e-30)).clamp(0.0, 1.0)
    }

    /// The drive of `layer` at tone fraction `a` and level fraction `m` (the
    /// shader's `layer_drive`).
    pub fn drive(&self, layer: usize, a: f64, m: f64) -> f64 {
        let base = 1 + TONES + layer * LEVELS * DRIVES;
        let y = m.clamp(0.0, 1.0) * (LEVELS - 1) as f64;
        let k = (y.floor() as usize).min(LEVELS - 2);
        let fy = y - k as f64;
        let row = |k: usize| &self.table[base + k * DRIVES..base + (k + 1) * DRIVES];
        let lo = lerp_table(row(k), a);
        let hi = lerp_table(row(k + 1), a);
        lo + (hi - lo) * fy
    }
}

/// One layer's `K_l` and drive table (rows over the level fraction).
fn drive_table(
    layer: &LayerStyle,
    stroke: &StrokeTexture,
    density: f64,
    settings: &HatchSettings,
    drives: &[f64],
) -> (f64, Vec<f32>) {
    // Mean ink over drive, per level fraction.
    let mut ink: Vec<Vec<f64>> = (0..LEVELS)
        .map(|k| {
            let m = k as f64 / (LEVELS - 1) as f64;
            layer_mean_ink(layer, stroke, density, settings, drives, m)
        })
        .collect();
    // Level fraction 1 is the next level's 0 (the survivors are the next level's
    // seed set, their fade order turned by one: `tone_rank`): the two rows must
    // agree, or the drive would jump where the level crosses an integer. They
    // differ by the grid's sampling and by the window of IDs the tone draws; use
    // their mean.
    let ends: Vec<f64> = ink[0]
        .iter()
        .zip(&ink[LEVELS - 1])
        .map(|(a, b)| 0.5 * (a + b))
        .collect();
    ink[0].clone_from(&ends);
    ink[LEVELS - 1] = ends;
    let k_l = ink.iter().map(|row| row[DRIVES - 1]).fold(1.0, f64::min);
    let mut table = Vec::with_capacity(LEVELS * DRIVES);
    for row in &ink {
        for j in 0..DRIVES {
            let want = k_l * j as f64 / (DRIVES - 1) as f64;
            table.push(invert_piecewise(drives, row, want) as f32);
        }
    }
    (k_l, table)
}

/// The calibration cache: the styles calibrated last, each drawn with its stroke
/// textures, and their calibrations by fading settings. One for the process, so
/// that every renderer and CPU reference of a style shares its calibrations.
static SOURCES: Mutex<Vec<CalibrationSource>> = Mutex::new(Vec::new());

/// How many styles [`SOURCES`] keeps, and how many calibrations of each.
const KEPT: usize = 8;

/// A style drawn with its stroke textures, and the calibrations of it made so far
/// (the last few, by fading key): its entry in the calibration cache. Whoever
/// draws one style for long (`StyleResources`) holds it, so that its look-ups
/// skip comparing the style and the textures.
#[derive(Clone)]
pub struct CalibrationSource(Arc<Source>);

struct Source {
    style: Style,
    strokes: Vec<StrokeTexture>,
    calibrations: Mutex<Vec<(Key, Arc<Calibration>)>>,
}

impl CalibrationSource {
    /// The cache's entry of `style` drawn with `strokes`, made if it has none
    /// (dropping the entry used longest ago when it holds `KEPT`).
    pub fn of(style: &Style, strokes: &[StrokeTexture]) -> Self {
        let mut sources = SOURCES.lock().unwrap_or_else(|e| e.into_inner());
        if let Some(i) = sources
            .iter()
            .position(|s| s.0.style == *style && s.0.strokes.as_slice() == strokes)
        {
            let source = sources.remove(i);
            sources.push(source.clone());
            return source;
        }
        let source = Self(Arc::new(Source {
            style: style.clone(),
            strokes: strokes.to_vec(),
            calibrations: Mutex::new(Vec::new()),
        }));
        if sources.len() >= KEPT {
            sources.remove(0);
        }
        sources.push(source.clone());
        source
    }

    /// The calibration for the fading of `settings`: the one made before for
    /// settings of the same key, else computed now ([`Calibration::compute`]) and
    /// kept (the last `KEPT`).
    pub fn get(&self, settings: &HatchSettings) -> Arc<Calibration> {
        let key = Key::of(settings);
        // Held while computing: another thread asking for the same calibration
        // waits for this one instead of computing it again.
        let mut calibrations = self
            .0
            .calibrations
            .lock()
            .unwrap_or_else(|e| e.into_inner());
        if let Some((_, c)) = calibrations.iter().find(|(k, _)| *k == key) {
            return c.clone();
        }
        let c = Arc::new(Calibration::compute(
            &self.0.style,
            &self.0.strokes,
            settings,
        ));
        if calibrations.len() >= KEPT {
            calibrations.remove(0);
        }
        calibrations.push((key, c.clone()));
        c
    }
}

/// What the calibration depends on besides the style: two settings with the same
/// key have the same calibration of a style.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Key {
    tone_fade: crate::method::style::Fade,
    lod_fade: crate::method::style::Fade,
    modulate: Modulate,
    interleave: f64,
    curve: ToneCurve,
    fill: bool,
}

impl Key {
    /// The key of `s`.
    fn of(s: &HatchSettings) -> Self {
        Self {
            tone_fade: s.tone_fade,
            lod_fade: s.lod_fade,
            modulate: s.modulate,
            interleave: s.interleave,
            curve: s.tone_curve,
            fill: s.tone_fill,
        }
    }
}

/// A layer's tone fraction at tone `t` (the shader's `a`).
pub fn tone_fraction(t: f64, range: [f64; 2]) -> f64 {
    ((t - range[0]) / (range[1] - range[0]).max(1e-30)).clamp(0.0, 1.0)
}

/// Linear interpolation in `table` (samples over 0..=1) at `x`, as the shader does
/// it: clamp, split into index and fraction, mix the f32 samples.
fn lerp_table(table: &[f32], x: f64) -> f64 {
    let n = table.len();
    let x = x.clamp(0.0, 1.0) * (n - 1) as f64;
    let i = (x.floor() as usize).min(n - 2);
    let f = x - i as f64;
    let (a, b) = (f64::from(table[i]), f64::from(table[i + 1]));
    a + (b - a) * f
}

/// The `x` where the non-decreasing piecewise-linear function through
/// `(xs[i], ys[i])` first reaches `y` (clamped to the ends).
fn invert_piecewise(xs: &[f64], ys: &[f64], y: f64) -> f64 {
    if y <= ys[0] {
        return xs[0];
    }
    for i in 1..xs.len() {
        if ys[i] >= y {
            let span = ys[i] - ys[i - 1];
            let f = if span > 0.0 {
                (y - ys[i - 1]) / span
            } else {
                1.0
            };
            return xs[i - 1] + (xs[i] - xs[i - 1]) * f;
        }
    }
    xs[xs.len() - 1]
}

/// A fixed jitter in [0, 1)^2 for grid cell (x, y).
fn jitter(x: usize, y: usize) -> DVec2 {
    let mut h = (x as u32).wrapping_mul(0x9e37_79b1) ^ (y as u32).wrapping_mul(0x85eb_ca77);
    h ^= h >> 15;
    h = h.wrapping_mul(0x2c1b_3c6d);
    h ^= h >> 12;
    let a = f64::from(h & 0xffff) / 65536.0;
    let b = f64::from(h >> 16) / 65536.0;
    DVec2::new(a, b)
}

/// The x extent of the convex polygon `corners` within the band `y0 <= y <= y1`.
fn band_extent(corners: &[DVec2; 4], (y0, y1): (f64, f64)) -> Option<(f64, f64)> {
    let mut lo = f64::INFINITY;
    let mut hi = f64::NEG_INFINITY;
    for (k, &p) in corners.iter().enumerate() {
        if (y0..=y1).contains(&p.y) {
            lo = lo.min(p.x);
            hi = hi.max(p.x);
        }
        let q = corners[(k + 1) % 4];
        for y in [y0, y1] {
            if (p.y - y) * (q.y - y) <= 0.0 && p.y != q.y {
                let x = p.x + (y - p.y) / (q.y - p.y) * (q.x - p.x);
                lo = lo.min(x);
                hi = hi.max(x);
            }
        }
    }
    (lo <= hi).then_some((lo, hi))
}

/// The mean ink of one layer alone, over its whole seed-space period, at each tone
/// fraction of `drives` and level fraction `m` of nesting level 0, with the fading
/// and modulation of `settings`: `1 - E[prod_i (1 - alpha_i)]` with the
/// reference's own per-seed evaluation, on a jittered grid of 96 (opacity) or 48
/// (size modulation) samples per seed-space unit. (At level `n` the fades follow
/// [`crate::method::shading::tone_rank`]: the seeds a tone draws are another
/// window of consecutive IDs, whose mean ink differs a little.)
pub fn layer_mean_ink(
    layer: &LayerStyle,
    stroke: &StrokeTexture,
    density: f64,
    settings: &HatchSettings,
    drives: &[f64],
    m: f64,
) -> Vec<f64> {
    let res = match settings.modulate {
        Modulate::Opacity => 96usize,
        Modulate::Size => 48,
    };
    let g = 2 * res;
    let nd = drives.len();
    let shape = LayerShape::new(layer, stroke, density, 0.0, m, settings);
    let (s, co) = shape.rotation;
    let half = DVec2::from(layer.stroke_px) * shape.scale * 0.5;
    // The stroke rectangle around its seed (the same for every seed), and how far
    // it reaches along y.
    let reach_y = (s.abs() * half.x + co.abs() * half.y).min(0.5);
    let (u, v) = (DVec2::new(co, s), DVec2::new(-s, co));
    let corners = [
        u * half.x + v * half.y,
        -u * half.x + v * half.y,
        -u * half.x - v * half.y,
        u * half.x - v * half.y,
    ];
    // Product of (1 - alpha) per cell and drive, cell-major.
    let mut c = vec![1.0f64; g * g * nd];
    let mut fades = vec![0.0f64; nd];
    let res_f = res as f64;
    for i in 0..layer.seeds.len() {
        let seed = DVec2::from(layer.seeds.seed_f64(i));
        let surv = layer.seeds.survivor_bits(i);
        for (cx, cy) in [(0u8, 0u8), (1, 0), (0, 1), (1, 1)] {
            let survives = cx == surv[0] && cy == surv[1];
            for (f, &a) in fades.iter_mut().zip(drives) {
                *f = shape.fade(i, survives, a, m, settings);
            }
            if fades.iter().all(|&f| f <= 0.0) {
                continue;
            }
            let centre = seed + DVec2::new(f64::from(cx), f64::from(cy));
            let y0 = ((centre.y - reach_y) * res_f).floor() as i64 - 1;
            let y1 = ((centre.y + reach_y) * res_f).ceil() as i64 + 1;
            for gy in y0..=y1 {
                let wy = gy.rem_euclid(g as i64) as usize;
                // Cells in this row sample anywhere in its height: take the x
                // extent of the rectangle within the band.
                let band = (
                    gy as f64 / res_f - centre.y,
                    (gy + 1) as f64 / res_f - centre.y,
                );
                let Some((x_lo, x_hi)) = band_extent(&corners, band) else {
                    continue;
                };
                let x_lo = x_lo.max(-0.5);
                let x_hi = x_hi.min(0.5);
                if x_lo > x_hi {
                    continue;
                }
                let gx0 = ((centre.x + x_lo) * res_f).floor() as i64 - 1;
                let gx1 = ((centre.x + x_hi) * res_f).ceil() as i64 + 1;
                for gx in gx0..=gx1 {
                    let wx = gx.rem_euclid(g as i64) as usize;
                    let p = DVec2::new(gx as f64, gy as f64) + jitter(wx, wy);
                    let o = p / res_f - centre;
                    if !(o.x >= -0.5 && o.x < 0.5 && o.y >= -0.5 && o.y < 0.5) {
                        continue;
                    }
                    let cell = &mut c[(wy * g + wx) * nd..(wy * g + wx + 1) * nd];
                    match settings.modulate {
                        Modulate::Opacity => {
                            let ink = shape.ink(o, 1.0, Modulate::Opacity);
                            if ink > 0.0 {
                                for (cd, &f) in cell.iter_mut().zip(&fades) {
                                    if f > 0.0 {
                                        *cd *= 1.0 - f * ink;
                                    }
                                }
                            }
                        }
                        Modulate::Size => {
                            for (cd, &f) in cell.iter_mut().zip(&fades) {
                                if f > 0.0 {
                                    *cd *= 1.0 - shape.ink(o, f, Modulate::Size);
                                }
                            }
                        }
                    }
                }
            }
        }
    }
    let cells = (g * g) as f64;
    (0..nd)
        .map(|d| 1.0 - c.iter().skip(d).step_by(nd).sum::<f64>() / cells)
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::method::shading::shade_layer;
    use crate::method::style::Fade;

    /// The grid estimate of a layer's mean ink agrees with brute-force shading of
    /// random points (the reference's `shade_layer`) to within the sampling error.
    #[test]
    fn mean_ink_matches_brute_force_sampling() {
        let style = Style::cross_hatch(16, 1, 3).unwrap();
        let stroke = StrokeTexture::pencil();
        let settings = HatchSettings::default();
        let layer = &style.layers[0];
        for m in [0.0, 0.5] {
            let grid = layer_mean_ink(layer, &stroke, style.density, &settings, &[0.5, 1.0], m);
            for (d, &a) in [0.5, 1.0].iter().enumerate() {
                let n = 40_000;
                let mut sum = 0.0;
                let mut state = 12345u64;
                for _ in 0..n {
                    let mut next = || {
                        state = state
                            .wrapping_mul(6364136223846793005)
                            .wrapping_add(1442695040888963407);
                        (state >> 11) as f64 / (1u64 << 53) as f64
                    };
                    let xs = DVec2::new(2.0 * next(), 2.0 * next());
                    sum += 1.0
                        - shade_layer(1.0, layer, &stroke, style.density, xs, 0.0, m, a, &settings);
                }
                let mc = sum / f64::from(n);
                // Standard error of the Monte Carlo mean is about 0.002 here.
                assert!(
                    (grid[d] - mc).abs() < 0.01,
                    "m {m} a {a}: grid {} vs sampled {mc}",
                    grid[d]
                );
            }
        }
    }

    /// The level fade takes its strokes from every tone alike, so the drive that
    /// keeps a layer's mean ink hardly moves over an octave: the tone fade then
    /// switches (nearly) no stroke while only the level changes. Ordered by the
    /// tone rank itself the level fade took out the strokes the tone draws first,
    /// and the drive of this layer (the pencil preset's first) swung over each
    /// octave by max/min 1.9 to 2.6 at tones 0.1 to 0.3 (measured with the rank
    /// as the order); with the bit-reversed order, 1.16 to 1.41: the 25% more
    /// strokes in view mid-octave that a fade linear in the level fraction leaves
    /// (the simultaneous fade's own swing), and the few strokes a low tone draws.
    #[test]
    fn the_drive_hardly_moves_over_an_octave() {
        let mut style = Style::cross_hatch(64, 1, 1).unwrap();
        style.density = 1.0 / 80.0;
        style.layers[0].stroke_px = [30.0, 4.0];
        let strokes = vec![StrokeTexture::pencil()];
        for fade in [Fade::Sequential, Fade::Interleaved] {
            let settings = HatchSettings {
                tone_fade: fade,
                lod_fade: fade,
                ..HatchSettings::default()
            };
            let cal = Calibration::compute(&style, &strokes, &settings);
            for a in [0.1, 0.2, 0.3] {
                let drives: Vec<f64> = (0..=16)
                    .map(|k| cal.drive(0, a, f64::from(k) / 16.0))
                    .collect();
                let (lo, hi) = drives
                    .iter()
                    .fold((f64::MAX, 0.0f64), |(lo, hi), &d| (lo.min(d), hi.max(d)));
                assert!(
                    lo > 0.0 && hi / lo < 1.5,
                    "{fade:?} tone {a}: drives {drives:.3?}"
                );
            }
        }
    }

    /// The raw tables are the identity; calibrated tables are monotone and
    /// continuous across integer levels.
    #[test]
    fn tables_are_identity_when_raw_and_monotone_when_calibrated() {
        let style = Style::cross_hatch(16, 2, 1).unwrap();
        let strokes = vec![StrokeTexture::pencil(); 2];
        let raw = Calibration::raw(2);
        for t in [0.0, 0.3, 0.77, 1.0] {
            assert!((raw.warp(t) - t).abs() < 1e-6);
            assert!((raw.drive(1, t, 0.4) - t).abs() < 1e-6);
        }
        let cal = Calibration::compute(&style, &strokes, &HatchSettings::default());
        let k = cal.layer_ink().unwrap();
        assert!(k.iter().all(|&k| k > 0.05 && k < 1.0), "{k:?}");
        let mut last = -1.0;
        for i in 0..=100 {
            let w = cal.warp(f64::from(i) / 100.0);
            assert!(w >= last, "warp not monotone at {i}");
            last = w;
        }
        for l in 0..2 {
            // Continuous where the level crosses an integer: fraction 1 is the
            // next level's 0.
            for i in 0..=20 {
                let a = f64::from(i) / 20.0;
                assert_eq!(
                    cal.drive(l, a, 0.0),
                    cal.drive(l, a, 1.0),
                    "layer {l} a {a}"
                );
            }
            for m in [0.0, 0.3, 0.99] {
                let mut last = -1.0;
                for i in 0..=50 {
                    let d = cal.drive(l, f64::from(i) / 50.0, m);
                    assert!(d >= last - 1e-9 && (0.0..=1.0).contains(&d));
                    last = d;
                }
            }
        }
    }
}
