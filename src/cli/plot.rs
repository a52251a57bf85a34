//! The sweep's plot of GPU time against error (`rptam bench --sweep --plot FILE`),
//! drawn with plotters on its bitmap backend: labelled axes, log scales where the
//! data spans a decade or more, a legend of the series, every point tagged with its
//! configuration, and the Pareto front marked.
//!
//! Text uses DejaVu Sans, embedded from `assets/fonts/` (no system font library).

use std::sync::Once;

use anyhow::anyhow;
use image::RgbImage;
use plotters::coord::ranged1d::{DefaultFormatting, KeyPointHint, Ranged};
use plotters::prelude::*;
use plotters::style::{register_font, FontStyle};

/// The embedded font (DejaVu Sans, Bitstream Vera license: assets/fonts/LICENSE-DejaVu.txt).
/// The path is relative to this file, so the fuzz crate that compiles the tool's
/// source (fuzz/fuzz_targets/bench_json.rs) finds it too.
const FONT_BYTES: &[u8] = include_bytes!("../../assets/fonts/DejaVuSans.ttf");
/// The family name the font is registered under.
const FONT: &str = "sans-serif";

// Font sizes in pixels, even: plotters' ab_glyph text puts each glyph at
// size / 2 truncated, so an odd size shifts small glyphs (., ,) by a pixel.
const TAG_SIZE: i32 = 12;
const LEGEND_SIZE: i32 = 14;

/// Draws `s` with its left end at `x` and its capitals centred on `cy`. (Plotters'
/// ab_glyph text puts the baseline size / 2 below the anchor; DejaVu's capitals
/// are 0.63 of the size high.)
fn text_at<CT: CoordTranslate<From = (i32, i32)>>(
    area: &DrawingArea<BitMapBackend<'_>, CT>,
    s: &str,
    (x, cy): (i32, i32),
    size: i32,
) -> DrawResult<()> {
    let style = (FONT, size).into_font().color(&INK);
    area.draw(&Text::new(s, (x, cy - size * 19 / 100), style))
}

/// Registers the embedded font with plotters, once per process.
fn register_embedded_font() {
    static REGISTER: Once = Once::new();
    REGISTER.call_once(|| {
        // The bytes are a valid TrueType font, checked by the tests.
        let _ = register_font(FONT, FontStyle::Normal, FONT_BYTES);
    });
}

/// The size `rptam bench --plot` draws at by default.
pub const SIZE: (u32, u32) = (1000, 600);
/// The size each `rptam bench --fronts-plot` image is drawn at by default.
pub const FRONT_SIZE: (u32, u32) = (1000, 620);
/// The smallest `--plot-size`. Every element is drawn at any size (the text of a
/// plot smaller than [`SIZE`] shrinks with it; below about 640x400 titles, legend
/// and labels crowd each other), so this is a thumbnail's floor and the size a
/// fuzz target draws at, on a two-hundredth of the default's pixels.
pub const MIN_SIZE: (u32, u32) = (64, 48);
/// The largest `--plot-size`.
pub const MAX_SIZE: (u32, u32) = (4096, 4096);

/// One measured configuration.
pub struct Point<'a> {
    /// GPU time per frame, ms.
    pub ms: f64,
    /// Mean absolute error against the f64 reference, in units of 1/255.
    pub error: f64,
    /// The legend entry: points of one series share a color and a marker.
    pub series: &'a str,
    /// A short name drawn next to the point.
    pub tag: &'a str,
}

/// Indices of the points no other point beats in both coordinates (lower is
/// better in both), sorted by x.
pub fn pareto_front(points: &[(f64, f64)]) -> Vec<usize> {
    // In x order (then y, then index): a point is on the front if its y is below
    // every y of the points of smaller x, and it is the lowest of its own x (equal
    // points do not dominate each other). O(n log n).
    let mut order: Vec<usize> = (0..points.len()).collect();
    order.sort_by(|&a, &b| {
        points[a]
            .0
            .total_cmp(&points[b].0)
            .then(points[a].1.total_cmp(&points[b].1))
            .then(a.cmp(&b))
    });
    let mut front = Vec::new();
    let mut lowest_before = f64::INFINITY;
    let mut group = 0;
    while group < order.len() {
        let x = points[order[group]].0;
        let end = group
            + order[group..]
                .iter()
                .take_while(|&&i| points[i].0.total_cmp(&x).is_eq())
                .count();
        let y = points[order[group]].1;
        if group == 0 || y < lowest_before {
            front.extend(
                order[group..end]
                    .iter()
                    .take_while(|&&i| points[i].1.total_cmp(&y).is_eq()),
            );
        }
        lowest_before = lowest_before.min(y);
        group = end;
    }
    front
}

/// How one axis maps values: plotted in `log10(v)` or in `v`.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Scale {
    Linear,
    Log,
}

/// One axis: its scale, its range (in plotted units), its labelled ticks and its
/// minor grid lines (also in plotted units).
#[derive(Clone, Debug)]
struct Axis {
    scale: Scale,
    range: (f64, f64),
    ticks: Vec<f64>,
    minor: Vec<f64>,
    /// Decimals of the labels of a linear axis.
    decimals: usize,
}

impl Axis {
    /// Log where all values are positive and span a decade or more, else linear.
    fn fit(values: &[f64]) -> Axis {
        let lo = values.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        if lo > 0.0 && hi / lo >= 10.0 {
            Axis::log(lo, hi)
        } else {
            Axis::linear(lo.min(0.0), hi)
        }
    }

    /// Ticks at 1, 2, 5 times the powers of ten (only the powers past 3.5 decades),
    /// the range from the last tick a twentieth of a decade below the data to the
    /// first a twentieth above.
    fn log(lo: f64, hi: f64) -> Axis {
        let (lo, hi) = (lo.log10(), hi.log10());
        let decades = hi - lo;
        let mantissas: &[i32] = if decades <= 3.5 { &[1, 2, 5] } else { &[1] };
        let marks = |m: &[i32]| -> Vec<f64> {
            (lo.floor() as i32 - 1..=hi.ceil() as i32 + 1)
                .flat_map(|k| m.iter().map(move |&m| f64::from(m).log10() + f64::from(k)))
                .collect()
        };
        let all = marks(mantissas);
        let start = all
            .iter()
            .copied()
            .filter(|&t| t <= lo - 0.05)
            .fold(f64::NEG_INFINITY, f64::max);
        let end = all
            .iter()
            .copied()
            .filter(|&t| t >= hi + 0.05)
            .fold(f64::INFINITY, f64::min);
        let inside = |t: &f64| (start - 1e-9..=end + 1e-9).contains(t);
        let ticks = all.iter().copied().filter(inside).collect();
        let minor = if decades <= 5.0 {
            marks(&[1, 2, 3, 4, 5, 6, 7, 8, 9])
                .into_iter()
                .filter(|t| inside(t) && !all.iter().any(|a| (a - t).abs() < 1e-9))
                .collect()
        } else {
            Vec::new()
        };
        Axis {
            scale: Scale::Log,
            range: (start, end),
            ticks,
            minor,
            decimals: 0,
        }
    }

    fn linear(lo: f64, hi: f64) -> Axis {
        let hi = if hi > lo { hi } else { lo + 1.0 };
        let raw = (hi - lo) / 6.0;
        let mag = 10f64.powf(raw.log10().floor());
        let step = [1.0, 2.0, 5.0, 10.0]
            .into_iter()
            .map(|m| m * mag)
            .find(|&s| s >= raw)
            .unwrap_or(10.0 * mag);
        let range = (lo - 0.05 * (hi - lo), hi + 0.05 * (hi - lo));
        let first = (range.0 / step).ceil() as i64;
        let last = (range.1 / step).floor() as i64;
        let ticks = (first..=last).map(|i| i as f64 * step).collect();
        let minor = ((range.0 / step * 5.0).ceil() as i64..=(range.1 / step * 5.0).floor() as i64)
            .filter(|i| i % 5 != 0)
            .map(|i| i as f64 * step / 5.0)
            .collect();
        Axis {
            scale: Scale::Linear,
            range,
            ticks,
            minor,
            decimals: (-step.log10().floor()).max(0.0) as usize,
        }
    }

    /// A value in plotted units.
    fn to_plot(&self, v: f64) -> f64 {
        match self.scale {
            Scale::Linear => v,
            Scale::Log => v.log10(),
        }
    }

    /// A tick's label: the value, with as many decimals as the ticks need.
    fn label(&self, t: f64) -> String {
        let (v, decimals) = match self.scale {
            Scale::Linear => (t, self.decimals),
            Scale::Log => {
                let v = 10f64.powf(t);
                (v, (-(t + 1e-9).floor()).max(0.0) as usize)
            }
        };
        format!("{v:.decimals$}")
    }

    /// "(ms, log scale)"-style suffix for the axis title.
    fn describe(&self, unit: &str) -> String {
        match self.scale {
            Scale::Linear => format!("({unit})"),
            Scale::Log => format!("({unit}, log scale)"),
        }
    }
}

/// Plotted units to pixels, linearly; the ticks are the axis' own.
impl Ranged for Axis {
    type FormatOption = DefaultFormatting;
    type ValueType = f64;

    fn map(&self, v: &f64, limit: (i32, i32)) -> i32 {
        let t = (v - self.range.0) / (self.range.1 - self.range.0);
        limit.0 + (t * f64::from(limit.1 - limit.0)).round() as i32
    }

    fn key_points<Hint: KeyPointHint>(&self, hint: Hint) -> Vec<f64> {
        if hint.weight().allow_light_points() {
            self.minor.clone()
        } else {
            self.ticks.clone()
        }
    }

    fn range(&self) -> std::ops::Range<f64> {
        self.range.0..self.range.1
    }
}

#[derive(Clone, Copy)]
enum Shape {
    Circle,
    Square,
    Triangle,
    Diamond,
    Cross,
    InvertedTriangle,
}

/// The looks of the series, in order of first appearance (then repeated).
const LOOKS: [(RGBColor, Shape); 6] = [
    (RGBColor(31, 119, 180), Shape::Square),
    (RGBColor(44, 160, 44), Shape::Circle),
    (RGBColor(255, 127, 14), Shape::Triangle),
    (RGBColor(148, 103, 189), Shape::Diamond),
    (RGBColor(140, 86, 75), Shape::Cross),
    (RGBColor(100, 100, 100), Shape::InvertedTriangle),
];
const FRONT: RGBColor = RGBColor(214, 39, 40);
const INK: RGBColor = RGBColor(40, 40, 40);

type DrawResult<T> =
    Result<T, DrawingAreaErrorKind<<BitMapBackend<'static> as DrawingBackend>::ErrorType>>;

/// Draws a marker of `shape` centred at `at`.
fn marker<CT: CoordTranslate>(
    area: &DrawingArea<BitMapBackend<'_>, CT>,
    at: CT::From,
    (color, shape): (RGBColor, Shape),
) -> DrawResult<()> {
    let fill = color.filled();
    let e = EmptyElement::at(at);
    match shape {
        Shape::Circle => area.draw(&(e + Circle::new((0, 0), 5, fill))),
        Shape::Square => area.draw(&(e + Rectangle::new([(-4, -4), (4, 4)], fill))),
        Shape::Triangle => area.draw(&(e + Polygon::new(vec![(0, -6), (6, 4), (-6, 4)], fill))),
        Shape::InvertedTriangle => {
            area.draw(&(e + Polygon::new(vec![(0, 6), (6, -4), (-6, -4)], fill)))
        }
        Shape::Diamond => {
            area.draw(&(e + Polygon::new(vec![(0, -6), (6, 0), (0, 6), (-6, 0)], fill)))
        }
        Shape::Cross => area.draw(&(e + Cross::new((0, 0), 5, color.stroke_width(2)))),
    }
}

/// An axis-aligned pixel box: (left, top, right, bottom).
/// A box of pixels: x from .0 to .2 and y from .1 to .3, the ends excluded.
type PixelBox = (i32, i32, i32, i32);

/// Most points of a plot that get a tag (front points first): a sweep has a few
/// dozen; past this many the tags could not be read anyway.
const MAX_TAGS: usize = 200;

/// The pixels of a region taken by markers and tags.
struct Taken {
    bounds: PixelBox,
    width: usize,
    pixels: Vec<bool>,
}

impl Taken {
    fn new(bounds: PixelBox) -> Self {
        let width = (bounds.2 - bounds.0).max(0) as usize;
        let height = (bounds.3 - bounds.1).max(0) as usize;
        Taken {
            bounds,
            width,
            pixels: vec![false; width * height],
        }
    }

    /// The rows and columns of `b` inside the region, relative to it.
    fn clip(&self, b: PixelBox) -> (std::ops::Range<usize>, std::ops::Range<usize>) {
        let x0 = b.0.clamp(self.bounds.0, self.bounds.2) - self.bounds.0;
        let x1 = b.2.clamp(self.bounds.0, self.bounds.2) - self.bounds.0;
        let y0 = b.1.clamp(self.bounds.1, self.bounds.3) - self.bounds.1;
        let y1 = b.3.clamp(self.bounds.1, self.bounds.3) - self.bounds.1;
        (
            x0 as usize..(x1.max(x0)) as usize,
            y0 as usize..(y1.max(y0)) as usize,
        )
    }

    fn mark(&mut self, b: PixelBox) {
        let (xs, ys) = self.clip(b);
        for y in ys {
            self.pixels[y * self.width + xs.start..y * self.width + xs.end].fill(true);
        }
    }

    /// Whether any pixel of `b` inside the region is taken.
    fn any(&self, b: PixelBox) -> bool {
        let (xs, ys) = self.clip(b);
        ys.into_iter().any(|y| {
            self.pixels[y * self.width + xs.start..y * self.width + xs.end]
                .iter()
                .any(|&t| t)
        })
    }
}

/// The scatter of `points` (GPU time against error), `width` x `height` pixels.
pub fn time_against_error(
    points: &[Point<'_>],
    title: &str,
    subtitle: &str,
    size: (u32, u32),
) -> anyhow::Result<RgbImage> {
    time_against(
        points,
        title,
        subtitle,
        ("error: mean |GPU − f64 reference|", "1/255"),
        size,
    )
}

/// The scatter of `points` (GPU time against an error axis named `y`: its
/// description and unit), `width` x `height` pixels.
pub fn time_against(
    points: &[Point<'_>],
    title: &str,
    subtitle: &str,
    y: (&str, &str),
    (width, height): (u32, u32),
) -> anyhow::Result<RgbImage> {
    register_embedded_font();
    if points.is_empty() {
        anyhow::bail!("nothing to plot");
    }
    let mut buf = vec![255u8; width as usize * height as usize * 3];
    draw(&mut buf, points, title, subtitle, y, (width, height))
        .map_err(|e| anyhow!("drawing the plot: {e}"))?;
    RgbImage::from_raw(width, height, buf).ok_or_else(|| anyhow!("plot buffer size"))
}

fn draw(
    buf: &mut [u8],
    points: &[Point<'_>],
    title: &str,
    subtitle: &str,
    (y_desc, y_unit): (&str, &str),
    size: (u32, u32),
) -> DrawResult<()> {
    // Text shrinks with a plot smaller than the default, so that a thumbnail is
    // the plot scaled down, not its corner; at the default size and above it is
    // as drawn at the default.
    let scale = (f64::from(size.0) / f64::from(SIZE.0))
        .min(f64::from(size.1) / f64::from(SIZE.1))
        .min(1.0);
    let font_px = |points: i32| ((f64::from(points) * scale).round() as i32).max(1);
    let root = BitMapBackend::with_buffer(buf, size).into_drawing_area();
    root.fill(&WHITE)?;
    let root = root.margin(10, 10, 10, 10);
    let root = root.titled(title, (FONT, font_px(22)).into_font().color(&INK))?;
    let root = root.titled(subtitle, (FONT, font_px(16)).into_font().color(&INK))?;

    let mut series: Vec<&str> = Vec::new();
    for p in points {
        if !series.contains(&p.series) {
            series.push(p.series);
        }
    }
    let look =
        |name: &str| LOOKS[series.iter().position(|s| *s == name).unwrap_or(0) % LOOKS.len()];

    let legend_font = (FONT, font_px(LEGEND_SIZE)).into_font().color(&INK);
    let legend_width = series
        .iter()
        .chain(std::iter::once(&"Pareto front"))
        .map(|s| root.estimate_text_size(s, &legend_font).map(|(w, _)| w))
        .try_fold(0u32, |m, w| w.map(|w| m.max(w)))?
        + 50;
    let (chart_area, legend_area) =
        root.split_horizontally(size.0.saturating_sub(20 + legend_width));

    let xs: Vec<f64> = points.iter().map(|p| p.ms).collect();
    let ys: Vec<f64> = points.iter().map(|p| p.error).collect();
    let (xa, ya) = (Axis::fit(&xs), Axis::fit(&ys));
    let mut chart = ChartBuilder::on(&chart_area)
        .margin(8)
        .margin_right(16)
        .x_label_area_size(50)
        .y_label_area_size(72)
        .build_cartesian_2d(xa.clone(), ya.clone())?;
    chart
        .configure_mesh()
        .x_desc(format!("GPU time per frame {}", xa.describe("ms")))
        .y_desc(format!("{y_desc} {}", ya.describe(y_unit)))
        .x_label_formatter(&|t| xa.label(*t))
        .y_label_formatter(&|t| ya.label(*t))
        .label_style((FONT, font_px(14)).into_font().color(&INK))
        .axis_desc_style((FONT, font_px(16)).into_font().color(&INK))
        .bold_line_style(RGBColor(200, 200, 200))
        .light_line_style(RGBColor(236, 236, 236))
        .axis_style(INK)
        .draw()?;

    let plotted: Vec<(f64, f64)> = points
        .iter()
        .map(|p| (xa.to_plot(p.ms), ya.to_plot(p.error)))
        .collect();
    let front = pareto_front(
        &xs.iter()
            .copied()
            .zip(ys.iter().copied())
            .collect::<Vec<_>>(),
    );
    let area = chart.plotting_area();
    let mut on_front = vec![false; points.len()];
    for &i in &front {
        on_front[i] = true;
    }

    // The front under the markers: a line through its points, each ringed.
    area.draw(&PathElement::new(
        front.iter().map(|&i| plotted[i]).collect::<Vec<_>>(),
        FRONT.stroke_width(2),
    ))?;
    for &i in &front {
        area.draw(&Circle::new(plotted[i], 10, FRONT.stroke_width(2)))?;
    }
    for (p, &at) in points.iter().zip(&plotted) {
        marker(area, at, look(p.series))?;
    }

    // Tags, placed greedily where they overlap no marker, no other tag and stay
    // inside the plot; a tag moved away from its point gets a leader line. What is
    // taken is a bitmap of the plot's pixels, so that each test costs the tag's
    // area, not the number of points; at most MAX_TAGS points get a tag.
    let (px, py) = area.get_pixel_range();
    let bounds = (px.start, py.start, px.end, py.end);
    let centres: Vec<(i32, i32)> = plotted.iter().map(|c| chart.backend_coord(c)).collect();
    let mut taken = Taken::new(bounds);
    for (i, &(x, y)) in centres.iter().enumerate() {
        let r = if on_front[i] { 12 } else { 7 };
        taken.mark((x - r, y - r, x + r, y + r));
    }
    let tag_font = (FONT, font_px(TAG_SIZE)).into_font().color(&INK);
    let mut order: Vec<usize> = (0..points.len()).collect();
    // Front points first, so they keep the best places.
    order.sort_by_key(|&i| !on_front[i]);
    for i in order.into_iter().take(MAX_TAGS) {
        let (w, h) = root.estimate_text_size(points[i].tag, &tag_font)?;
        let (w, h) = (w as i32, h as i32);
        let (cx, cy) = centres[i];
        let mut candidates = Vec::new();
        let near = if on_front[i] { 14 } else { 9 };
        for reach in [near, near + 13, near + 29] {
            candidates.extend([
                (cx + reach, cy - h / 2),
                (cx - reach - w, cy - h / 2),
                (cx - w / 2, cy - reach - h),
                (cx - w / 2, cy + reach),
                (cx + reach, cy - reach - h),
                (cx + reach, cy + reach),
                (cx - reach - w, cy - reach - h),
                (cx - reach - w, cy + reach),
            ]);
        }
        let spot = candidates.into_iter().enumerate().find(|&(_, (x, y))| {
            let b = (x - 1, y - 1, x + w + 1, y + h + 1);
            b.0 >= bounds.0
                && b.1 >= bounds.1
                && b.2 <= bounds.2
                && b.3 <= bounds.3
                && !taken.any(b)
        });
        if let Some((k, (x, y))) = spot {
            taken.mark((x - 1, y - 1, x + w + 1, y + h + 1));
            let base = root.get_base_pixel();
            if k >= 8 {
                let end = (cx.clamp(x, x + w), cy.clamp(y, y + h));
                root.draw(&PathElement::new(
                    vec![(cx - base.0, cy - base.1), (end.0 - base.0, end.1 - base.1)],
                    RGBColor(150, 150, 150),
                ))?;
            }
            text_at(
                &root,
                points[i].tag,
                (x - base.0, y - base.1 + h / 2),
                font_px(TAG_SIZE),
            )?;
        }
    }

    // The legend, beside the plot.
    let mut y = 24;
    text_at(&legend_area, "series", (10, y), font_px(16))?;
    for name in &series {
        y += 26;
        marker(&legend_area, (22, y), look(name))?;
        text_at(&legend_area, name, (44, y), font_px(LEGEND_SIZE))?;
    }
    y += 30;
    legend_area.draw(&PathElement::new(
        vec![(6, y), (38, y)],
        FRONT.stroke_width(2),
    ))?;
    legend_area.draw(&Circle::new((22, y), 10, FRONT.stroke_width(2)))?;
    text_at(&legend_area, "Pareto front", (44, y), font_px(LEGEND_SIZE))?;
    root.present()?;
    Ok(())
}

/// One line of a tone plot: a series name (its colour) and its points.
pub struct Curve<'a> {
    /// The legend entry: lines of one series share a colour.
    pub series: &'a str,
    /// (target tone, mean ink) points, in order.
    pub points: &'a [(f64, f64)],
}

/// Panels of mean ink against target tone (both 0 to 1), `columns` per row, each
/// with the ideal diagonal in grey, and one legend of the series.
pub fn tone_curves(
    panels: &[(String, Vec<Curve<'_>>)],
    title: &str,
    subtitle: &str,
    columns: u32,
) -> anyhow::Result<RgbImage> {
    register_embedded_font();
    let columns = columns.max(1);
    let rows = (panels.len() as u32).div_ceil(columns);
    let (width, height) = (360 * columns + 180, 340 * rows + 90);
    let mut buf = vec![255u8; width as usize * height as usize * 3];
    draw_tone_curves(&mut buf, panels, title, subtitle, (width, height), columns)
        .map_err(|e| anyhow!("drawing the plot: {e}"))?;
    RgbImage::from_raw(width, height, buf).ok_or_else(|| anyhow!("plot buffer size"))
}

fn draw_tone_curves(
    buf: &mut [u8],
    panels: &[(String, Vec<Curve<'_>>)],
    title: &str,
    subtitle: &str,
    size: (u32, u32),
    columns: u32,
) -> DrawResult<()> {
    let root = BitMapBackend::with_buffer(buf, size).into_drawing_area();
    root.fill(&WHITE)?;
    let root = root.margin(10, 10, 10, 10);
    let root = root.titled(title, (FONT, 22).into_font().color(&INK))?;
    let root = root.titled(subtitle, (FONT, 13).into_font().color(&INK))?;
    let mut series: Vec<&str> = Vec::new();
    for (_, lines) in panels {
        for l in lines {
            if !series.contains(&l.series) {
                series.push(l.series);
            }
        }
    }
    let (grid_area, legend_area) = root.split_horizontally(size.0.saturating_sub(20 + 160));
    let rows = (panels.len() as u32).div_ceil(columns) as usize;
    let cells = grid_area.split_evenly((rows, columns as usize));
    for ((name, lines), area) in panels.iter().zip(cells) {
        let mut chart = ChartBuilder::on(&area)
            .caption(name, (FONT, 16).into_font().color(&INK))
            .margin(6)
            .x_label_area_size(36)
            .y_label_area_size(44)
            .build_cartesian_2d(0.0f64..1.0, 0.0f64..1.0)?;
        chart
            .configure_mesh()
            .x_desc("target tone")
            .y_desc("mean ink")
            .x_labels(6)
            .y_labels(6)
            .label_style((FONT, 12).into_font().color(&INK))
            .axis_desc_style((FONT, 13).into_font().color(&INK))
            .light_line_style(RGBColor(235, 235, 235))
            .draw()?;
        chart.draw_series(std::iter::once(PathElement::new(
            vec![(0.0, 0.0), (1.0, 1.0)],
            RGBColor(170, 170, 170).stroke_width(1),
        )))?;
        for line in lines {
            let (color, _) =
                LOOKS[series.iter().position(|s| *s == line.series).unwrap_or(0) % LOOKS.len()];
            chart.draw_series(std::iter::once(PathElement::new(
                line.points.to_vec(),
                color.stroke_width(1),
            )))?;
        }
    }
    let legend = legend_area.margin(40, 0, 10, 0);
    for (i, s) in series.iter().enumerate() {
        let (color, _) = LOOKS[i % LOOKS.len()];
        let y = 20 * i as i32 + 10;
        legend.draw(&PathElement::new(
            vec![(0, y), (24, y)],
            color.stroke_width(2),
        ))?;
        text_at(&legend, s, (32, y), LEGEND_SIZE)?;
    }
    let y = 20 * series.len() as i32 + 10;
    legend.draw(&PathElement::new(
        vec![(0, y), (24, y)],
        RGBColor(170, 170, 170).stroke_width(1),
    ))?;
    text_at(&legend, "ink = tone", (32, y), LEGEND_SIZE)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pareto_front_keeps_the_non_dominated_points_in_x_order() {
        let pts = [
            (3.0, 90.0),
            (15.5, 0.13),
            (25.0, 0.13),
            (17.0, 0.23),
            (2.0, 100.0),
        ];
        assert_eq!(pareto_front(&pts), vec![4, 0, 1]);
    }

    /// The O(n log n) front equals the definition (no other point at most as large
    /// in both and smaller in one), ties and duplicates included.
    #[test]
    fn pareto_front_equals_its_definition() {
        let brute = |points: &[(f64, f64)]| {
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
        };
        let mut state = 12345u64;
        let mut next = |n: u64| {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((state >> 33) % n) as f64
        };
        for size in [1, 2, 3, 5, 8, 20, 60] {
            for _ in 0..50 {
                let points: Vec<(f64, f64)> = (0..size).map(|_| (next(6), next(6))).collect();
                assert_eq!(pareto_front(&points), brute(&points), "{points:?}");
            }
        }
    }

    #[test]
    fn axes_go_logarithmic_only_across_decades() {
        let log = Axis::fit(&[3.0, 15.0, 400.0]);
        assert_eq!(log.scale, Scale::Log);
        let labels: Vec<String> = log.ticks.iter().map(|&t| log.label(t)).collect();
        assert_eq!(labels, ["2", "5", "10", "20", "50", "100", "200", "500"]);
        let r = log.range;
        assert!((r.0 - 2f64.log10()).abs() < 1e-9 && (r.1 - 500f64.log10()).abs() < 1e-9);
        assert_eq!(Axis::fit(&[0.1, 0.25, 0.3]).scale, Scale::Linear);
        // A zero error cannot go on a log axis.
        assert_eq!(Axis::fit(&[0.0, 0.2, 90.0]).scale, Scale::Linear);
        let small = Axis::fit(&[0.013, 0.02, 0.4]);
        assert_eq!(small.label(small.ticks[0]), "0.01");
    }

    #[test]
    fn the_plot_has_its_size_the_front_in_red_and_text() {
        let p = |ms, error, series, tag| Point {
            ms,
            error,
            series,
            tag,
        };
        let points = [
            p(25.0, 0.131, "brute force", "B16"),
            p(15.5, 0.131, "coverage", "C16"),
            p(90.8, 0.235, "brute force", "B64"),
            p(17.3, 0.235, "coverage", "C64"),
            p(3.0, 88.9, "baselines", "TAM"),
        ];
        let img = time_against_error(&points, "title", "subtitle", (800, 500)).unwrap();
        assert_eq!(img.dimensions(), (800, 500));
        let count = |f: &dyn Fn(&image::Rgb<u8>) -> bool| img.pixels().filter(|p| f(p)).count();
        assert!(count(&|p| *p == image::Rgb([214, 39, 40])) > 100, "front");
        assert!(count(&|p| p.0.iter().all(|&c| c < 80)) > 1000, "text");
    }
}
