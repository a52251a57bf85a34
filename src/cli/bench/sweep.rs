//! `bench --sweep`: run time against error on the plane, where the f64 reference
//! exists, and its plot (`--plot`, `--replot`).

use std::collections::HashMap;
use std::path::Path;

use super::timing::{time_baseline, time_hatch, Timed};
use super::{check_measure, read_bench_json};
use anyhow::{anyhow, bail, Context as _};
use glam::DMat4;
use rptam::baseline::{tam::TamDesc, BaselineKind, BaselineRenderer};
use rptam::coverage::CoverageDesc;
use rptam::gpu::Context;
use rptam::hatch::{Draw, HatchSettings, LodMode, Renderer, ShadingPath};
use rptam::mesh::GpuMesh;
use rptam::plane::PlaneView;
use rptam::reference;
use rptam::style::Style;
use serde::{Deserialize, Serialize};

use crate::cli::coherence::{self, knobs, KnobsReport};
use crate::cli::plot;

/// One configuration of the sweep, measured.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub(super) struct SweepPoint {
    label: String,
    ms: f64,
    /// Mean absolute error against the f64 reference, /255.
    error_vs_reference: f64,
    /// Largest difference from brute force with the same seeds, /255.
    max_diff_vs_brute_force: Option<u8>,
}

/// One configuration of the sweep, to measure.
pub(super) struct SweepConfig {
    label: String,
    tag: String,
    series: &'static str,
    seeds: u64,
    settings: HatchSettings,
}

// The series of the sweep: what each group of configurations varies.
const SERIES_BRUTE: &str = "brute force, 16 / 64 / 256 seeds";
const SERIES_COVERAGE: &str = "coverage, 16 / 64 / 256 seeds";
const SERIES_RESOLUTION: &str = "C64, coverage resolution 16² - 256²";
const SERIES_LISTS: &str = "coverage list size (IDs per list)";
const SERIES_LOD: &str = "C64, derivative level of detail";
const SERIES_BASELINES: &str = "TAM, DST (error vs the C64 reference)";

pub(super) fn run_sweep(
    ctx: &Context,
    (w, h): (u32, u32),
    frames: u32,
    tam: &TamDesc,
    bar: &indicatif::ProgressBar,
) -> anyhow::Result<Vec<SweepPoint>> {
    let view = PlaneView {
        tilt_deg: 50.0,
        ..PlaneView::default()
    };
    let camera = view.camera(w, h);
    // SAFETY: every submission that uses it is waited for (the renderers wait).
    let mesh = unsafe { rptam::gpu::Scoped::new(ctx, GpuMesh::new(ctx, &view.mesh(), "plane")?) };
    let draw = Draw {
        mesh: mesh.io(),
        model: DMat4::IDENTITY,
        uv_origin: view.uv_origin(),
        material: None,
    };
    // SAFETY: every submission that uses it is waited for (the renderers wait).
    let mut renderer = unsafe { rptam::gpu::Scoped::new(ctx, Renderer::new(ctx, w, h)?) };
    let base = sweep_base();
    let configs = sweep_configs();
    let mut references: HashMap<u64, reference::ReferenceImage> = HashMap::new();
    let mut brute: HashMap<u64, image::RgbaImage> = HashMap::new();
    let mut points = Vec::new();
    for config in &configs {
        let (n, settings) = (&config.seeds, &config.settings);
        let style = Style::cross_hatch(*n, 4, 1)?;
        let Timed { ms, image, .. } = time_hatch(
            ctx,
            &mut renderer,
            &draw,
            &style,
            &camera,
            settings,
            frames,
            bar,
        )?;
        if !references.contains_key(n) {
            let textures = renderer.stroke_textures().to_vec();
            references.insert(
                *n,
                reference::render_plane(&view, &style, &textures, &base, w, h),
            );
        }
        let cmp = reference::compare(&image, &references[n]);
        let diff = match settings.path {
            ShadingPath::BruteForce => {
                brute.insert(*n, image);
                None
            }
            // Brute force ran with the analytic level of detail.
            ShadingPath::Coverage if settings.lod == base.lod => {
                brute.get(n).map(|b| reference::max_difference(b, &image))
            }
            ShadingPath::Coverage => None,
        };
        points.push(SweepPoint {
            label: config.label.clone(),
            ms,
            error_vs_reference: cmp.mean_abs,
            max_diff_vs_brute_force: diff,
        });
    }
    // SAFETY: every submission that uses it is waited for (the renderers wait).
    let mut baselines =
        unsafe { rptam::gpu::Scoped::new(ctx, BaselineRenderer::new(ctx, w, h, tam)?) };
    let style = Style::cross_hatch(64, 4, 1)?;
    for kind in SWEEP_BASELINES {
        let (ms, _, image) = time_baseline(
            ctx,
            &mut baselines,
            kind,
            (&draw, &style, &camera, &base),
            frames,
            bar,
        )?;
        let cmp = reference::compare(&image, &references[&64]);
        points.push(SweepPoint {
            label: baseline_label(kind),
            ms,
            error_vs_reference: cmp.mean_abs,
            max_diff_vs_brute_force: None,
        });
    }
    Ok(points)
}

/// Prints the sweep's table, the configurations on the Pareto front marked.
pub(super) fn print_sweep(sweep: &[SweepPoint], (sw, sh): (u32, u32)) {
    println!("\nRun time against error on the plane, {sw}x{sh}, tilt 50, 4 layers (error: mean |GPU - f64 reference|, /255)\n");
    println!("| # | configuration | ms | error vs reference | max diff vs brute force |\n|---:|---|---:|---:|---:|");
    let pts: Vec<(f64, f64)> = sweep.iter().map(|p| (p.ms, p.error_vs_reference)).collect();
    let front = plot::pareto_front(&pts);
    for (i, p) in sweep.iter().enumerate() {
        let star = if front.contains(&i) { " (Pareto)" } else { "" };
        let diff = p
            .max_diff_vs_brute_force
            .map_or("-".into(), |d| d.to_string());
        println!(
            "| {} | {}{star} | {:.2} | {:.3} | {diff} |",
            i + 1,
            p.label,
            p.ms,
            p.error_vs_reference
        );
    }
}

/// The sweep's settings where a configuration names no other.
fn sweep_base() -> HatchSettings {
    HatchSettings {
        lod: LodMode::Analytic,
        ..HatchSettings::default()
    }
}

/// The sweep's configurations, in order (the baselines follow them).
pub(super) fn sweep_configs() -> Vec<SweepConfig> {
    let base = sweep_base();
    let cov = |resolution, list_words| CoverageDesc {
        resolution,
        list_words,
    };
    let default = CoverageDesc::default();
    let brute_force = HatchSettings {
        path: ShadingPath::BruteForce,
        ..base
    };
    let with_coverage = |resolution, list_words| HatchSettings {
        coverage: cov(resolution, list_words),
        ..base
    };
    let c = |label: &str, tag: &str, series, seeds, settings| SweepConfig {
        label: label.into(),
        tag: tag.into(),
        series,
        seeds,
        settings,
    };
    vec![
        c("B16", "B16", SERIES_BRUTE, 16, brute_force),
        c("C16", "C16", SERIES_COVERAGE, 16, base),
        c("B64", "B64", SERIES_BRUTE, 64, brute_force),
        c("C64", "C64", SERIES_COVERAGE, 64, base),
        c("B256", "B256", SERIES_BRUTE, 256, brute_force),
        c("C256", "C256", SERIES_COVERAGE, 256, base),
        c(
            "C64, coverage 16x16",
            "16²",
            SERIES_RESOLUTION,
            64,
            with_coverage(16, default.list_words),
        ),
        c(
            "C64, coverage 32x32",
            "32²",
            SERIES_RESOLUTION,
            64,
            with_coverage(32, default.list_words),
        ),
        c(
            "C64, coverage 64x64",
            "64²",
            SERIES_RESOLUTION,
            64,
            with_coverage(64, default.list_words),
        ),
        c(
            "C64, coverage 256x256",
            "256²",
            SERIES_RESOLUTION,
            64,
            with_coverage(256, default.list_words),
        ),
        c(
            "C64, lists of 2 IDs",
            "C64 2 IDs",
            SERIES_LISTS,
            64,
            with_coverage(default.resolution, 2),
        ),
        c(
            "C64, lists of 6 IDs",
            "C64 6 IDs",
            SERIES_LISTS,
            64,
            with_coverage(default.resolution, 4),
        ),
        c(
            "C64, derivative LOD",
            "C64 deriv.",
            SERIES_LOD,
            64,
            HatchSettings {
                lod: LodMode::Derivatives,
                ..base
            },
        ),
        c(
            "C256, lists of 30 IDs",
            "C256 30 IDs",
            SERIES_LISTS,
            256,
            with_coverage(default.resolution, 16),
        ),
    ]
}

/// The baselines at the end of the sweep.
pub(super) const SWEEP_BASELINES: [BaselineKind; 2] = [BaselineKind::Tam, BaselineKind::Dst];

fn baseline_label(kind: BaselineKind) -> String {
    format!("{kind:?} (a different look: error vs the C64 reference)")
}

/// The series and the tag of the sweep point labelled `label`, for the plot.
fn series_and_tag() -> std::collections::HashMap<String, (&'static str, String)> {
    let mut known = std::collections::HashMap::new();
    for k in SWEEP_BASELINES {
        known.insert(
            baseline_label(k),
            (SERIES_BASELINES, format!("{k:?}").to_uppercase()),
        );
    }
    // The configurations win over a baseline of the same label, as before.
    for c in sweep_configs() {
        known.insert(c.label, (c.series, c.tag));
    }
    known
}

/// Draws the sweep's plot, `size` pixels, and writes it to `path` as PNG.
pub(super) fn write_plot(
    sweep: &[SweepPoint],
    (w, h): (u32, u32),
    frames: u32,
    device: &str,
    path: &Path,
    size: (u32, u32),
) -> anyhow::Result<()> {
    // Built once: a sweep read back may hold any number of points.
    let known = series_and_tag();
    let named = sweep
        .iter()
        .map(|p| {
            known.get(&p.label).ok_or_else(|| {
                anyhow!(
                    "{:?} is not a configuration of this sweep",
                    crate::cli::shorten(&p.label)
                )
            })
        })
        .collect::<anyhow::Result<Vec<_>>>()?;
    let points: Vec<plot::Point<'_>> = sweep
        .iter()
        .zip(&named)
        .map(|(p, &(series, ref tag))| plot::Point {
            ms: p.ms,
            error: p.error_vs_reference,
            series,
            tag,
        })
        .collect();
    let image = plot::time_against_error(
        &points,
        "GPU time against error (rptam bench --sweep)",
        &format!(
            "plane, {w}x{h}, tilt 50°, 4 layers, median of {frames} frame{}; {device}",
            if frames == 1 { "" } else { "s" },
        ),
        size,
    )?;
    crate::cli::interrupt::save_png(&image, path)
}

/// What `--replot` reads of a `--json` file.
#[derive(Deserialize)]
struct Recorded {
    device: String,
    frames: u32,
    sweep: Vec<SweepPoint>,
    sweep_resolution: (u32, u32),
}

/// `--replot`: the plot of a recorded sweep, without the GPU.
pub(super) fn replot(json: &Path, plot: &Path, size: (u32, u32)) -> anyhow::Result<()> {
    let text = read_bench_json(json)?;
    let doc: Recorded = serde_json::from_str(&text).with_context(|| {
        format!(
            "{} is not the JSON of `rptam bench --sweep --json`",
            json.display()
        )
    })?;
    if doc.sweep.is_empty() {
        bail!(
            "{} holds no sweep (it was written without --sweep)",
            json.display()
        );
    }
    for p in &doc.sweep {
        let point = || format!("sweep point {:?}", crate::cli::shorten(&p.label));
        check_measure(json, || format!("the ms of {}", point()), p.ms)?;
        check_measure(
            json,
            || format!("the error_vs_reference of {}", point()),
            p.error_vs_reference,
        )?;
    }
    write_plot(
        &doc.sweep,
        doc.sweep_resolution,
        doc.frames,
        &doc.device,
        plot,
        size,
    )
}

/// Fails unless `dir` (of --fronts-plot) is an existing folder.
pub(super) fn check_folder(dir: &Path) -> anyhow::Result<()> {
    if !dir.is_dir() {
        bail!(
            "invalid --fronts-plot {}: expected an existing folder",
            dir.display()
        );
    }
    Ok(())
}

/// What `--replot --fronts-plot` reads of a `--json` file.
#[derive(Deserialize)]
struct RecordedFronts {
    #[serde(default)]
    fronts: Option<KnobsReport>,
}

/// `--replot --fronts-plot`: the fronts' plots of a recorded sweep, without the GPU.
pub(super) fn replot_fronts(json: &Path, dir: &Path, size: (u32, u32)) -> anyhow::Result<()> {
    check_folder(dir)?;
    let text = read_bench_json(json)?;
    let doc: RecordedFronts = serde_json::from_str(&text).with_context(|| {
        format!(
            "{} is not the JSON of `rptam bench --sweep --json`",
            json.display()
        )
    })?;
    let Some(fronts) = doc.fronts else {
        bail!(
            "{} holds no fronts (it was written without --sweep)",
            json.display()
        );
    };
    for p in &fronts.points {
        // NaN (written as null) is no figure; the rest must be finite and >= 0.
        let point = || format!("fronts point {:?}", crate::cli::shorten(&p.label));
        check_measure(json, || format!("the ms of {}", point()), p.ms)?;
        for (axis, _, _) in knobs::AXES {
            if let Some(v) = p.axis(axis) {
                check_measure(json, || format!("the {axis} of {}", point()), v)?;
            }
        }
    }
    coherence::plot_fronts(&fronts, dir, size)?;
    println!("wrote the fronts' plots into {}", dir.display());
    Ok(())
}
