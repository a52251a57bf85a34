//! The temporal-coherence criteria, measured from images and the exact (f64)
//! correspondence of their pixels to the surface (`rptam bench --coherence`):
//!
//! - **motion coherence**: the residual between frame `t + 1` and frame `t` warped
//!   to it through the surface points (each pixel's f64 surface point projected by
//!   frame `t`'s camera), over pixels visible in both, divided by the residual of
//!   unrelated patterns (frame `t` sampled a fixed, large screen offset away from
//!   the warped position, over the same pixels); 0: the strokes move with the
//!   surface; about 1: they do not follow it at all. On a moving or deforming
//!   surface ([`warp_deforming`]) each pixel's material point is placed where it
//!   was at frame `t` (for a posed mesh: the same triangle and barycentric weights
//!   on frame `t`'s pose, from [`crate::reference::ReferenceMesh::surface_hits`]);
//! - **temporal continuity**: the warped residual per step over an animation, its
//!   largest over its median (1 when every step changes as much, large for a pop),
//!   and how it scales with the step (the residual over two steps against one:
//!   2 when the change is proportional to the step, 1 when a step's change does
//!   not shrink with the step, as a pop or flicker);
//! - **flatness**: the stroke length and width in pixels, from the autocorrelation
//!   of the image's optical density (-ln of the brightness, which adds up where
//!   strokes overlap) along and across the stroke direction (the direction along
//!   which it stays highest), twice the lag where it falls to one half (exact for
//!   randomly placed rectangles of partial ink at any density, whose
//!   autocorrelation falls linearly);
//! - **tone error** per bin of the target tone: |mean ink - mean target|.

use crate::scene::camera::Camera;
use glam::{DVec3, DVec4};

/// Ink per pixel of a render on white paper (1 - the red channel), row major: what
/// [`Shot::ink`] holds.
pub fn ink(image: &image::RgbaImage) -> Vec<f64> {
    image
        .pixels()
        .map(|p| 1.0 - f64::from(p.0[0]) / 255.0)
        .collect()
}

/// One rendered frame with what its pixels show.
#[derive(Clone, Debug)]
pub struct Shot {
    /// Ink per pixel (1 - grey), row major.
    pub ink: Vec<f64>,
    /// The camera that drew it; it sees a world point `p` at `p - offset`.
    pub camera: Camera,
    /// World position of the camera's origin (the plane's moving target).
    pub offset: DVec3,
    /// Per pixel, the surface point its centre shows (world) and its target tone.
    pub points: Vec<Option<(DVec3, f64)>>,
}

impl Shot {
    fn size(&self) -> (u32, u32) {
        (self.camera.width, self.camera.height)
    }

    /// Where the camera projects world point `p`: pixel coordinates (centres at
    /// integers) and view depth.
    pub fn project(&self, p: DVec3) -> Option<(f64, f64, f64)> {
        let clip: DVec4 = self.camera.view_proj() * (p - self.offset).extend(1.0);
        if clip.w <= 0.0 {
            return None;
        }
        let (w, h) = self.size();
        let x = (clip.x / clip.w + 1.0) * 0.5 * f64::from(w) - 0.5;
        let y = (clip.y / clip.w + 1.0) * 0.5 * f64::from(h) - 0.5;
        Some((x, y, clip.w))
    }

    fn depth(&self, p: DVec3) -> f64 {
        -(self.camera.view * (p - self.offset).extend(1.0)).z
    }

    /// The ink at pixel position (x, y), bilinear, if all four pixels around it
    /// show the surface, and (with `near`) their depth interpolated there is
    /// within 1% of the depth of `near` (the same surface: `near` is visible).
    pub fn sample(&self, x: f64, y: f64, near: Option<DVec3>) -> Option<f64> {
        let (w, h) = self.size();
        let (x0, y0) = (x.floor(), y.floor());
        if x0 < 0.0 || y0 < 0.0 || x0 + 1.0 >= f64::from(w) || y0 + 1.0 >= f64::from(h) {
            return None;
        }
        let (fx, fy) = (x - x0, y - y0);
        let at = |dx: usize, dy: usize| -> Option<(f64, f64)> {
            let i = (y0 as usize + dy) * w as usize + x0 as usize + dx;
            let (p, _) = self.points[i]?;
            Some((self.ink[i], self.depth(p)))
        };
        let (a, b, c, d) = (at(0, 0)?, at(1, 0)?, at(0, 1)?, at(1, 1)?);
        let mix = |f: fn(&(f64, f64)) -> f64| {
            (f(&a) * (1.0 - fx) + f(&b) * fx) * (1.0 - fy) + (f(&c) * (1.0 - fx) + f(&d) * fx) * fy
        };
        if let Some(p) = near {
            let depth = self.depth(p);
            if (mix(|v| v.1) - depth).abs() > 0.01 * depth.abs() {
                return None;
            }
        }
        Some(mix(|v| v.0))
    }
}

impl Shot {
    /// Whether pixel `i` and its 8 neighbours show one smooth surface (along each
    /// of the four lines through it, the depth's second difference within 1% of
    /// the depth): away from silhouettes, creases of depth and the image border.
    pub fn interior(&self, i: usize) -> bool {
        let (w, h) = self.size();
        let (x, y) = ((i % w as usize) as i64, (i / w as usize) as i64);
        let depth = |dx: i64, dy: i64| -> Option<f64> {
            let (nx, ny) = (x + dx, y + dy);
            if nx < 0 || ny < 0 || nx >= i64::from(w) || ny >= i64::from(h) {
                return None;
            }
            self.points[(ny * i64::from(w) + nx) as usize].map(|(q, _)| self.depth(q))
        };
        let Some(d) = depth(0, 0) else {
            return false;
        };
        [(1, 0), (0, 1), (1, 1), (1, -1)].iter().all(|&(dx, dy)| {
            match (depth(dx, dy), depth(-dx, -dy)) {
                (Some(a), Some(b)) => (a + b - 2.0 * d).abs() <= 0.01 * d.abs(),
                _ => false,
            }
        })
    }

    /// The ink low-passed by a binomial 3x3 filter applied twice (about one pixel
    /// of standard deviation), over the pixels that show the surface only: the
    /// warp's bilinear resampling then loses little of a sharp pattern, for every
    /// method alike.
    pub fn smoothed(&self) -> Shot {
        let (w, h) = self.size();
        let mut ink = self.ink.clone();
        for _ in 0..2 {
            let mut out = ink.clone();
            for y in 0..h as i64 {
                for x in 0..w as i64 {
                    let i = (y * i64::from(w) + x) as usize;
                    if self.points[i].is_none() {
                        continue;
                    }
                    let (mut sum, mut weight) = (0.0, 0.0);
                    for dy in -1..=1i64 {
                        for dx in -1..=1i64 {
                            let (nx, ny) = (x + dx, y + dy);
                            if nx < 0 || ny < 0 || nx >= i64::from(w) || ny >= i64::from(h) {
                                continue;
                            }
                            let j = (ny * i64::from(w) + nx) as usize;
                            if self.points[j].is_none() {
                                continue;
                            }
                            let k = f64::from((2 - dx.abs() as i32) * (2 - dy.abs() as i32));
                            sum += k * ink[j];
                            weight += k;
                        }
                    }
                    out[i] = sum / weight;
                }
            }
            ink = out;
        }
        Shot {
            ink,
            ..self.clone()
        }
    }

    /// `self`'s correspondence inked with `first`'s drawing glued to the surface:
    /// each pixel shows what `first` showed at its surface point (pixels `first`
    /// did not see are left out). The control that moves with the surface by
    /// construction, with the method's own sharpness.
    pub fn glued_from(&self, first: &Shot) -> Shot {
        let mut points = self.points.clone();
        let mut ink = self.ink.clone();
        for (i, point) in points.iter_mut().enumerate() {
            let Some((p, _)) = *point else { continue };
            let value = first
                .project(p)
                .and_then(|(x, y, _)| first.sample(x, y, Some(p)));
            match value {
                Some(v) => ink[i] = v,
                None => *point = None,
            }
        }
        Shot {
            ink,
            points,
            ..self.clone()
        }
    }
}

/// The screen offset (pixels) at which frame `t` is sampled for the unrelated
/// residual: past a stroke's length and width in both directions, at most a
/// quarter of the image (smaller images: a smoke test, not a measurement).
pub const UNRELATED_SHIFT: (f64, f64) = (41.0, 29.0);

fn unrelated_shift((w, h): (u32, u32)) -> (f64, f64) {
    (
        UNRELATED_SHIFT.0.min(0.25 * f64::from(w)).round(),
        UNRELATED_SHIFT.1.min(0.25 * f64::from(h)).round(),
    )
}

/// The warped residual from `from` to `to`, and the unrelated one over the same
/// pixels.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct Warp {
    /// Mean |ink of `to` - ink of `from` at the same surface point|.
    pub residual: f64,
    /// Mean |ink of `to` - ink of `from` at the warped point + [`UNRELATED_SHIFT`]
    /// (at most a quarter of the image)|.
    pub unrelated: f64,
    /// Pixels counted (visible in both, the shifted sample on the surface too).
    pub pixels: usize,
}

impl Warp {
    /// Residual over unrelated: 0 = the pattern moves with the surface.
    pub fn coherence(&self) -> f64 {
        self.residual / self.unrelated.max(1e-12)
    }
}

/// Warps `from` to `to` through the surface points (see the module docs): a
/// still surface, each pixel of `to` showing the world point it shows in `from`'s
/// time too.
pub fn warp(from: &Shot, to: &Shot) -> Option<Warp> {
    warp_through(from, to, to.points.iter().map(|p| p.map(|(p, _)| p)))
}

/// [`warp`] for a moving or deforming surface: `earlier[i]` is where the material
/// point that pixel `i` of `to` shows was (world) at `from`'s time, `None` where
/// it is not known (the pixel is then left out like one that shows no surface).
/// For a posed mesh: the same triangle and barycentrics on `from`'s pose.
pub fn warp_deforming(from: &Shot, to: &Shot, earlier: &[Option<DVec3>]) -> Option<Warp> {
    assert_eq!(
        earlier.len(),
        to.points.len(),
        "one earlier point per pixel"
    );
    warp_through(
        from,
        to,
        to.points.iter().zip(earlier).map(|(p, e)| p.and(*e)),
    )
}

fn warp_through(
    from: &Shot,
    to: &Shot,
    points: impl Iterator<Item = Option<DVec3>>,
) -> Option<Warp> {
    let shift = unrelated_shift(from.size());
    let (mut residual, mut unrelated, mut pixels) = (0.0, 0.0, 0usize);
    for (i, point) in points.enumerate() {
        let Some(p) = point else { continue };
        let Some((x, y, _)) = from.project(p) else {
            continue;
        };
        let Some(same) = from.sample(x, y, Some(p)) else {
            continue;
        };
        let Some(other) = from.sample(x + shift.0, y + shift.1, None) else {
            continue;
        };
        residual += (to.ink[i] - same).abs();
        unrelated += (to.ink[i] - other).abs();
        pixels += 1;
    }
    (pixels > 0).then(|| Warp {
        residual: residual / pixels as f64,
        unrelated: unrelated / pixels as f64,
        pixels,
    })
}

/// Temporal continuity of an animation: from its frames' warped residuals.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct Continuity {
    /// Median of the residual per step (ink, 0..1).
    pub median_change: f64,
    /// Largest step's residual over the median (1 is ideal).
    pub max_over_median: f64,
    /// Median residual over two steps over the median over one (2: change
    /// proportional to the step; 1: it does not shrink with the step).
    pub scaling: f64,
    /// Median motion coherence (residual over unrelated) per step.
    pub motion_coherence: f64,
    /// The same for the first frame's drawing glued to the surface
    /// ([`Shot::glued_from`]): what resampling alone costs this method's images.
    pub glued_coherence: f64,
}

fn median(mut v: Vec<f64>) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

/// Continuity and motion coherence of `shots` (consecutive frames, at least 3),
/// measured on their [`Shot::smoothed`] ink.
pub fn continuity(shots: &[Shot]) -> Option<Continuity> {
    let shots: Vec<Shot> = shots.iter().map(Shot::smoothed).collect();
    let glued: Vec<Shot> = shots.iter().map(|s| s.glued_from(&shots[0])).collect();
    let glued_coherence = median(
        glued
            .windows(2)
            .filter_map(|w| warp(&w[0], &w[1]))
            .map(|w| w.coherence())
            .collect(),
    );
    let one: Vec<Warp> = shots
        .windows(2)
        .filter_map(|w| warp(&w[0], &w[1]))
        .collect();
    let two: Vec<Warp> = shots
        .windows(3)
        .filter_map(|w| warp(&w[0], &w[2]))
        .collect();
    if one.is_empty() || two.is_empty() {
        return None;
    }
    let changes: Vec<f64> = one.iter().map(|w| w.residual).collect();
    let median_change = median(changes.clone());
    let max = changes.iter().cloned().fold(0.0, f64::max);
    Some(Continuity {
        median_change,
        max_over_median: max / median_change.max(1e-12),
        scaling: median(two.iter().map(|w| w.residual).collect()) / median_change.max(1e-12),
        motion_coherence: median(one.iter().map(Warp::coherence).collect()),
        glued_coherence,
    })
}

/// A stroke pattern's size on screen (see the module docs).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct Extent {
    /// Along the strokes, pixels.
    pub length: f64,
    /// Across them, pixels.
    pub width: f64,
    /// The stroke direction on screen, degrees (x right, y down).
    pub angle_deg: f64,
}

/// The darkest brightness [`stroke_extent`] distinguishes (half a step of 8 bits).
const MIN_BRIGHTNESS: f64 = 0.5 / 255.0;

/// The lag (pixels) at which the stroke direction is searched: past a stroke's
/// width, short of its length.
const PROBE_LAG: f64 = 6.0;

/// The stroke extent of the ink in the rectangle `(x0, y0, x1, y1)` of a
/// `width`-pixel-wide image.
pub fn stroke_extent(ink: &[f64], width: u32, rect: (u32, u32, u32, u32)) -> Option<Extent> {
    let (x0, y0, x1, y1) = rect;
    let w = width as usize;
    // Optical density: ink composites by multiplying the paper's brightness
    // (c *= 1 - alpha), so -ln(1 - ink) adds up over overlapping strokes, and the
    // autocorrelation of a sum of randomly placed strokes is their covariogram at
    // any density. On the ink itself overlaps saturate, and the same strokes read
    // shorter the denser they lie (30 px strokes read 34 px at 5% cover, 23 px at
    // 100%).
    let density: Vec<f64> = ink
        .iter()
        .map(|&i| -(1.0 - i).clamp(MIN_BRIGHTNESS, 1.0).ln())
        .collect();
    let at = |x: usize, y: usize| density[y * w + x];
    let mean = {
        let mut s = 0.0;
        for y in y0..y1 {
            for x in x0..x1 {
                s += at(x as usize, y as usize);
            }
        }
        s / f64::from((x1 - x0) * (y1 - y0))
    };
    let dev = |x: f64, y: f64| -> Option<f64> {
        let (fx, fy) = (x.floor(), y.floor());
        if fx < f64::from(x0)
            || fy < f64::from(y0)
            || fx + 1.0 >= f64::from(x1)
            || fy + 1.0 >= f64::from(y1)
        {
            return None;
        }
        let (ax, ay) = (x - fx, y - fy);
        let (ix, iy) = (fx as usize, fy as usize);
        let top = at(ix, iy) * (1.0 - ax) + at(ix + 1, iy) * ax;
        let bottom = at(ix, iy + 1) * (1.0 - ax) + at(ix + 1, iy + 1) * ax;
        Some(top * (1.0 - ay) + bottom * ay - mean)
    };
    // The autocorrelation at lag r along the direction (cos, sin).
    let correlation = |r: f64, (s, c): (f64, f64)| -> Option<f64> {
        // Pearson's correlation: the interpolated samples' smaller variance
        // cancels.
        let (mut num, mut va, mut vb, mut n) = (0.0, 0.0, 0.0, 0usize);
        for y in (y0..y1).step_by(2) {
            for x in (x0..x1).step_by(2) {
                let (px, py) = (f64::from(x), f64::from(y));
                let (Some(a), Some(b)) = (dev(px, py), dev(px + r * c, py + r * s)) else {
                    continue;
                };
                num += a * b;
                va += a * a;
                vb += b * b;
                n += 1;
            }
        }
        (n > 16 && va > 0.0 && vb > 0.0).then(|| num / (va * vb).sqrt())
    };
    // The stroke direction: where the pattern stays correlated longest, at a lag
    // past a stroke's width (searched in 3 degree steps, refined to 1/4 degree).
    let score = |deg: f64| correlation(PROBE_LAG, deg.to_radians().sin_cos()).unwrap_or(f64::MIN);
    let coarse = (0..60)
        .map(|i| f64::from(i) * 3.0)
        .max_by(|a, b| score(*a).total_cmp(&score(*b)))?;
    let along_deg = (-12..=12)
        .map(|i| coarse + f64::from(i) * 0.25)
        .max_by(|a, b| score(*a).total_cmp(&score(*b)))?;
    let along = along_deg.to_radians();
    let gradient = along + std::f64::consts::FRAC_PI_2;
    let half_lag = |angle: f64| -> Option<f64> {
        let dir = angle.sin_cos();
        let max_lag = 0.5 * f64::from((x1 - x0).min(y1 - y0));
        let mut previous = (0.0, 1.0);
        let mut r = 0.25;
        while r <= max_lag {
            let c = correlation(r, dir)?;
            if c < 0.5 {
                let (r0, c0) = previous;
                return Some(r0 + (c0 - 0.5) / (c0 - c) * (r - r0));
            }
            previous = (r, c);
            r += if r < 8.0 { 0.25 } else { 1.0 };
        }
        None
    };
    Some(Extent {
        length: 2.0 * half_lag(along)?,
        width: 2.0 * half_lag(gradient)?,
        angle_deg: along_deg.rem_euclid(180.0),
    })
}

/// The size of the strokes that lie alone, measured one by one
/// ([`isolated_strokes`]).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct StrokeSize {
    /// Along the stroke (the long principal axis), pixels: `sqrt(12)` standard
    /// deviations of its ink, the length of a uniform rectangle.
    pub length: f64,
    /// Across it (the short principal axis), pixels.
    pub width: f64,
    /// The long axis on screen, degrees (x right, y down).
    pub angle_deg: f64,
    /// Strokes measured (alone, of the most common size).
    pub strokes: usize,
}

/// Ink below this is paper for [`isolated_strokes`] (1.5 steps of 8 bits).
const STROKE_INK_FLOOR: f64 = 1.5 / 255.0;

/// The fewest pixels of a piece of ink [`isolated_strokes`] counts (smaller ones
/// are specks: grain, or the faint end of a stroke cut off by the floor).
const MIN_PIECE_PIXELS: usize = 8;

/// Pieces of ink darker than this fraction of the darkest piece's darkest pixel
/// count for [`isolated_strokes`].
const FAINT_PIECE: f64 = 0.25;

/// The least length over width of a piece of ink [`isolated_strokes`] counts.
const MIN_ASPECT: f64 = 2.0;

/// Strokes [`isolated_strokes`] needs to report a size.
pub const MIN_ISOLATED_STROKES: usize = 5;

/// The stroke size in the rectangle `(x0, y0, x1, y1)` of a `width`-pixel-wide
/// image, from the strokes themselves rather than from the texture's
/// autocorrelation: the 8-connected pieces of ink (above 1.5/255) that do not
/// touch the rectangle's border, of at least 8 pixels, their darkest pixel at
/// least a quarter of the darkest piece's (faint strokes break into specks), at
/// least twice as long as wide (by the axes below); of those, the ones whose
/// area is within 15% of a stroke's area (the smallest area that at least half
/// as many pieces share within 15% as the most shared area: a stroke that lies
/// alone; strokes that overlap make larger pieces); for each, the principal
/// axes of its ink (ink-weighted second moments of the pixels, each pixel a unit
/// square), `sqrt(12)` standard deviations along and across; the medians. A
/// lone stroke's ink is its opacity times its texture, so the moments do not
/// depend on the opacity. The autocorrelation ([`stroke_extent`]) also counts a
/// stroke's neighbours, which the nested seed pattern places at a spacing that
/// changes with the level fraction while the strokes keep their size: this
/// estimator does not.
pub fn isolated_strokes(ink: &[f64], width: u32, rect: (u32, u32, u32, u32)) -> Option<StrokeSize> {
    let (x0, y0, x1, y1) = rect;
    let w = width as usize;
    let inside = |x: i64, y: i64| {
        x >= i64::from(x0) && y >= i64::from(y0) && x < i64::from(x1) && y < i64::from(y1)
    };
    let mut seen = vec![false; ink.len()];
    // Per piece: pixels, and the ink-weighted moments.
    let mut pieces: Vec<(usize, f64, [f64; 6])> = Vec::new();
    let mut stack = Vec::new();
    for y in y0..y1 {
        for x in x0..x1 {
            let start = y as usize * w + x as usize;
            if seen[start] || ink[start] <= STROKE_INK_FLOOR {
                continue;
            }
            seen[start] = true;
            stack.push((i64::from(x), i64::from(y)));
            let (mut count, mut border, mut peak) = (0usize, false, 0.0f64);
            // Sums of w, w x, w y, w x^2, w x y, w y^2 (about the first pixel).
            let mut m = [0.0f64; 6];
            while let Some((px, py)) = stack.pop() {
                let v = ink[py as usize * w + px as usize];
                let (dx, dy) = ((px - i64::from(x)) as f64, (py - i64::from(y)) as f64);
                count += 1;
                peak = peak.max(v);
                for (s, t) in m.iter_mut().zip([1.0, dx, dy, dx * dx, dx * dy, dy * dy]) {
                    *s += v * t;
                }
                for ny in py - 1..=py + 1 {
                    for nx in px - 1..=px + 1 {
                        if !inside(nx, ny) {
                            border = true;
                            continue;
                        }
                        let j = ny as usize * w + nx as usize;
                        if !seen[j] && ink[j] > STROKE_INK_FLOOR {
                            seen[j] = true;
                            stack.push((nx, ny));
                        }
                    }
                }
            }
            if !border && count >= MIN_PIECE_PIXELS {
                pieces.push((count, peak, m));
            }
        }
    }
    // Each piece's principal axes: (pixels, darkest, length, width, angle).
    let mut pieces: Vec<(usize, f64, f64, f64, f64)> = pieces
        .iter()
        .filter(|p| p.2[0] > 0.0)
        .map(|&(count, peak, m)| {
            let (mx, my) = (m[1] / m[0], m[2] / m[0]);
            // A pixel is a unit square: 1/12 of variance in every direction.
            let sxx = m[3] / m[0] - mx * mx + 1.0 / 12.0;
            let sxy = m[4] / m[0] - mx * my;
            let syy = m[5] / m[0] - my * my + 1.0 / 12.0;
            let mean = 0.5 * (sxx + syy);
            let d = (0.25 * (sxx - syy).powi(2) + sxy * sxy).sqrt();
            let angle = (0.5 * (2.0 * sxy).atan2(sxx - syy))
                .to_degrees()
                .rem_euclid(180.0);
            let length = (12.0 * (mean + d)).sqrt();
            (
                count,
                peak,
                length,
                (12.0 * (mean - d).max(0.0)).sqrt(),
                angle,
            )
        })
        .collect();
    // Faint strokes (fading, at a small opacity) break into specks at 8 bits:
    // pieces whose darkest pixel is under a quarter of the darkest piece's are
    // left out, and so are pieces less than twice as long as wide (a stroke is
    // longer than wide; blotches of blurred or crossing strokes are not).
    let darkest = pieces.iter().map(|p| p.1).fold(0.0, f64::max);
    pieces.retain(|p| p.1 >= FAINT_PIECE * darkest && p.2 >= MIN_ASPECT * p.3);
    // A stroke's area: the smallest area that at least half as many pieces share
    // (within 15%) as the most shared one. Strokes that overlap or touch make
    // larger pieces, which a regular pattern can make common too; the faint ends
    // of strokes cut off by the floor make smaller ones, of scattered areas.
    let mut areas: Vec<usize> = pieces.iter().map(|p| p.0).collect();
    areas.sort_unstable();
    let covered = |a: usize| {
        let (lo, hi) = (a as f64 / 1.15, a as f64 * 1.15);
        let from = areas.partition_point(|&b| (b as f64) < lo);
        let to = areas.partition_point(|&b| (b as f64) <= hi);
        to - from
    };
    let most = areas.iter().map(|&a| covered(a)).max()?;
    let mode = *areas.iter().find(|&&a| 2 * covered(a) >= most)?;
    let (lo, hi) = (mode as f64 / 1.15, mode as f64 * 1.15);
    let chosen: Vec<_> = pieces
        .iter()
        .filter(|p| (p.0 as f64) >= lo && (p.0 as f64) <= hi)
        .collect();
    let lengths: Vec<f64> = chosen.iter().map(|p| p.2).collect();
    let widths: Vec<f64> = chosen.iter().map(|p| p.3).collect();
    let angles: Vec<f64> = chosen.iter().map(|p| p.4).collect();
    if lengths.len() < MIN_ISOLATED_STROKES {
        return None;
    }
    // The angles' median about their circular mean (mod 180).
    let (s, c) = angles.iter().fold((0.0, 0.0), |(s, c), a: &f64| {
        let r = (2.0 * a).to_radians();
        (s + r.sin(), c + r.cos())
    });
    let centre = 0.5 * f64::atan2(s, c).to_degrees();
    let offsets = angles
        .iter()
        .map(|a| (a - centre + 90.0).rem_euclid(180.0) - 90.0)
        .collect();
    Some(StrokeSize {
        length: median(lengths.clone()),
        width: median(widths),
        angle_deg: (centre + median(offsets)).rem_euclid(180.0),
        strokes: lengths.len(),
    })
}

/// Largest over smallest of positive values (1 = all the same).
pub fn spread(values: &[f64]) -> f64 {
    let max = values.iter().cloned().fold(f64::MIN, f64::max);
    let min = values.iter().cloned().fold(f64::MAX, f64::min);
    max / min
}

/// Tone error in one bin of the target tone.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct ToneBin {
    /// The bin's range of target tones: [from, from + 0.1).
    pub from: f64,
    /// Pixels in the bin.
    pub pixels: usize,
    /// Their mean target tone.
    pub target: f64,
    /// Their mean ink.
    pub ink: f64,
}

/// Pixels a tone bin needs to be reported.
pub const MIN_BIN_PIXELS: usize = 200;

/// Per 0.1-wide bin of the target tone, the mean ink and target over the pixels
/// of `shots` that show the surface away from silhouettes ([`Shot::interior`]),
/// bins with at least [`MIN_BIN_PIXELS`].
pub fn tone_bins(shots: &[Shot]) -> Vec<ToneBin> {
    let mut sums = [(0usize, 0.0f64, 0.0f64); 10];
    for shot in shots {
        for (i, (point, ink)) in shot.points.iter().zip(&shot.ink).enumerate() {
            if !shot.interior(i) {
                continue;
            }
            if let Some((_, tone)) = point {
                let b = ((tone * 10.0).floor().max(0.0) as usize).min(9);
                sums[b].0 += 1;
                sums[b].1 += tone;
                sums[b].2 += ink;
            }
        }
    }
    sums.iter()
        .enumerate()
        .filter(|(_, s)| s.0 >= MIN_BIN_PIXELS)
        .map(|(b, &(n, t, i))| ToneBin {
            from: b as f64 / 10.0,
            pixels: n,
            target: t / n as f64,
            ink: i / n as f64,
        })
        .collect()
}

/// The largest |ink - target| over bins.
pub fn tone_error(bins: &[ToneBin]) -> f64 {
    bins.iter()
        .map(|b| (b.ink - b.target).abs())
        .fold(0.0, f64::max)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::plane::PlaneView;
    use glam::DVec2;

    const W: u32 = 96;
    const H: u32 = 72;

    /// A shot of the plane seen by `view`, inked by `ink(uv, pixel)`.
    fn shot(view: &PlaneView, ink: impl Fn(DVec2, (u32, u32)) -> f64) -> Shot {
        let camera = view.camera(W, H);
        let rays = camera.rays();
        let offset = view.target.extend(0.0);
        let mut points = Vec::new();
        let mut inks = Vec::new();
        for y in 0..H {
            for x in 0..W {
                let hit = view.hit(&rays, f64::from(x), f64::from(y));
                points.push(hit.map(|p| (p + offset, 0.5)));
                inks.push(hit.map_or(0.0, |p| ink(view.uv_at(p.truncate()), (x, y))));
            }
        }
        Shot {
            ink: inks,
            camera,
            offset,
            points,
        }
    }

    fn glued(uv: DVec2, _: (u32, u32)) -> f64 {
        0.5 + 0.25 * (uv.x * 20.0).sin() * (uv.y * 13.0).cos()
            + 0.2 * (uv.x * 9.0 + uv.y * 5.0).sin()
    }

    fn screen(_: DVec2, (x, y): (u32, u32)) -> f64 {
        0.5 + 0.25 * (f64::from(x) * 0.9).sin() * (f64::from(y) * 0.7).cos()
            + 0.2 * (f64::from(x) * 0.37 + f64::from(y) * 0.53).sin()
    }

    fn views(step: f64, frames: usize) -> Vec<PlaneView> {
        (0..frames)
            .map(|i| PlaneView {
                tilt_deg: 30.0,
                roll_deg: step * i as f64,
                target: DVec2::new(0.37 + 0.002 * step * i as f64, 0.21),
                ..PlaneView::default()
            })
            .collect()
    }

    #[test]
    fn a_texture_glued_to_the_surface_has_motion_coherence_zero() {
        let shots: Vec<Shot> = views(1.0, 2).iter().map(|v| shot(v, glued)).collect();
        let w = warp(&shots[0], &shots[1]).unwrap();
        assert!(w.pixels > (W * H / 4) as usize, "{w:?}");
        assert!(w.coherence() < 0.03, "glued: {w:?}");
        // Negative control: the same frames compared without the warp (pixel to
        // pixel) do not match.
        let (mut same_pixel, mut n) = (0.0, 0);
        for i in 0..shots[1].ink.len() {
            if shots[1].points[i].is_some() && shots[0].points[i].is_some() {
                same_pixel += (shots[1].ink[i] - shots[0].ink[i]).abs();
                n += 1;
            }
        }
        assert!(
            same_pixel / f64::from(n) > 5.0 * w.residual,
            "{} vs {w:?}",
            same_pixel / f64::from(n)
        );
    }

    #[test]
    fn a_texture_glued_to_a_moving_surface_has_motion_coherence_zero() {
        // One camera; the material slides by `d` in the plane between the frames,
        // its texture glued to it.
        let view = views(0.0, 1).remove(0);
        let d = DVec3::new(0.013, -0.007, 0.0);
        let first = shot(&view, glued);
        let offset = view.target.extend(0.0);
        let mut second = first.clone();
        for (i, point) in first.points.iter().enumerate() {
            if let Some((p, _)) = point {
                second.ink[i] = glued(view.uv_at((*p - offset - d).truncate()), (0, 0));
            }
        }
        let earlier: Vec<Option<DVec3>> =
            first.points.iter().map(|p| p.map(|(p, _)| p - d)).collect();
        let w = warp_deforming(&first, &second, &earlier).unwrap();
        assert!(w.pixels > (W * H / 4) as usize, "{w:?}");
        assert!(w.coherence() < 0.03, "{w:?}");
        // Negative control: warped as if the surface had stayed.
        let still = warp(&first, &second).unwrap();
        assert!(
            still.coherence() > 5.0 * w.coherence(),
            "{still:?} vs {w:?}"
        );
        // Unknown earlier points leave the pixels out.
        let none = vec![None; earlier.len()];
        assert!(warp_deforming(&first, &second, &none).is_none());
    }

    #[test]
    fn a_screen_space_texture_slides() {
        let shots: Vec<Shot> = views(5.0, 3).iter().map(|v| shot(v, screen)).collect();
        let w = warp(&shots[0], &shots[1]).unwrap();
        assert!(w.coherence() > 0.3, "screen space: {w:?}");
        // Through `continuity` (smoothed): it slides, and its glued control does not.
        let c = continuity(&shots).unwrap();
        assert!(c.motion_coherence > 0.3, "{c:?}");
        assert!(c.glued_coherence < 0.05, "{c:?}");
        // A still camera: the screen-space texture is glued too (0).
        let still: Vec<Shot> = views(0.0, 2).iter().map(|v| shot(v, screen)).collect();
        assert!(warp(&still[0], &still[1]).unwrap().coherence() < 1e-9);
    }

    #[test]
    fn smooth_change_scales_with_the_step_and_a_hard_switch_pops() {
        // A glued pattern fading with time: change per step proportional.
        let fading = |frames: usize, hard: bool| -> Vec<Shot> {
            views(1.0, frames)
                .iter()
                .enumerate()
                .map(|(i, v)| {
                    let a = i as f64 / frames as f64;
                    shot(v, |uv, px| {
                        let base = glued(uv, px);
                        let f = if hard {
                            if i == frames / 2 {
                                1.0
                            } else {
                                0.0
                            }
                        } else {
                            a
                        };
                        base * (1.0 - 0.5 * f)
                    })
                })
                .collect()
        };
        let smooth = continuity(&fading(7, false)).unwrap();
        assert!(smooth.max_over_median < 1.5, "{smooth:?}");
        assert!((smooth.scaling - 2.0).abs() < 0.3, "{smooth:?}");
        let pop = continuity(&fading(7, true)).unwrap();
        assert!(pop.max_over_median > 5.0, "{pop:?}");
    }

    /// Random solid rectangles of a known size at a known angle.
    fn rectangles(len: f64, width: f64, angle_deg: f64, size: u32) -> Vec<f64> {
        strokes(len, width, angle_deg, size, 0.25, 1.0)
    }

    /// Random rectangles of a known size at a known angle covering `cover` of
    /// the image (counting overlaps), each of ink `alpha`, composited as the
    /// renderers do (brightness *= 1 - alpha).
    fn strokes(
        len: f64,
        width: f64,
        angle_deg: f64,
        size: u32,
        cover: f64,
        alpha: f64,
    ) -> Vec<f64> {
        let mut ink = vec![0.0; (size * size) as usize];
        let (s, c) = angle_deg.to_radians().sin_cos();
        let mut state = 12345u64;
        let mut next = || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        let count = (cover * f64::from(size * size) / (len * width)) as usize;
        for _ in 0..count {
            let (cx, cy) = (next() * f64::from(size), next() * f64::from(size));
            let r = len.max(width) as i64;
            for y in (cy as i64 - r).max(0)..(cy as i64 + r).min(i64::from(size)) {
                for x in (cx as i64 - r).max(0)..(cx as i64 + r).min(i64::from(size)) {
                    let (dx, dy) = (x as f64 + 0.5 - cx, y as f64 + 0.5 - cy);
                    let (a, b) = (c * dx + s * dy, -s * dx + c * dy);
                    if a.abs() <= len / 2.0 && b.abs() <= width / 2.0 {
                        let i = &mut ink[(y as u32 * size + x as u32) as usize];
                        *i = 1.0 - (1.0 - *i) * (1.0 - alpha);
                    }
                }
            }
        }
        ink
    }

    #[test]
    fn stroke_extent_recovers_known_rectangles() {
        let size = 200;
        for (len, width, angle) in [(30.0, 4.0, 45.0), (20.0, 6.0, 0.0), (40.0, 3.0, 120.0)] {
            let ink = rectangles(len, width, angle, size);
            let e = stroke_extent(&ink, size, (0, 0, size, size)).unwrap();
            assert!(
                (e.length / len - 1.0).abs() < 0.15,
                "{len}x{width}@{angle}: {e:?}"
            );
            assert!(
                (e.width / width - 1.0).abs() < 0.2,
                "{len}x{width}@{angle}: {e:?}"
            );
            let d = (e.angle_deg - angle).rem_euclid(180.0);
            assert!(d.min(180.0 - d) < 5.0, "{angle}: {e:?}");
        }
        // Negative control: twice the length reads as twice the length.
        let short = stroke_extent(&rectangles(15.0, 4.0, 30.0, size), size, (0, 0, size, size));
        let long = stroke_extent(&rectangles(30.0, 4.0, 30.0, size), size, (0, 0, size, size));
        let ratio = long.unwrap().length / short.unwrap().length;
        assert!((ratio - 2.0).abs() < 0.3, "{ratio}");
    }

    /// Strokes of partial ink read their size at any density (their optical
    /// densities add up); solid strokes saturate where they overlap and read
    /// shorter when dense (the negative control: the estimator can fail).
    #[test]
    fn stroke_extent_does_not_depend_on_the_density() {
        let size = 256;
        let extent = |cover, alpha| {
            let ink = strokes(30.0, 4.0, 45.0, size, cover, alpha);
            stroke_extent(&ink, size, (0, 0, size, size)).unwrap()
        };
        let (sparse, dense) = (extent(0.25, 0.7), extent(2.0, 0.7));
        for e in [sparse, dense] {
            assert!((e.length / 30.0 - 1.0).abs() < 0.05, "{e:?}");
            assert!((e.width / 4.0 - 1.0).abs() < 0.12, "{e:?}");
        }
        assert!((dense.length / sparse.length - 1.0).abs() < 0.03);
        let solid = extent(2.0, 1.0);
        assert!(solid.length < 0.8 * 30.0, "{solid:?}");
    }

    /// Solid rectangles `len` x `width` at `angle_deg` on a lattice: `gap` pixels
    /// between ends along the stroke, `row` pixels between rows across it,
    /// the image then squeezed vertically by `squeeze` about the centre (a
    /// foreshortened plane). Rasterised with 4x4 samples per pixel.
    fn lattice(len: f64, width: f64, gap: f64, row: f64, squeeze: f64, size: u32) -> Vec<f64> {
        let mut ink = vec![0.0; (size * size) as usize];
        let c = f64::from(size) / 2.0;
        for y in 0..size {
            for x in 0..size {
                let mut hits = 0;
                for sy in 0..4 {
                    for sx in 0..4 {
                        let py = f64::from(y) + (f64::from(sy) + 0.5) / 4.0 - c;
                        let px = f64::from(x) + (f64::from(sx) + 0.5) / 4.0 - c;
                        // Undo the squeeze, then the 45-degree frame.
                        let (ux, uy) = (px, py / squeeze);
                        let (a, b) = ((ux + uy) / 2f64.sqrt(), (uy - ux) / 2f64.sqrt());
                        let (pa, pb) = (len + gap, row);
                        let (ra, rb) = (a.rem_euclid(pa), b.rem_euclid(pb));
                        if ra < len && rb < width {
                            hits += 1;
                        }
                    }
                }
                ink[(y * size + x) as usize] = f64::from(hits) / 16.0;
            }
        }
        ink
    }

    /// The strokes measured one by one read their size whatever their
    /// neighbours; the autocorrelation counts the neighbours (strokes nearly end
    /// to end on a lattice do not read as strokes), and the lone strokes' estimator reads
    /// twice the length as twice the length (negative control).
    #[test]
    fn isolated_strokes_read_the_stroke_not_its_neighbours() {
        let size = 256;
        let full = (0, 0, size, size);
        let ink = lattice(30.0, 4.0, 8.0, 9.0, 1.0, size);
        let lone = isolated_strokes(&ink, size, full).unwrap();
        assert!(lone.strokes >= 20, "{lone:?}");
        assert!((lone.length / 30.0 - 1.0).abs() < 0.03, "{lone:?}");
        assert!((lone.width / 4.0 - 1.0).abs() < 0.08, "{lone:?}");
        let d = (lone.angle_deg - 45.0).rem_euclid(180.0);
        assert!(d.min(180.0 - d) < 1.0, "{lone:?}");
        // The lattice's correlation along the rows never falls to 1/2 (or
        // reads far longer than a stroke).
        let texture = stroke_extent(&ink, size, full);
        assert!(
            texture.is_none_or(|t| t.length > 1.15 * 30.0),
            "{texture:?}"
        );
        let long = isolated_strokes(&lattice(60.0, 4.0, 8.0, 9.0, 1.0, size), size, full).unwrap();
        assert!((long.length / lone.length - 2.0).abs() < 0.1, "{long:?}");
        // No ink, no strokes.
        assert!(isolated_strokes(&vec![0.0; (size * size) as usize], size, full).is_none());
    }

    /// A foreshortened stroke's width across it is its width along the image of
    /// the detail direction times the sine of the angle between its sides'
    /// images (docs/coherence.md, "Flatness"): the estimator reads the
    /// perpendicular width, the one a viewer sees.
    #[test]
    fn isolated_strokes_read_a_foreshortened_stroke_thinner_by_the_sine() {
        let size = 256;
        let full = (0, 0, size, size);
        let k = 0.5;
        // The sides' directions, (1, 1) and (-1, 1), squeezed by k.
        let (s, h) = (DVec2::new(1.0, k), DVec2::new(-1.0, k));
        let sine = s.perp_dot(h).abs() / (s.length() * h.length());
        // Wide strokes: a pixel's blur is small against their width.
        let ink = lattice(60.0, 12.0, 12.0, 24.0, k, size);
        let e = isolated_strokes(&ink, size, full).unwrap();
        let along_h = 12.0 * h.length() / 2f64.sqrt();
        assert!(
            (e.width / (along_h * sine) - 1.0).abs() < 0.1,
            "{e:?} vs {}",
            along_h * sine
        );
        assert!(
            (e.length / (60.0 * s.length() / 2f64.sqrt()) - 1.0).abs() < 0.05,
            "{e:?}"
        );
        // Negative control: the width along the image of h is 25% more, outside
        // the tolerance above.
        assert!(along_h > 1.2 * along_h * sine, "{sine}");
    }

    #[test]
    fn tone_bins_average_by_target() {
        let view = PlaneView::default();
        let mut s = shot(&view, |_, _| 0.3);
        for (i, p) in s.points.iter_mut().enumerate() {
            if let Some((_, t)) = p {
                *t = if i % 2 == 0 { 0.25 } else { 0.75 };
            }
        }
        let bins = tone_bins(std::slice::from_ref(&s));
        assert_eq!(bins.len(), 2);
        assert!((tone_error(&bins) - 0.45).abs() < 1e-9, "{bins:?}");
        assert!((spread(&[2.0, 4.0, 3.0]) - 2.0).abs() < 1e-12);
    }
}
