//! `rptam bench`: the paper's Table 1 on the teapot (DST, TAM, B16, C16, B64, C64,
//! the floor and the coverage build), and a sweep of run time against error on the
//! plane, where the f64 reference exists.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use anyhow::{anyhow, bail, Context as _};
use clap::Args;
use glam::DMat4;
use rptam::baseline::{tam::TamDesc, BaselineKind, BaselineRenderer};
use rptam::camera::Camera;
use rptam::coverage::CoverageDesc;
use rptam::gpu::Context;
use rptam::hatch::{Draw, HatchSettings, LodMode, Renderer, ShadingPath};
use rptam::mesh::GpuMesh;
use rptam::plane::PlaneView;
use rptam::reference;
use rptam::scene::{Scene, SceneSource};
use rptam::style::Style;
use rptam::view_mesh::WorldMesh;
use serde::{Deserialize, Serialize};

use super::{plot, GpuArgs};

/// Options of `rptam bench`.
#[derive(Args, Debug)]
pub struct BenchArgs {
    /// Image size of the Table 1 rows (the paper used 1920x1200).
    #[arg(long, default_value = "640x400", value_parser = parse_size, value_name = "WxH")]
    resolution: (u32, u32),
    /// Timed frames per row (after one warm-up frame); the median is reported (1 to
    /// 1000).
    #[arg(long, default_value_t = 5)]
    frames: u32,
    /// Also sweep run time against error on the plane (seeds, coverage resolution,
    /// list size, level of detail, baselines).
    #[arg(long)]
    sweep: bool,
    /// Image size of the sweep.
    #[arg(long, default_value = "320x200", value_parser = parse_size, value_name = "WxH")]
    sweep_resolution: (u32, u32),
    /// Write all results as JSON here.
    #[arg(long, value_name = "FILE")]
    json: Option<PathBuf>,
    /// Write the sweep's time-against-error plot (PNG) here.
    #[arg(long, value_name = "FILE")]
    plot: Option<PathBuf>,
    /// Draw the --plot of a sweep recorded with --json instead of measuring (no GPU).
    #[arg(long, value_name = "FILE", requires = "plot")]
    replot: Option<PathBuf>,
    /// A tiny, fast run of everything (a smoke test of the tool, not a measurement).
    #[arg(long)]
    quick: bool,
    #[command(flatten)]
    cost: super::cost_model::CostArgs,
}

pub(super) fn parse_size(s: &str) -> Result<(u32, u32), String> {
    let (w, h) = s
        .split_once('x')
        .ok_or_else(|| format!("{s:?} is not WIDTHxHEIGHT"))?;
    let p = |t: &str| {
        t.parse::<u32>()
            .ok()
            .filter(|&v| (1..=16384).contains(&v))
            .ok_or(format!("{t:?} is not a size in 1..=16384"))
    };
    Ok((p(w)?, p(h)?))
}

/// One row of Table 1.
#[derive(Clone, Debug, Serialize)]
struct Row {
    name: String,
    ms: f64,
    paper_ms: Option<f64>,
}

/// One configuration of the sweep, measured.
#[derive(Clone, Debug, Serialize, Deserialize)]
struct SweepPoint {
    label: String,
    ms: f64,
    /// Mean absolute error against the f64 reference, /255.
    error_vs_reference: f64,
    /// Largest difference from brute force with the same seeds, /255.
    max_diff_vs_brute_force: Option<u8>,
}

/// One configuration of the sweep, to measure.
struct SweepConfig {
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

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

const PAPER: [(&str, f64); 6] = [
    ("DST", 0.54),
    ("TAM", 0.28),
    ("B16", 4.80),
    ("C16", 1.66),
    ("B64", 16.6),
    ("C64", 1.81),
];

#[allow(clippy::too_many_arguments)]
fn time_hatch(
    ctx: &Context,
    renderer: &mut Renderer,
    draw: &Draw,
    style: &Style,
    camera: &Camera,
    settings: &HatchSettings,
    frames: u32,
    bar: &indicatif::ProgressBar,
) -> anyhow::Result<(f64, Option<f64>, image::RgbaImage)> {
    let warm = renderer.render(ctx, draw, style, camera, settings)?;
    let build = warm
        .timings
        .coverage_build_ms
        .zip(warm.timings.coverage_compact_ms)
        .map(|(a, b)| a + b);
    let mut times = Vec::new();
    let mut image = warm.image;
    for _ in 0..frames {
        let f = renderer.render(ctx, draw, style, camera, settings)?;
        times.push(f.timings.hatch_ms);
        image = f.image;
    }
    bar.inc(1);
    Ok((median(times), build, image))
}

/// [`time_hatch`] through the camera-relative path (`Renderer::render_world`),
/// which builds and uploads the frame's view mesh each frame: the median GPU time
/// of the hatching pass and the median CPU time of building the view mesh.
#[allow(clippy::too_many_arguments)]
fn time_hatch_world(
    ctx: &Context,
    renderer: &mut Renderer,
    world: &WorldMesh,
    style: &Style,
    camera: &Camera,
    settings: &HatchSettings,
    frames: u32,
    bar: &indicatif::ProgressBar,
) -> anyhow::Result<(f64, f64)> {
    renderer.render_world(ctx, world, None, style, camera, settings)?;
    let (mut gpu, mut cpu) = (Vec::new(), Vec::new());
    for _ in 0..frames {
        let started = std::time::Instant::now();
        let view = world.view_mesh(camera, style, settings.level_limit);
        cpu.push(started.elapsed().as_secs_f64() * 1e3);
        drop(view);
        let (f, _) = renderer.render_world(ctx, world, None, style, camera, settings)?;
        gpu.push(f.timings.hatch_ms);
    }
    bar.inc(1);
    Ok((median(gpu), median(cpu)))
}

fn time_baseline(
    ctx: &Context,
    renderer: &mut BaselineRenderer,
    kind: BaselineKind,
    scene: (&Draw, &Style, &Camera, &HatchSettings),
    frames: u32,
    bar: &indicatif::ProgressBar,
) -> anyhow::Result<(f64, image::RgbaImage)> {
    let (draw, style, camera, settings) = scene;
    let mut image = renderer
        .render(ctx, kind, draw, style, camera, settings)?
        .image;
    let mut times = Vec::new();
    for _ in 0..frames {
        let f = renderer.render(ctx, kind, draw, style, camera, settings)?;
        times.push(f.ms);
        image = f.image;
    }
    bar.inc(1);
    Ok((median(times), image))
}

pub fn run(gpu: &GpuArgs, args: &BenchArgs) -> anyhow::Result<()> {
    let (frames, (w, h), (sw, sh)) = if args.quick {
        (1, (64, 48), (48, 32))
    } else {
        (args.frames, args.resolution, args.sweep_resolution)
    };
    if let (Some(json), Some(plot)) = (&args.replot, &args.plot) {
        return replot(json, plot);
    }
    super::check_range("--frames", args.frames, 1, 1000, "")?;
    if args.plot.is_some() && !args.sweep {
        bail!("--plot needs --sweep");
    }
    if let Some(path) = &args.plot {
        super::check_output("--plot", path, Some("png"))?;
    }
    if let Some(path) = &args.json {
        super::check_output("--json", path, None)?;
    }
    if let (Some(a), Some(b)) = (&args.plot, &args.json) {
        super::check_distinct(&[("--plot", a), ("--json", b)])?;
    }
    if args.cost.requested() {
        return super::cost_model::run(gpu, &args.cost, frames, args.quick, args.json.as_deref());
    }
    let ctx = gpu.context()?;
    let tam = if args.quick {
        TamDesc {
            finest: 64,
            levels: 2,
            ..TamDesc::default()
        }
    } else {
        TamDesc::default()
    };

    // Table 1 on the teapot.
    let scene = Scene::load(&SceneSource::Teapot {
        level: if args.quick { 4 } else { 16 },
    })?;
    // SAFETY: every submission that uses it is waited for (the renderers wait).
    let mesh = unsafe { rptam::gpu::Scoped::new(&ctx, GpuMesh::new(&ctx, &scene.mesh, "teapot")?) };
    let draw = Draw {
        mesh: mesh.io(),
        model: DMat4::IDENTITY,
        uv_origin: [0.0, 0.0],
        material: None,
    };
    let camera = scene.camera(w, h, 0.0, 0.0, 0.0);
    let settings = HatchSettings {
        base_color: scene.base_color,
        light_dir: [0.2, -1.0, 1.2],
        ambient: 0.25,
        ..HatchSettings::default()
    };
    let rows_total = 10 + if args.sweep { 16 } else { 0 };
    let bar = indicatif::ProgressBar::new(rows_total).with_style(
        indicatif::ProgressStyle::with_template("{msg} {bar:40} {pos}/{len}, eta {eta}")
            .expect("valid template"),
    );
    bar.set_message("bench");
    // SAFETY: every submission that uses it is waited for (the renderers wait).
    let mut renderer = unsafe { rptam::gpu::Scoped::new(&ctx, Renderer::new(&ctx, w, h)?) };
    // SAFETY: every submission that uses it is waited for (the renderers wait).
    let mut baselines =
        unsafe { rptam::gpu::Scoped::new(&ctx, BaselineRenderer::new(&ctx, w, h, &tam)?) };
    let style16 = Style::cross_hatch(16, 4, 1)?;
    let style64 = Style::cross_hatch(64, 4, 1)?;
    let mut rows = Vec::new();
    let mut builds = Vec::new();
    for kind in [BaselineKind::Floor, BaselineKind::Dst, BaselineKind::Tam] {
        let (ms, _) = time_baseline(
            &ctx,
            &mut baselines,
            kind,
            (&draw, &style16, &camera, &settings),
            frames,
            &bar,
        )?;
        rows.push((format!("{kind:?}").to_uppercase(), ms));
    }
    for (style, n) in [(&style16, 16), (&style64, 64)] {
        for path in [ShadingPath::BruteForce, ShadingPath::Coverage] {
            let s = HatchSettings { path, ..settings };
            let (ms, build, _) =
                time_hatch(&ctx, &mut renderer, &draw, style, &camera, &s, frames, &bar)?;
            let name = format!(
                "{}{n}",
                if path == ShadingPath::BruteForce {
                    "B"
                } else {
                    "C"
                }
            );
            if let Some(b) = build {
                builds.push((format!("{name} coverage build + compact"), b));
            }
            rows.push((name, ms));
        }
    }
    bar.inc(2);
    // The same C64 frame through the camera-relative path of every model.
    let world = WorldMesh::new(&scene.mesh, DMat4::IDENTITY)?;
    let (relative_ms, view_mesh_ms) = time_hatch_world(
        &ctx,
        &mut renderer,
        &world,
        &style64,
        &camera,
        &settings,
        frames,
        &bar,
    )?;
    rows.push(("C64 camera-relative".to_string(), relative_ms));
    builds.push((
        "C64 camera-relative: view mesh (CPU)".to_string(),
        view_mesh_ms,
    ));
    let ms_of = |name: &str| {
        rows.iter()
            .find(|(n, _)| n == name)
            .map_or(f64::NAN, |r| r.1)
    };
    let floor = ms_of("FLOOR");
    let table: Vec<Row> = rows
        .iter()
        .map(|(name, ms)| Row {
            name: name.clone(),
            ms: *ms,
            paper_ms: PAPER.iter().find(|p| p.0 == name).map(|p| p.1),
        })
        .collect();
    let ratios = [
        ("B64/C64", ms_of("B64") / ms_of("C64"), 16.6 / 1.81),
        ("C64/TAM", ms_of("C64") / ms_of("TAM"), 1.81 / 0.28),
        ("C64/floor", ms_of("C64") / floor, f64::NAN),
        ("C64/C16", ms_of("C64") / ms_of("C16"), 1.81 / 1.66),
        (
            "C64 camera-relative/C64",
            ms_of("C64 camera-relative") / ms_of("C64"),
            f64::NAN,
        ),
    ];

    // The sweep on the plane.
    let mut sweep = Vec::new();
    if args.sweep {
        sweep = run_sweep(&ctx, (sw, sh), frames, &tam, &bar)?;
    }
    bar.finish_and_clear();
    super::check_validation(&ctx)?;

    let info = ctx.info();
    println!("Table 1 on the teapot, {w}x{h}, 4 layers, median of {frames} frames after one warm-up, on {} ({})\n", info.name, info.driver);
    println!("| row | ms | x floor | paper ms (GTX 780, 1920x1200) |\n|---|---:|---:|---:|");
    for r in &table {
        let paper = r.paper_ms.map_or("-".to_string(), |p| format!("{p}"));
        println!(
            "| {} | {:.2} | {:.2} | {paper} |",
            r.name,
            r.ms,
            r.ms / floor
        );
    }
    for (name, ms) in &builds {
        println!("| {name} | {ms:.2} | | |");
    }
    println!("\n| ratio | measured | paper |\n|---|---:|---:|");
    for (name, ours, paper) in ratios {
        let paper = if paper.is_nan() {
            "-".to_string()
        } else {
            format!("{paper:.2}")
        };
        println!("| {name} | {ours:.2} | {paper} |");
    }
    if !sweep.is_empty() {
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
        if let Some(path) = &args.plot {
            write_plot(&sweep, (sw, sh), frames, &info.name, path)?;
        }
    }
    if let Some(path) = &args.json {
        let doc = serde_json::json!({
            "device": info.name, "driver": info.driver, "resolution": [w, h], "frames": frames,
            "table": table, "coverage_build_ms": builds.iter().map(|(n, m)| serde_json::json!({"name": n, "ms": m})).collect::<Vec<_>>(),
            "ratios": ratios.iter().map(|(n, o, p)| serde_json::json!({"name": n, "measured": o, "paper": if p.is_nan() { None } else { Some(p) }})).collect::<Vec<_>>(),
            "sweep": sweep, "sweep_resolution": [sw, sh],
        });
        super::interrupt::write(path, serde_json::to_string_pretty(&doc)?.as_bytes())?;
    }
    Ok(())
}

fn run_sweep(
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
        let (ms, _, image) = time_hatch(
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
        let (ms, image) = time_baseline(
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

/// The sweep's settings where a configuration names no other.
fn sweep_base() -> HatchSettings {
    HatchSettings {
        lod: LodMode::Analytic,
        ..HatchSettings::default()
    }
}

/// The sweep's configurations, in order (the baselines follow them).
fn sweep_configs() -> Vec<SweepConfig> {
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
const SWEEP_BASELINES: [BaselineKind; 2] = [BaselineKind::Tam, BaselineKind::Dst];

fn baseline_label(kind: BaselineKind) -> String {
    format!("{kind:?} (a different look: error vs the C64 reference)")
}

/// The series and the tag of the sweep point labelled `label`, for the plot.
fn series_and_tag(label: &str) -> Option<(&'static str, String)> {
    sweep_configs()
        .into_iter()
        .find(|c| c.label == label)
        .map(|c| (c.series, c.tag))
        .or_else(|| {
            SWEEP_BASELINES
                .into_iter()
                .find(|&k| baseline_label(k) == label)
                .map(|k| (SERIES_BASELINES, format!("{k:?}").to_uppercase()))
        })
}

/// Draws the sweep's plot (`plot::SIZE`) and writes it to `path` as PNG.
fn write_plot(
    sweep: &[SweepPoint],
    (w, h): (u32, u32),
    frames: u32,
    device: &str,
    path: &Path,
) -> anyhow::Result<()> {
    let named = sweep
        .iter()
        .map(|p| {
            series_and_tag(&p.label)
                .ok_or_else(|| anyhow!("{:?} is not a configuration of this sweep", p.label))
        })
        .collect::<anyhow::Result<Vec<_>>>()?;
    let points: Vec<plot::Point<'_>> = sweep
        .iter()
        .zip(&named)
        .map(|(p, (series, tag))| plot::Point {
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
        plot::SIZE,
    )?;
    super::interrupt::save_png(&image, path)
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
fn replot(json: &Path, plot: &Path) -> anyhow::Result<()> {
    let text =
        std::fs::read_to_string(json).with_context(|| format!("reading {}", json.display()))?;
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
    write_plot(
        &doc.sweep,
        doc.sweep_resolution,
        doc.frames,
        &doc.device,
        plot,
    )
}
