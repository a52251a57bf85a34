//! A picture of a seed set in the manner of the paper's figure 2, drawn with plain
//! pixel code.

use image::{Rgb, RgbImage};

use super::SeedSet;

/// Dot colours by survivor bits `(u_{i-1}, v_{i-1})`: index `2 * u + v`.
const SURVIVOR_COLORS: [[u8; 3]; 4] = [
    [214, 39, 40],  // (0, 0) red
    [44, 160, 44],  // (0, 1) green
    [31, 119, 180], // (1, 0) blue
    [255, 127, 14], // (1, 1) orange
];

struct Canvas {
    img: RgbImage,
}

impl Canvas {
    fn blend(&mut self, x: i64, y: i64, c: [u8; 3], alpha: f64) {
        if x < 0 || y < 0 || x >= i64::from(self.img.width()) || y >= i64::from(self.img.height()) {
            return;
        }
        let a = alpha.clamp(0.0, 1.0);
        let p = self.img.get_pixel_mut(x as u32, y as u32);
        for (ch, &target) in p.0.iter_mut().zip(c.iter()) {
            let v = f64::from(*ch) * (1.0 - a) + f64::from(target) * a;
            *ch = v.round().clamp(0.0, 255.0) as u8;
        }
    }

    /// Fills the pixel rectangle `[x0, x1) x [y0, y1)` (real coordinates, pixel
    /// coverage approximated by pixel centres).
    fn rect(&mut self, x0: f64, y0: f64, x1: f64, y1: f64, c: [u8; 3], alpha: f64) {
        let (xa, xb) = (x0.round() as i64, x1.round() as i64);
        let (ya, yb) = (y0.round() as i64, y1.round() as i64);
        for y in ya..yb.max(ya + 1) {
            for x in xa..xb.max(xa + 1) {
                self.blend(x, y, c, alpha);
            }
        }
    }

    /// An anti-aliased annulus of radii `[r0, r1]` around `(cx, cy)` (`r0 = 0`: disc).
    fn annulus(&mut self, cx: f64, cy: f64, r0: f64, r1: f64, c: [u8; 3], alpha: f64) {
        let xa = (cx - r1 - 1.0).floor() as i64;
        let xb = (cx + r1 + 1.0).ceil() as i64;
        let ya = (cy - r1 - 1.0).floor() as i64;
        let yb = (cy + r1 + 1.0).ceil() as i64;
        for y in ya..=yb {
            for x in xa..=xb {
                let dx = x as f64 + 0.5 - cx;
                let dy = y as f64 + 0.5 - cy;
                let d = (dx * dx + dy * dy).sqrt();
                let outer = (r1 + 0.5 - d).clamp(0.0, 1.0);
                let inner = if r0 > 0.0 {
                    (d - r0 + 0.5).clamp(0.0, 1.0)
                } else {
                    1.0
                };
                let cov = outer.min(inner);
                if cov > 0.0 {
                    self.blend(x, y, c, alpha * cov);
                }
            }
        }
    }
}

/// Draws `set` over its 2x2 repetition, like the paper's figure 2, as a square image
/// of `size_px` pixels (at least 64; the caller saves it).
///
/// - Four tiles (seed space `[0, 2]^2`, u to the right, v up), the `2^K` grid of each
///   tile in faint grey, its quadrant lines a little darker, tile borders dark.
/// - Every seed instance as a dot coloured by its survivor bits `(u_{i-1}, v_{i-1})`
///   (red 00, green 01, blue 10, orange 11, written u v). The instance in tile `w`
///   survives into the sparser level iff `w == survivor_bits`: survivors are large
///   dots with a black outline, the others small and pale. So in tile `w` the
///   survivors are exactly the dots of colour `w` (a bar of that colour marks each
///   tile's outer edge), and all survivors together form the set magnified 2x.
/// - Nesting: the bottom-left quadrant of the bottom-left tile is shaded, and the
///   whole set scaled by 1/2 into it is drawn as black rings; the seeds of that
///   quadrant sit exactly in N/4 of the rings.
pub fn figure_png(set: &SeedSet, size_px: u32) -> RgbImage {
    let size = size_px.max(64);
    let mut cv = Canvas {
        img: RgbImage::from_pixel(size, size, Rgb([255, 255, 255])),
    };
    let s = f64::from(size);
    let margin = (s / 24.0).round().max(4.0);
    let tile = (s - 2.0 * margin) / 2.0;
    // Seed space (x, y) in [0, 2]^2 to pixels, y up.
    let px = |x: f64| margin + x * tile;
    let py = |y: f64| margin + (2.0 - y) * tile;

    let cells = 1u32 << set.order();
    let cell_px = tile / f64::from(cells);

    // Shaded quadrant [0, 1/2]^2.
    cv.rect(px(0.0), py(0.5), px(0.5), py(0.0), [255, 244, 200], 1.0);

    // Survivor-colour bars along the outer edge of each tile.
    let bar = (margin * 0.4).max(2.0);
    for wu in 0..2u8 {
        for wv in 0..2u8 {
            let c = SURVIVOR_COLORS[usize::from(2 * wu + wv)];
            let (x0, x1) = (px(f64::from(wu)), px(f64::from(wu) + 1.0));
            let y = if wv == 1 {
                margin - bar - 2.0
            } else {
                s - margin + 2.0
            };
            cv.rect(x0 + 2.0, y, x1 - 2.0, y + bar, c, 1.0);
            let x = if wu == 0 {
                margin - bar - 2.0
            } else {
                s - margin + 2.0
            };
            let (ya, yb) = (py(f64::from(wv) + 1.0), py(f64::from(wv)));
            cv.rect(x, ya + 2.0, x + bar, yb - 2.0, c, 1.0);
        }
    }

    // Grid lines, quadrant lines, tile borders.
    let line = |cv: &mut Canvas, t: f64, width: f64, c: [u8; 3]| {
        let (x, y) = (px(t), py(t));
        cv.rect(x - width / 2.0, py(2.0), x + width / 2.0, py(0.0), c, 1.0);
        cv.rect(px(0.0), y - width / 2.0, px(2.0), y + width / 2.0, c, 1.0);
    };
    if cell_px >= 4.0 {
        for k in 0..=2 * cells {
            line(
                &mut cv,
                f64::from(k) / f64::from(cells),
                1.0,
                [226, 226, 226],
            );
        }
    }
    for k in 0..=4 {
        line(&mut cv, f64::from(k) * 0.5, 1.0, [170, 170, 170]);
    }
    for k in 0..=2 {
        line(&mut cv, f64::from(k), 2.0, [40, 40, 40]);
    }

    let r = (cell_px * 0.28).clamp(1.5, 9.0);
    let points = set.points_f64();

    // Non-survivors first (small, pale), then rings, then survivors on top.
    for wu in 0..2u8 {
        for wv in 0..2u8 {
            for (i, p) in points.iter().enumerate() {
                let sb = set.survivor_bits(i);
                if sb != [wu, wv] {
                    let c = SURVIVOR_COLORS[usize::from(2 * sb[0] + sb[1])];
                    let (x, y) = (px(p[0] + f64::from(wu)), py(p[1] + f64::from(wv)));
                    cv.annulus(x, y, 0.0, r * 0.6, c, 0.45);
                }
            }
        }
    }
    let ring_r = (r + 1.5).min((cell_px * 0.3).max(2.0));
    for p in &points {
        let (x, y) = (px(p[0] * 0.5), py(p[1] * 0.5));
        cv.annulus(x, y, ring_r - 1.0, ring_r, [0, 0, 0], 0.9);
    }
    for wu in 0..2u8 {
        for wv in 0..2u8 {
            for (i, p) in points.iter().enumerate() {
                let sb = set.survivor_bits(i);
                if sb == [wu, wv] {
                    let c = SURVIVOR_COLORS[usize::from(2 * sb[0] + sb[1])];
                    let (x, y) = (px(p[0] + f64::from(wu)), py(p[1] + f64::from(wv)));
                    cv.annulus(x, y, 0.0, r + 0.8, [0, 0, 0], 1.0);
                    cv.annulus(x, y, 0.0, r - 0.4, c, 1.0);
                }
            }
        }
    }
    cv.img
}
