//! A small scatter plot of run time against error, with the Pareto front, drawn
//! with plain pixels (no font library: points carry numbers, the caller prints the
//! legend next to the image).

use image::{Rgb, RgbImage};

/// 3x5 digit glyphs, one row per u8 (3 low bits, MSB left).
const DIGITS: [[u8; 5]; 10] = [
    [7, 5, 5, 5, 7],
    [2, 6, 2, 2, 7],
    [7, 1, 7, 4, 7],
    [7, 1, 7, 1, 7],
    [5, 5, 7, 1, 1],
    [7, 4, 7, 1, 7],
    [7, 4, 7, 5, 7],
    [7, 1, 1, 1, 1],
    [7, 5, 7, 5, 7],
    [7, 5, 7, 1, 7],
];

fn put(img: &mut RgbImage, x: i64, y: i64, c: Rgb<u8>) {
    if x >= 0 && y >= 0 && (x as u32) < img.width() && (y as u32) < img.height() {
        img.put_pixel(x as u32, y as u32, c);
    }
}

/// Draws `n` in digits (with a minus bar if negative), `scale` pixels per glyph
/// pixel, top-left at (x, y).
fn number(img: &mut RgbImage, x: i64, y: i64, n: i64, scale: i64, c: Rgb<u8>) {
    for (k, ch) in n.to_string().bytes().enumerate() {
        if ch == b'-' {
            for dx in 0..3 * scale {
                for dy in 0..scale {
                    put(img, x + k as i64 * 4 * scale + dx, y + 2 * scale + dy, c);
                }
            }
            continue;
        }
        let glyph = DIGITS[(ch - b'0') as usize];
        for (row, bits) in glyph.iter().enumerate() {
            for col in 0..3 {
                if bits >> (2 - col) & 1 == 1 {
                    for dy in 0..scale {
                        for dx in 0..scale {
                            put(
                                img,
                                x + k as i64 * 4 * scale + col * scale + dx,
                                y + row as i64 * scale + dy,
                                c,
                            );
                        }
                    }
                }
            }
        }
    }
}

fn line(img: &mut RgbImage, a: (f64, f64), b: (f64, f64), c: Rgb<u8>) {
    let steps = ((b.0 - a.0).abs().max((b.1 - a.1).abs()) as usize).max(1);
    for i in 0..=steps {
        let t = i as f64 / steps as f64;
        put(
            img,
            (a.0 + (b.0 - a.0) * t) as i64,
            (a.1 + (b.1 - a.1) * t) as i64,
            c,
        );
    }
}

/// Indices of the points no other point beats in both coordinates (lower is
/// better in both), sorted by x.
pub fn pareto_front(points: &[(f64, f64)]) -> Vec<usize> {
    let mut front: Vec<usize> = (0..points.len())
        .filter(|&i| {
            !points.iter().enumerate().any(|(j, q)| {
                j != i
                    && q.0 <= points[i].0
                    && q.1 <= points[i].1
                    && (q.0 < points[i].0 || q.1 < points[i].1)
            })
        })
        .collect();
    front.sort_by(|&a, &b| points[a].0.total_cmp(&points[b].0));
    front
}

/// Log-log scatter of `(time, error)` points numbered 1..; Pareto front in red.
/// Decade grid lines are labelled with their exponent of ten (e.g. `2` = 100).
pub fn scatter(points: &[(f64, f64)], width: u32, height: u32) -> RgbImage {
    let mut img = RgbImage::from_pixel(width, height, Rgb([255, 255, 255]));
    let (ml, mr, mt, mb) = (40.0, 20.0, 20.0, 40.0);
    let floor = 1e-4;
    let lx: Vec<f64> = points.iter().map(|p| p.0.max(floor).log10()).collect();
    let ly: Vec<f64> = points.iter().map(|p| p.1.max(floor).log10()).collect();
    let range = |v: &[f64]| {
        let lo = v.iter().copied().fold(f64::INFINITY, f64::min).floor();
        let hi = v.iter().copied().fold(f64::NEG_INFINITY, f64::max).ceil();
        (lo, if hi > lo { hi } else { lo + 1.0 })
    };
    let ((x0, x1), (y0, y1)) = (range(&lx), range(&ly));
    let (w, h) = (f64::from(width) - ml - mr, f64::from(height) - mt - mb);
    let px = |x: f64| ml + (x - x0) / (x1 - x0) * w;
    let py = |y: f64| mt + (1.0 - (y - y0) / (y1 - y0)) * h;
    let grey = Rgb([210, 210, 210]);
    for d in x0 as i64..=x1 as i64 {
        line(&mut img, (px(d as f64), mt), (px(d as f64), mt + h), grey);
        number(
            &mut img,
            px(d as f64) as i64 - 4,
            (mt + h + 8.0) as i64,
            d,
            2,
            Rgb([90, 90, 90]),
        );
    }
    for d in y0 as i64..=y1 as i64 {
        line(&mut img, (ml, py(d as f64)), (ml + w, py(d as f64)), grey);
        number(
            &mut img,
            4,
            py(d as f64) as i64 - 5,
            d,
            2,
            Rgb([90, 90, 90]),
        );
    }
    let black = Rgb([0, 0, 0]);
    line(&mut img, (ml, mt + h), (ml + w, mt + h), black);
    line(&mut img, (ml, mt), (ml, mt + h), black);
    let front = pareto_front(points);
    let red = Rgb([220, 30, 30]);
    for pair in front.windows(2) {
        line(
            &mut img,
            (px(lx[pair[0]]), py(ly[pair[0]])),
            (px(lx[pair[1]]), py(ly[pair[1]])),
            red,
        );
    }
    for i in 0..points.len() {
        let (cx, cy) = (px(lx[i]) as i64, py(ly[i]) as i64);
        let c = if front.contains(&i) {
            red
        } else {
            Rgb([30, 60, 200])
        };
        for dy in -3..=3i64 {
            for dx in -3..=3i64 {
                if dx * dx + dy * dy <= 9 {
                    put(&mut img, cx + dx, cy + dy, c);
                }
            }
        }
        number(&mut img, cx + 5, cy - 12, i as i64 + 1, 2, c);
    }
    img
}
