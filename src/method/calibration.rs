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
use crate::method::shading::{fade_in, rank_shift, LayerShape};
use crate::method::stroke::StrokeTexture;
use crate::method::style::{Fade, Modulate};
use crate::method::style::{LayerStyle, Style};

const TONES: usize = CALIBRATION_TONE_SAMPLES as usize;
const DRIVES: usize = CALIBRATION_DRIVE_SAMPLES as usize;
const LEVELS: usize = CALIBRATION_LEVEL_SAMPLES as usize;

/// The calibration of one style under one set of fading settings: the table the
/// hatching pass reads (`calibration[]`), and what it was made from.
#[derive(Clone, Debug, PartialEq)]
pub struct Calibration {
    /// The tone where the fill starts (1: no fill), the tone warp
    /// (`CALIBRATION_TONE_SAMPLES` values over tone 0..=1), then for each of
    /// `MAX_LAYERS` layers where its drive tables start and how many there are
    /// (its rank shift classes, [`Calibration::drive`]), then the drive tables:
    /// rows of `CALIBRATION_DRIVE_SAMPLES` tone fractions, one row per level
    /// fraction (`CALIBRATION_LEVEL_SAMPLES` over 0..=1).
    table: Vec<f32>,
    /// `K_l`: the mean ink each layer alone reaches at full drive (least over the
    /// octave); `None` when raw.
    layer_ink: Option<Vec<f64>>,
}

impl Calibration {
    /// The identity: tone fractions drive the fading directly.
    pub fn raw(layer_count: usize) -> Self {
        let identity: Vec<f32> = (0..LEVELS)
            .flat_map(|_| (0..DRIVES).map(|j| (j as f64 / (DRIVES - 1) as f64) as f32))
            .collect();
        let warp = (0..TONES).map(|i| (i as f64 / (TONES - 1) as f64) as f32);
        Self {
            table: assemble(1.0, warp, vec![vec![identity]; layer_count]),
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
        let per_layer: Vec<(f64, Vec<Vec<f32>>)> = std::thread::scope(|scope| {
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
        let (layer_ink, drive_tables): (Vec<f64>, Vec<Vec<Vec<f32>>>) =
            per_layer.into_iter().unzip();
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
        let warp = (0..TONES).map(|i| {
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
        });
        Self {
            table: assemble(fill_from as f32, warp, drive_tables),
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

    /// The drive of `layer` at tone fraction `a` at nesting level `n` (an
    /// integer) and level fraction `m` (the shader's `layer_drive`). A layer whose
    /// tone fade has an order has one drive table per rank shift `n mod N`
    /// ([`crate::method::shading::tone_rank`]: at level `n` a tone draws another
    /// window of seeds), else one for every level.
    pub fn drive(&self, layer: usize, n: f64, a: f64, m: f64) -> f64 {
        let index = 1 + TONES + 2 * layer;
        let classes = self.table[index + 1] as usize;
        let base = self.table[index] as usize + rank_shift(n, classes) * LEVELS * DRIVES;
        let y = m.clamp(0.0, 1.0) * (LEVELS - 1) as f64;
        let k = (y.floor() as usize).min(LEVELS - 2);
        let fy = y - k as f64;
        let row = |k: usize| &self.table[base + k * DRIVES..base + (k + 1) * DRIVES];
        let lo = lerp_table(row(k), a);
        let hi = lerp_table(row(k + 1), a);
        lo + (hi - lo) * fy
    }
}

/// The calibration table from the fill's start, the warp and per layer its drive
/// tables (one per rank shift class), in the order [`Calibration::table`] says.
fn assemble(
    fill_from: f32,
    warp: impl Iterator<Item = f32>,
    layers: Vec<Vec<Vec<f32>>>,
) -> Vec<f32> {
    let mut table = vec![fill_from];
    table.extend(warp);
    let index = table.len();
    table.resize(index + 2 * crate::gpu::layout::MAX_LAYERS as usize, 0.0);
    for (l, tables) in layers.into_iter().enumerate() {
        table[index + 2 * l] = table.len() as f32;
        table[index + 2 * l + 1] = tables.len() as f32;
        for t in tables {
            table.extend(t);
        }
    }
    table
}

/// The most seeds a layer may have for a drive table per rank shift: the tables
/// cost `N` passes over the `N` seeds' cells per level row, against one brute-force
/// pass over the drives, so the cost grows with `N` against the one table (less
/// at 64 seeds sequential, 1.5 times interleaved; 2 and 8 times at 256).
/// Larger layers keep one table, made at level 0.
const SHIFTED_SEEDS_MAX: usize = 64;

/// One layer's `K_l` and drive tables (rows over the level fraction): one per
/// rank shift `0..N` when its tone fade has an order and it has at most
/// `SHIFTED_SEEDS_MAX` seeds, else one.
fn drive_table(
    layer: &LayerStyle,
    stroke: &StrokeTexture,
    density: f64,
    settings: &HatchSettings,
    drives: &[f64],
) -> (f64, Vec<Vec<f32>>) {
    // Mean ink over drive, per rank shift and level fraction.
    let one_table =
        settings.tone_fade == Fade::Simultaneous || layer.seeds.len() > SHIFTED_SEEDS_MAX;
    let mut ink: Vec<Vec<Vec<f64>>> = if one_table {
        vec![(0..LEVELS)
            .map(|k| {
                layer_mean_ink(
                    layer,
                    stroke,
                    density,
                    settings,
                    drives,
                    0.0,
                    level_fraction(k),
                )
            })
            .collect()]
    } else {
        shifted_rows(layer, stroke, density, settings, drives)
    };
    // Level fraction 1 at level n is level fraction 0 at level n + 1 (the
    // survivors are the next level's seed set with the same ranks: `tone_rank`),
    // so shift s's last row and shift s + 1's first must agree, or the drive
    // would jump where the level crosses an integer. They differ by the grid's
    // sampling; use their mean.
    let classes = ink.len();
    for s in 0..classes {
        let next = (s + 1) % classes;
        let ends: Vec<f64> = ink[s][LEVELS - 1]
            .iter()
            .zip(&ink[next][0])
            .map(|(a, b)| 0.5 * (a + b))
            .collect();
        ink[next][0].clone_from(&ends);
        ink[s][LEVELS - 1] = ends;
    }
    let k_l = ink
        .iter()
        .flatten()
        .map(|row| row[DRIVES - 1])
        .fold(1.0, f64::min);
    let tables = ink
        .iter()
        .map(|rows| {
            let mut table = Vec::with_capacity(LEVELS * DRIVES);
            for row in rows {
                for j in 0..DRIVES {
                    let want = k_l * j as f64 / (DRIVES - 1) as f64;
                    table.push(invert_piecewise(drives, row, want) as f32);
                }
            }
            table
        })
        .collect();
    (k_l, tables)
}

/// The level fraction of drive-table row `k`.
fn level_fraction(k: usize) -> f64 {
    k as f64 / (LEVELS - 1) as f64
}

/// Samples per seed-space unit of the grid on which [`shifted_rows`] measures
/// the mean ink of every rank shift.
const SHIFTED_RES: usize = 48;

/// A layer's mean ink `[shift][level row][drive]` for every rank shift of a tone
/// fade with an order ([`shifted_mean_inks`], on a grid of `SHIFTED_RES`).
fn shifted_rows(
    layer: &LayerStyle,
    stroke: &StrokeTexture,
    density: f64,
    settings: &HatchSettings,
    drives: &[f64],
) -> Vec<Vec<Vec<f64>>> {
    let rows: Vec<Vec<Vec<f64>>> = (0..LEVELS)
        .map(|k| {
            shifted_mean_inks(
                layer,
                stroke,
                density,
                settings,
                drives,
                level_fraction(k),
                SHIFTED_RES,
            )
        })
        .collect();
    (0..layer.seeds.len())
        .map(|s| rows.iter().map(|row| row[s].clone()).collect())
        .collect()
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

/// Samples per seed-space unit of the mean-ink grid: 96 (opacity) or 48 (size
/// modulation).
fn grid_resolution(modulate: Modulate) -> usize {
    match modulate {
        Modulate::Opacity => 96,
        Modulate::Size => 48,
    }
}

/// Visits the grid cells (of `g` per side, `res` per seed-space unit, wrapped)
/// whose jittered sample lies in the stroke rectangle of `shape` centred at
/// `centre`: `visit(cell, o)` with `o` the sample's offset from the centre.
fn visit_stroke(
    shape: &LayerShape,
    centre: DVec2,
    res: usize,
    mut visit: impl FnMut(usize, DVec2),
) {
    let g = 2 * res;
    let (s, co) = shape.rotation;
    let half = DVec2::from(shape.layer.stroke_px) * shape.scale * 0.5;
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
    let res_f = res as f64;
    let y0 = ((centre.y - reach_y) * res_f).floor() as i64 - 1;
    let y1 = ((centre.y + reach_y) * res_f).ceil() as i64 + 1;
    for gy in y0..=y1 {
        let wy = gy.rem_euclid(g as i64) as usize;
        // Cells in this row sample anywhere in its height: take the x extent of
        // the rectangle within the band.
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
            if o.x >= -0.5 && o.x < 0.5 && o.y >= -0.5 && o.y < 0.5 {
                visit(wy * g + wx, o);
            }
        }
    }
}

/// The mean ink of one layer alone, over its whole seed-space period, at each tone
/// fraction of `drives` and level fraction `m` of nesting level `level` (whose
/// rank shift orders the fades, [`crate::method::shading::tone_rank`]), with the
/// fading and modulation of `settings`: `1 - E[prod_i (1 - alpha_i)]` with the
/// reference's own per-seed evaluation, on a jittered grid of 96 (opacity) or 48
/// (size modulation) samples per seed-space unit. Brute force over the drives;
/// [`shifted_mean_inks`] gives the same for every rank shift at once.
#[allow(clippy::too_many_arguments)]
pub fn layer_mean_ink(
    layer: &LayerStyle,
    stroke: &StrokeTexture,
    density: f64,
    settings: &HatchSettings,
    drives: &[f64],
    level: f64,
    m: f64,
) -> Vec<f64> {
    let res = grid_resolution(settings.modulate);
    let g = 2 * res;
    let nd = drives.len();
    let shape = LayerShape::new(layer, stroke, density, level, m, settings);
    // Product of (1 - alpha) per cell and drive, cell-major.
    let mut c = vec![1.0f64; g * g * nd];
    let mut fades = vec![0.0f64; nd];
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
            visit_stroke(&shape, centre, res, |cell, o| {
                let cell = &mut c[cell * nd..(cell + 1) * nd];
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
            });
        }
    }
    let cells = (g * g) as f64;
    (0..nd)
        .map(|d| 1.0 - c.iter().skip(d).step_by(nd).sum::<f64>() / cells)
        .collect()
}

/// One copy of a seed in the seed-space period: whether its cell keeps it at the
/// next coarser level, and the grid cells its stroke covers with the ink there at
/// full fade (opacity modulation: cells with ink only) and the sample's offset
/// from the seed (size modulation scales the stroke by the fade).
struct CopyCells {
    survives: bool,
    cells: Vec<(u32, f64)>,
    offsets: Vec<DVec2>,
}

/// [`layer_mean_ink`] at level fraction `m` for each rank shift `0..N` of a
/// layer of `N` seeds when the tone fade has an order (sequential
/// or interleaved), on a grid of `res` samples per seed-space unit:
/// `[shift][drive]`, equal to `layer_mean_ink` at level `shift` up to rounding.
///
/// The strokes' cells are found once; then for each shift the seeds are added in
/// the order of their rank, a batch of the tone fade (one seed when sequential)
/// at a time, keeping the product of `1 - alpha` per cell and its sum. A drive
/// draws every batch before its own in full and its own in part (all its seeds at
/// one tone fade `w`): its mean ink is the sum before that batch plus what the
/// batch's strokes, at `w`, change in the cells they cover, tracked per cell from
/// the batch's first stroke there on. So each shift costs one pass over the
/// strokes' cells (with a product per drive in part of the batch), not one per
/// drive.
#[allow(clippy::too_many_arguments)]
fn shifted_mean_inks(
    layer: &LayerStyle,
    stroke: &StrokeTexture,
    density: f64,
    settings: &HatchSettings,
    drives: &[f64],
    m: f64,
    res: usize,
) -> Vec<Vec<f64>> {
    let g = 2 * res;
    let cells = g * g;
    let count = layer.seeds.len();
    let nd = drives.len();
    let base = LayerShape::new(layer, stroke, density, 0.0, m, settings);
    let by_size = settings.modulate == Modulate::Size;
    let copies: Vec<[CopyCells; 4]> = (0..count)
        .map(|i| {
            let seed = DVec2::from(layer.seeds.seed_f64(i));
            let surv = layer.seeds.survivor_bits(i);
            [(0u8, 0u8), (1, 0), (0, 1), (1, 1)].map(|(cx, cy)| {
                let centre = seed + DVec2::new(f64::from(cx), f64::from(cy));
                let mut copy = CopyCells {
                    survives: cx == surv[0] && cy == surv[1],
                    cells: Vec::new(),
                    offsets: Vec::new(),
                };
                visit_stroke(&base, centre, res, |cell, o| {
                    let ink = base.ink(o, 1.0, settings.modulate);
                    if by_size || ink > 0.0 {
                        copy.cells.push((cell as u32, ink));
                        if by_size {
                            copy.offsets.push(o);
                        }
                    }
                });
                copy
            })
        })
        .collect();
    let batch = base.tone_slots.batch;
    // Per cell: the product of 1 - alpha of the strokes drawn in full (p); from
    // the current batch's first stroke there on (epoch), p then and each drive in
    // part's product over the batch so far (`1 + nd` per cell).
    let mut p = vec![1.0f64; cells];
    let width = 1 + nd;
    let mut scratch = vec![0.0f64; cells * width];
    let mut epoch = vec![usize::MAX; cells];
    let mut batches = 0usize;
    let cells_f = cells as f64;
    (0..count)
        .map(|shift| {
            let mut shape = base;
            shape.rank_shift = shift;
            p.fill(1.0);
            let mut sum = cells_f;
            let mut ink = vec![f64::NAN; nd];
            let mut open: Vec<usize> = (0..nd).collect();
            if batch == 1 && !by_size {
                // One seed per batch: a cell sees one copy of it, so a drive in
                // part at w loses w sum_c p y.
                for rank in 0..count {
                    let (lo, hi) = shape.tone_slots.window(rank);
                    let i = (rank + count - shift) % count;
                    let mut lost = 0.0;
                    for copy in &copies[i] {
                        let f = shape.fade(i, copy.survives, 1.0, m, settings);
                        if f <= 0.0 {
                            continue;
                        }
                        for &(cell, ink1) in &copy.cells {
                            let cell = cell as usize;
                            let moved = p[cell] * (f * ink1);
                            lost += moved;
                            p[cell] -= moved;
                        }
                    }
                    open.retain(|&d| {
                        let w = fade_in(settings.tone_fade, lo, hi, drives[d]);
                        if w < 1.0 {
                            ink[d] = 1.0 - (sum - w.max(0.0) * lost) / cells_f;
                        }
                        w >= 1.0
                    });
                    sum -= lost;
                }
                open.into_iter().for_each(|d| ink[d] = 1.0 - sum / cells_f);
                return ink;
            }
            for first in (0..count).step_by(batch) {
                batches += 1;
                let (lo, hi) = shape.tone_slots.window(first);
                // The drives not yet done that draw this batch in part (w < 1) or
                // not at all (w = 0: nor any later one).
                let mut partial: Vec<(usize, f64)> = Vec::new();
                open.retain(|&d| {
                    let w = fade_in(settings.tone_fade, lo, hi, drives[d]);
                    if w <= 0.0 {
                        ink[d] = 1.0 - sum / cells_f;
                    } else if w < 1.0 {
                        partial.push((d, w));
                    }
                    w >= 1.0
                });
                // What the drives in part lose to the batch.
                let start = sum;
                let mut lost = vec![0.0f64; partial.len()];
                for rank in first..(first + batch).min(count) {
                    let i = (rank + count - shift) % count;
                    for copy in &copies[i] {
                        let f = shape.fade(i, copy.survives, 1.0, m, settings);
                        if f <= 0.0 {
                            continue;
                        }
                        // The fades of the drives in part: by opacity the alpha
                        // scales with them, by size a stroke in part is another
                        // stroke (its alphas from its offsets).
                        let fs: Vec<f64> = if by_size {
                            partial
                                .iter()
                                .map(|&(d, _)| shape.fade(i, copy.survives, drives[d], m, settings))
                                .collect()
                        } else {
                            partial.iter().map(|&(_, w)| w * f).collect()
                        };
                        let nw = fs.len();
                        for (k, &(cell, ink1)) in copy.cells.iter().enumerate() {
                            let cell = cell as usize;
                            let st = &mut scratch[cell * width..cell * width + 1 + nw];
                            if epoch[cell] != batches {
                                epoch[cell] = batches;
                                st[0] = p[cell];
                                st[1..].fill(1.0);
                            }
                            let (p0, st) = st.split_at_mut(1);
                            let p0 = p0[0];
                            if by_size {
                                for ((r, lost), &f) in st.iter_mut().zip(&mut lost).zip(&fs) {
                                    if f > 0.0 {
                                        let moved =
                                            *r * shape.ink(copy.offsets[k], f, Modulate::Size);
                                        *lost += p0 * moved;
                                        *r -= moved;
                                    }
                                }
                            } else {
                                for ((r, lost), &f) in st.iter_mut().zip(&mut lost).zip(&fs) {
                                    let moved = *r * (f * ink1);
                                    *lost += p0 * moved;
                                    *r -= moved;
                                }
                            }
                            let alpha = if by_size && f < 1.0 {
                                shape.ink(copy.offsets[k], f, Modulate::Size)
                            } else {
                                f * ink1
                            };
                            let moved = p[cell] * alpha;
                            p[cell] -= moved;
                            sum -= moved;
                        }
                    }
                }
                for (&(d, _), lost) in partial.iter().zip(lost) {
                    ink[d] = 1.0 - (start - lost) / cells_f;
                }
            }
            for d in open {
                ink[d] = 1.0 - sum / cells_f;
            }
            ink
        })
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
            let grid = layer_mean_ink(
                layer,
                &stroke,
                style.density,
                &settings,
                &[0.5, 1.0],
                0.0,
                m,
            );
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

    /// The mean inks of every rank shift at once ([`shifted_mean_inks`]) equal
    /// brute force over the drives at that level ([`layer_mean_ink`]), sequential
    /// and interleaved, by opacity and by size. Negative control: the shifts'
    /// inks differ (what the tables per shift are for).
    #[test]
    fn shifted_mean_inks_equal_brute_force() {
        let style = Style::cross_hatch(16, 1, 5).unwrap();
        let stroke = StrokeTexture::pencil();
        let layer = &style.layers[0];
        let drives = [0.0, 0.1, 0.3, 0.45, 0.5, 0.8, 1.0];
        for (fade, modulate) in [
            (Fade::Sequential, Modulate::Opacity),
            (Fade::Interleaved, Modulate::Opacity),
            (Fade::Sequential, Modulate::Size),
        ] {
            let settings = HatchSettings {
                tone_fade: fade,
                lod_fade: fade,
                modulate,
                ..HatchSettings::default()
            };
            let m = 0.4;
            let res = grid_resolution(modulate);
            let all = shifted_mean_inks(layer, &stroke, style.density, &settings, &drives, m, res);
            assert_eq!(all.len(), 16);
            let mut spread = 0.0f64;
            for shift in [0usize, 1, 7, 15] {
                let brute = layer_mean_ink(
                    layer,
                    &stroke,
                    style.density,
                    &settings,
                    &drives,
                    shift as f64 - 32.0,
                    m,
                );
                assert_eq!(res, grid_resolution(modulate));
                for (d, (&x, &y)) in all[shift].iter().zip(&brute).enumerate() {
                    assert!(
                        (x - y).abs() < 1e-9,
                        "{fade:?} {modulate:?} shift {shift} drive {d}: {x} vs {y}"
                    );
                    spread = spread.max((x - all[0][d]).abs());
                }
            }
            eprintln!("{fade:?} {modulate:?}: spread {spread}");
            assert!(spread > 2e-4, "{fade:?} {modulate:?}: spread {spread}");
        }
    }

    /// At a whole level far from 0 (20 sequential, -14 interleaved: where one
    /// table for every level missed most) the pencil preset's mean ink (the
    /// layers' inks measured on the seed-space period with `layer_mean_ink`,
    /// composited as the warp assumes) is the target tone within 0.015 for tones
    /// 0 to 0.95 at level fractions 0.33 and 0.67, with the drive tables of the
    /// level's rank shift; with level 0's tables there (one table for every
    /// level, as before) it misses by more than 0.02 (negative control).
    #[test]
    fn each_level_has_its_own_drive_table() {
        let (style, look) = crate::method::style::Preset::Pencil.style(64, 1).unwrap();
        let strokes = vec![StrokeTexture::pencil(); style.layers.len()];
        let tones: Vec<f64> = (0..=19).map(|i| f64::from(i) * 0.05).collect();
        for (fade, level) in [(Fade::Sequential, 20.0), (Fade::Interleaved, -14.0)] {
            let mut settings = HatchSettings::default();
            settings.apply_look(&look);
            settings.tone_fade = fade;
            settings.lod_fade = fade;
            let cal = Calibration::compute(&style, &strokes, &settings);
            let mut level_0_worst = 0.0f64;
            for m in [0.33, 0.67] {
                // Largest |ink - tone| with the tables of level `n`.
                let worst = |n: f64| {
                    let mut light = vec![1.0f64; tones.len()];
                    for (l, layer) in style.layers.iter().enumerate() {
                        let drives: Vec<f64> = tones
                            .iter()
                            .map(|&t| {
                                let a = tone_fraction(cal.warp(t), layer.tone_range);
                                if a > 0.0 {
                                    cal.drive(l, n, a, m)
                                } else {
                                    0.0
                                }
                            })
                            .collect();
                        let ink = layer_mean_ink(
                            layer,
                            &strokes[l],
                            style.density,
                            &settings,
                            &drives,
                            level,
                            m,
                        );
                        for (c, ink) in light.iter_mut().zip(ink) {
                            *c *= 1.0 - ink;
                        }
                    }
                    light
                        .iter()
                        .zip(&tones)
                        .map(|(c, t)| (1.0 - c - t).abs())
                        .fold(0.0, f64::max)
                };
                let own = worst(level);
                let level_0 = worst(0.0);
                eprintln!(
                    "{fade:?} level {level} m {m}: own tables {own:.4}, level 0's {level_0:.4}"
                );
                assert!(own < 0.015, "{fade:?} level {level} m {m}: {own}");
                level_0_worst = level_0_worst.max(level_0);
            }
            assert!(
                level_0_worst > 0.02,
                "{fade:?} level {level}: level 0's tables {level_0_worst}"
            );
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
                    .map(|k| cal.drive(0, 0.0, a, f64::from(k) / 16.0))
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

    /// A layer has a drive table per rank shift where its tone fade has an order
    /// and it has at most `SHIFTED_SEEDS_MAX` seeds, else one (the table's entry
    /// per layer after the warp).
    #[test]
    fn tables_per_shift_where_the_fade_has_an_order() {
        let classes = |seeds: u64, fade: Fade| {
            let style = Style::cross_hatch(seeds, 1, 1).unwrap();
            let settings = HatchSettings {
                tone_fade: fade,
                lod_fade: fade,
                ..HatchSettings::default()
            };
            let cal = Calibration::compute(&style, &[StrokeTexture::pencil()], &settings);
            cal.table()[1 + TONES + 1]
        };
        assert_eq!(classes(16, Fade::Sequential), 16.0);
        assert_eq!(classes(16, Fade::Interleaved), 16.0);
        assert_eq!(classes(16, Fade::Simultaneous), 1.0);
        assert_eq!(classes(256, Fade::Sequential), 1.0);
        assert_eq!(Calibration::raw(2).table()[1 + TONES + 3], 1.0);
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
            assert!((raw.drive(1, 7.0, t, 0.4) - t).abs() < 1e-6);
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
            // next level's 0, at every rank shift (16 seeds: level 15 is shift 15,
            // level 16 shift 0 again).
            for n in [-1.0, 0.0, 3.0, 15.0] {
                for i in 0..=20 {
                    let a = f64::from(i) / 20.0;
                    assert_eq!(
                        cal.drive(l, n + 1.0, a, 0.0),
                        cal.drive(l, n, a, 1.0),
                        "layer {l} level {n} a {a}"
                    );
                }
            }
            for (n, m) in [(0.0, 0.0), (0.0, 0.3), (5.0, 0.99), (-3.0, 0.5)] {
                let mut last = -1.0;
                for i in 0..=50 {
                    let d = cal.drive(l, n, f64::from(i) / 50.0, m);
                    assert!(d >= last - 1e-9 && (0.0..=1.0).contains(&d));
                    last = d;
                }
            }
        }
    }
}
