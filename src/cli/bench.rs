//! `rptam bench`: the paper's Table 1 on the teapot (DST, TAM, B16, C16, B64, C64,
//! the floor and the coverage build), and a sweep of run time against error on the
//! plane, where the f64 reference exists.

use std::collections::HashMap;
use std::path::PathBuf;

use anyhow::bail;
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
use serde::Serialize;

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
    /// A tiny, fast run of everything (a smoke test of the tool, not a measurement).
    #[arg(long)]
    quick: bool,
}

fn parse_size(s: &str) -> Result<(u32, u32), String> {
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

/// One configuration of the sweep.
#[derive(Clone, Debug, Serialize)]
struct SweepPoint {
    label: String,
    ms: f64,
    /// Mean absolute error against the f64 reference, /255.
    error_vs_reference: f64,
    /// Largest difference from brute force with the same seeds, /255.
    max_diff_vs_brute_force: Option<u8>,
}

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
    };
    let camera = scene.camera(w, h, 0.0, 0.0, 0.0);
    let settings = HatchSettings {
        base_color: scene.base_color,
        light_dir: [0.2, -1.0, 1.2],
        ambient: 0.25,
        ..HatchSettings::default()
    };
    let rows_total = 9 + if args.sweep { 16 } else { 0 };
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
            super::interrupt::save_png(&plot::scatter(&pts, 720, 480), path)?;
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
    };
    // SAFETY: every submission that uses it is waited for (the renderers wait).
    let mut renderer = unsafe { rptam::gpu::Scoped::new(ctx, Renderer::new(ctx, w, h)?) };
    let base = HatchSettings {
        lod: LodMode::Analytic,
        ..HatchSettings::default()
    };
    let cov = |resolution, list_words| CoverageDesc {
        resolution,
        list_words,
    };
    let default = CoverageDesc::default();
    let configs: Vec<(String, u64, HatchSettings)> = vec![
        (
            "B16".into(),
            16,
            HatchSettings {
                path: ShadingPath::BruteForce,
                ..base
            },
        ),
        ("C16".into(), 16, base),
        (
            "B64".into(),
            64,
            HatchSettings {
                path: ShadingPath::BruteForce,
                ..base
            },
        ),
        ("C64".into(), 64, base),
        (
            "B256".into(),
            256,
            HatchSettings {
                path: ShadingPath::BruteForce,
                ..base
            },
        ),
        ("C256".into(), 256, base),
        (
            "C64, coverage 16x16".into(),
            64,
            HatchSettings {
                coverage: cov(16, default.list_words),
                ..base
            },
        ),
        (
            "C64, coverage 32x32".into(),
            64,
            HatchSettings {
                coverage: cov(32, default.list_words),
                ..base
            },
        ),
        (
            "C64, coverage 64x64".into(),
            64,
            HatchSettings {
                coverage: cov(64, default.list_words),
                ..base
            },
        ),
        (
            "C64, coverage 256x256".into(),
            64,
            HatchSettings {
                coverage: cov(256, default.list_words),
                ..base
            },
        ),
        (
            "C64, lists of 2 IDs".into(),
            64,
            HatchSettings {
                coverage: cov(default.resolution, 2),
                ..base
            },
        ),
        (
            "C64, lists of 6 IDs".into(),
            64,
            HatchSettings {
                coverage: cov(default.resolution, 4),
                ..base
            },
        ),
        (
            "C64, derivative LOD".into(),
            64,
            HatchSettings {
                lod: LodMode::Derivatives,
                ..base
            },
        ),
        (
            "C256, lists of 30 IDs".into(),
            256,
            HatchSettings {
                coverage: cov(default.resolution, 16),
                ..base
            },
        ),
    ];
    let mut references: HashMap<u64, reference::ReferenceImage> = HashMap::new();
    let mut brute: HashMap<u64, image::RgbaImage> = HashMap::new();
    let mut points = Vec::new();
    for (label, n, settings) in &configs {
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
            label: label.clone(),
            ms,
            error_vs_reference: cmp.mean_abs,
            max_diff_vs_brute_force: diff,
        });
    }
    // SAFETY: every submission that uses it is waited for (the renderers wait).
    let mut baselines =
        unsafe { rptam::gpu::Scoped::new(ctx, BaselineRenderer::new(ctx, w, h, tam)?) };
    let style = Style::cross_hatch(64, 4, 1)?;
    for kind in [BaselineKind::Tam, BaselineKind::Dst] {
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
            label: format!("{kind:?} (a different look: error vs the C64 reference)"),
            ms,
            error_vs_reference: cmp.mean_abs,
            max_diff_vs_brute_force: None,
        });
    }
    Ok(points)
}
