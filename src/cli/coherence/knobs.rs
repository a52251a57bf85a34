//! The fronts of `rptam bench --sweep`: configurations that trade error for time,
//! each measured on every error axis of the coherence measurement and timed, and
//! per axis the front of the configurations nothing beats in both (rptam's knobs,
//! TAM and DST together).
//!
//! Every configuration draws the tilted plane (50 degrees) under the zoom and the
//! orbit animations and the flatness zoom of [`super`]; its axes: motion coherence
//! (mean of the two animations' medians), continuity (the larger max/median step),
//! tone error (largest bin error over both animations), flatness (max/min of the
//! stroke length and width over the two-octave zoom, the larger), and for rptam
//! the mean |GPU - f64 reference| of the first frame (the reference with the
//! analytic level of detail, the exact one; the baselines have none).

use std::path::Path;

use anyhow::Context as _;
use rptam::hatch::{Fade, HatchSettings, LodMode, ShadingPath};
use rptam::method::settings::Shortcuts;
use rptam::plane::PlaneView;
use rptam::style::{Style, StyleLook};

use super::metrics::{self, Shot};
use super::{Method, Methods, Motion, Subject};
use crate::cli::measure::median;

/// One configuration's figures.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct KnobPoint {
    /// Short name.
    pub label: String,
    /// rptam, tam or dst.
    pub method: String,
    /// GPU time per frame, ms: the median over the timing rounds of each round's
    /// median (the rounds alternate over the configurations).
    #[serde(deserialize_with = "nan_if_null")]
    pub ms: f64,
    /// Each timing round's median, ms.
    #[serde(default)]
    pub round_ms: Vec<f64>,
    /// Motion coherence (0 ideal).
    #[serde(deserialize_with = "nan_if_null")]
    pub motion_coherence: f64,
    /// Largest step over the median step (1 ideal).
    #[serde(deserialize_with = "nan_if_null")]
    pub continuity: f64,
    /// Largest tone bin error.
    #[serde(deserialize_with = "nan_if_null")]
    pub tone_error: f64,
    /// Stroke length and width spread over the zoom (1 ideal; NaN, written as
    /// null, where a stroke extent could not be measured).
    #[serde(deserialize_with = "nan_if_null")]
    pub flatness: f64,
    /// Mean |GPU - f64 reference| (1/255); `None` for the baselines.
    pub reference_error: Option<f64>,
}

/// Reads a number written as JSON (NaN is written as null).
fn nan_if_null<'de, D: serde::Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    use serde::Deserialize;
    Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::NAN))
}

/// The error axes: (JSON name, description, unit).
pub const AXES: [(&str, &str, &str); 5] = [
    (
        "motion_coherence",
        "motion coherence: warped residual / unrelated",
        "0 ideal",
    ),
    (
        "continuity",
        "continuity: largest step / median step",
        "1 ideal",
    ),
    (
        "tone_error",
        "tone error: largest |mean ink - target| per tone bin",
        "ink",
    ),
    (
        "flatness",
        "flatness: max/min stroke length or width over 2 octaves",
        "1 ideal",
    ),
    (
        "reference_error",
        "error: mean |GPU - f64 reference|",
        "1/255",
    ),
];

impl KnobPoint {
    /// The figure on axis `name` (`None` where the configuration has none).
    pub fn axis(&self, name: &str) -> Option<f64> {
        let v = match name {
            "motion_coherence" => self.motion_coherence,
            "continuity" => self.continuity,
            "tone_error" => self.tone_error,
            "flatness" => self.flatness,
            "reference_error" => self.reference_error?,
            _ => return None,
        };
        v.is_finite().then_some(v)
    }
}

/// Per axis, the labels of the configurations no other beats in both time and
/// that error, fastest first.
pub fn fronts(points: &[KnobPoint]) -> Vec<(String, Vec<String>)> {
    AXES.iter()
        .map(|(name, _, _)| {
            let with: Vec<(usize, (f64, f64))> = points
                .iter()
                .enumerate()
                .filter_map(|(i, p)| p.axis(name).map(|e| (i, (p.ms, e))))
                .collect();
            let xy: Vec<(f64, f64)> = with.iter().map(|w| w.1).collect();
            let front = super::super::plot::pareto_front(&xy);
            (
                name.to_string(),
                front
                    .into_iter()
                    .map(|k| points[with[k].0].label.clone())
                    .collect(),
            )
        })
        .collect()
}

/// A configuration: label, method, style and settings.
struct Config {
    label: String,
    method: Method,
    style: Style,
    settings: HatchSettings,
}

fn configs(style: &Style, base: &HatchSettings) -> anyhow::Result<Vec<Config>> {
    let rptam = |label: &str, style: Style, settings: HatchSettings| Config {
        label: label.to_string(),
        method: Method::Rptam,
        style,
        settings,
    };
    let with_seeds = |n: u64| -> anyhow::Result<Style> {
        let mut s = Style::cross_hatch(n, style.layers.len() as u32, 1)?;
        s.density = style.density;
        for (l, o) in s.layers.iter_mut().zip(&style.layers) {
            l.stroke_px = o.stroke_px;
            l.stroke = o.stroke.clone();
        }
        Ok(s)
    };
    let two_layers = {
        let mut s = Style::cross_hatch(style.layers[0].seeds.len() as u64, 2, 1)?;
        s.density = style.density;
        for (l, o) in s.layers.iter_mut().zip(&style.layers) {
            l.stroke_px = o.stroke_px;
            l.stroke = o.stroke.clone();
        }
        s
    };
    let mut low_coverage = *base;
    low_coverage.coverage.resolution = 32;
    let mut short_lists = *base;
    short_lists.coverage.list_words = 2;
    let shortcut = |candidate_cap, saturation| HatchSettings {
        shortcuts: Shortcuts {
            candidate_cap,
            saturation,
        },
        ..*base
    };
    let brute = HatchSettings {
        path: ShadingPath::BruteForce,
        ..*base
    };
    let analytic = HatchSettings {
        lod: LodMode::Analytic,
        ..*base
    };
    let derivatives = HatchSettings {
        lod: LodMode::Derivatives,
        ..*base
    };
    let sequential = HatchSettings {
        tone_fade: Fade::Sequential,
        lod_fade: Fade::Sequential,
        ..*base
    };
    let narrow = HatchSettings {
        tone_fade: Fade::Interleaved,
        lod_fade: Fade::Interleaved,
        interleave: 0.1,
        ..*base
    };
    let simultaneous = HatchSettings {
        tone_fade: Fade::Simultaneous,
        lod_fade: Fade::Simultaneous,
        ..*base
    };
    Ok(vec![
        rptam("rptam", style.clone(), *base),
        rptam("brute force", style.clone(), brute),
        rptam("16 seeds", with_seeds(16)?, *base),
        rptam("2 layers", two_layers, *base),
        rptam("coverage 32", style.clone(), low_coverage),
        rptam("lists of 2 IDs", style.clone(), short_lists),
        rptam("cap 6 candidates", style.clone(), shortcut(Some(6), None)),
        rptam("cap 2 candidates", style.clone(), shortcut(Some(2), None)),
        rptam("stop at ink 0.9", style.clone(), shortcut(None, Some(0.9))),
        rptam("stop at ink 0.7", style.clone(), shortcut(None, Some(0.7))),
        rptam("analytic LOD", style.clone(), analytic),
        rptam("derivative LOD", style.clone(), derivatives),
        rptam("sequential fade", style.clone(), sequential),
        rptam("interleave 0.1", style.clone(), narrow),
        rptam("simultaneous fade", style.clone(), simultaneous),
        Config {
            label: "TAM".into(),
            method: Method::Tam,
            style: style.clone(),
            settings: *base,
        },
        Config {
            label: "DST".into(),
            method: Method::Dst,
            style: style.clone(),
            settings: *base,
        },
    ])
}

/// How many configurations [`measure`] measures with `style`.
pub(super) fn config_count(style: &Style) -> anyhow::Result<usize> {
    Ok(configs(style, &HatchSettings::default())?.len())
}

/// Measures every configuration.
#[allow(clippy::too_many_arguments)]
pub(super) fn measure(
    methods: &mut Methods<'_>,
    flat: &mut Methods<'_>,
    style: &Style,
    look: &StyleLook,
    steps: u32,
    side: u32,
    timing: (u32, u32),
    bar: &indicatif::ProgressBar,
) -> anyhow::Result<Vec<KnobPoint>> {
    let size = methods.size;
    let base = super::base_settings(look, HatchSettings::default().base_color);
    let subject = Subject::Plane(PlaneView {
        tilt_deg: 50.0,
        ..PlaneView::default()
    });
    let mut points = Vec::new();
    let configs = configs(style, &base)?;
    for config in &configs {
        let mut runs = Vec::new();
        let mut bins_shots = Vec::new();
        let mut first_ink = None;
        for motion in [Motion::Zoom, Motion::Orbit] {
            let mut shots = Vec::new();
            for i in 0..=steps {
                let pose = super::pose(&subject, motion, i, &config.settings, size);
                let (camera, offset, pts) = super::points(&subject, &pose, size);
                let (ink, _) =
                    methods.render(config.method, &subject, None, &config.style, &pose)?;
                if first_ink.is_none() {
                    first_ink = Some((ink.clone(), pose.plane));
                }
                shots.push(Shot {
                    ink,
                    camera,
                    offset,
                    points: pts,
                });
                bar.inc(1);
            }
            runs.push(metrics::continuity(&shots).context("no pixel seen twice")?);
            bins_shots.extend(shots);
        }
        let reference_error = match (config.method, &first_ink) {
            (Method::Rptam, Some((ink, view))) => {
                let exact = HatchSettings {
                    lod: LodMode::Analytic,
                    ..config.settings
                };
                let reference = rptam::reference::render_plane(
                    view,
                    &config.style,
                    methods.renderer.stroke_textures(),
                    &exact,
                    size.0,
                    size.1,
                );
                let gpu = image::RgbaImage::from_fn(size.0, size.1, |x, y| {
                    let v = ((1.0 - ink[(y * size.0 + x) as usize]) * 255.0).round() as u8;
                    image::Rgba([v, v, v, 255])
                });
                Some(rptam::reference::compare(&gpu, &reference).mean_abs)
            }
            _ => None,
        };
        let flatness = flatness_of(flat, config, side, bar)?;
        let bins = metrics::tone_bins(&bins_shots);
        points.push(KnobPoint {
            label: config.label.clone(),
            method: format!("{:?}", config.method).to_lowercase(),
            ms: f64::NAN,
            round_ms: Vec::new(),
            motion_coherence: runs.iter().map(|c| c.motion_coherence).sum::<f64>()
                / runs.len() as f64,
            continuity: runs.iter().map(|c| c.max_over_median).fold(0.0, f64::max),
            tone_error: metrics::tone_error(&bins),
            flatness,
            reference_error,
        });
    }
    time_rounds(methods, &subject, &configs, &mut points, timing, bar)?;
    Ok(points)
}

/// Times every configuration on the first frame of the zoom in `rounds` rounds
/// that alternate over the configurations (so that each sees the same load): per
/// round and configuration a warm-up frame (it builds the coverage), then `frames`
/// timed frames, their median; the figure is the median of the rounds' medians.
fn time_rounds(
    methods: &mut Methods<'_>,
    subject: &Subject,
    configs: &[Config],
    points: &mut [KnobPoint],
    (frames, rounds): (u32, u32),
    bar: &indicatif::ProgressBar,
) -> anyhow::Result<()> {
    let size = methods.size;
    for _ in 0..rounds {
        for (config, point) in configs.iter().zip(points.iter_mut()) {
            let pose = super::pose(subject, Motion::Zoom, 0, &config.settings, size);
            methods.render(config.method, subject, None, &config.style, &pose)?;
            let mut times = Vec::new();
            for _ in 0..frames {
                let (_, ms) = methods.render(config.method, subject, None, &config.style, &pose)?;
                times.push(ms);
            }
            point.round_ms.push(median(times));
            bar.inc(1);
        }
    }
    for p in points.iter_mut() {
        p.ms = median(&p.round_ms);
    }
    Ok(())
}

/// Flatness of one configuration: its first layer alone over the two-octave zoom.
fn flatness_of(
    flat: &mut Methods<'_>,
    config: &Config,
    side: u32,
    bar: &indicatif::ProgressBar,
) -> anyhow::Result<f64> {
    let one = Style {
        layers: config.style.layers[..1].to_vec(),
        ..config.style.clone()
    };
    let readings = super::zoom_extents(flat, config.method, &one, &config.settings, side, bar)?;
    let spread = super::Spreads::of(&readings);
    Ok(spread.length.max(spread.width))
}

/// One plot per axis into `dir` (`front-<axis>.png`), from `points`.
pub fn plot(
    points: &[KnobPoint],
    subtitle: &str,
    dir: &Path,
    size: (u32, u32),
) -> anyhow::Result<()> {
    for (name, desc, unit) in AXES {
        let plotted: Vec<super::super::plot::Point<'_>> = points
            .iter()
            .filter_map(|p| {
                p.axis(name).map(|e| super::super::plot::Point {
                    ms: p.ms,
                    error: e,
                    series: &p.method,
                    tag: &p.label,
                })
            })
            .collect();
        if plotted.is_empty() {
            continue;
        }
        let image = super::super::plot::time_against(
            &plotted,
            &format!("Time against {name} (plane, zoom and orbit)"),
            subtitle,
            (desc, unit),
            size,
        )?;
        rptam::output::save_png(&image, &dir.join(format!("front-{name}.png")))?;
    }
    Ok(())
}

/// The knobs table and the fronts as markdown.
pub fn markdown(points: &[KnobPoint]) -> String {
    let f = |x: Option<f64>, d: usize| x.map_or("-".to_string(), |v| format!("{v:.d$}"));
    let mut s = String::from(
        "| configuration | ms/frame | motion coherence | continuity (max/median) | tone error | flatness | vs f64 reference (1/255) |\n|---|---|---|---|---|---|---|\n",
    );
    for p in points {
        s.push_str(&format!(
            "| {} | {:.2} | {} | {} | {} | {} | {} |\n",
            p.label,
            p.ms,
            f(p.axis("motion_coherence"), 3),
            f(p.axis("continuity"), 2),
            f(p.axis("tone_error"), 3),
            f(p.axis("flatness"), 2),
            f(p.axis("reference_error"), 2)
        ));
    }
    s.push_str("\nFront per error axis (nothing beats these in both time and that error; fastest first):\n\n");
    for (axis, labels) in fronts(points) {
        s.push_str(&format!("- {axis}: {}\n", labels.join(", ")));
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    fn point(label: &str, ms: f64, e: f64) -> KnobPoint {
        KnobPoint {
            label: label.into(),
            method: "rptam".into(),
            ms,
            round_ms: vec![ms],
            motion_coherence: e,
            continuity: 1.0,
            tone_error: e,
            flatness: 1.0,
            reference_error: None,
        }
    }

    #[test]
    fn fronts_keep_only_the_unbeaten() {
        let points = [
            point("fast bad", 1.0, 0.5),
            point("slow good", 5.0, 0.1),
            point("beaten", 6.0, 0.2),
            point("middle", 3.0, 0.3),
        ];
        let fronts = fronts(&points);
        let coherence = &fronts.iter().find(|f| f.0 == "motion_coherence").unwrap().1;
        assert_eq!(coherence, &["fast bad", "middle", "slow good"]);
        // No reference error anywhere: an empty front.
        assert!(fronts
            .iter()
            .find(|f| f.0 == "reference_error")
            .unwrap()
            .1
            .is_empty());
    }
}
