//! Table 1 on the teapot: the baselines, the paper's rows, the camera-relative
//! path and the skip scenes, their ratios and the targets.

use crate::cli::measure::load_average;

use super::sweep::{print_sweep, run_sweep, sweep_configs, write_plot, SWEEP_BASELINES};
use super::timing::{time_baseline, time_hatch, time_hatch_world};
use super::{BenchArgs, RASTER_CPU};
use anyhow::bail;
use glam::DMat4;
use rptam::baseline::{tam::TamDesc, BaselineKind, BaselineRenderer};
use rptam::calibration::Calibration;
use rptam::hatch::{
    layer_mask, shaded_layers, tone_bound, Draw, HatchSettings, Reach, Renderer, ShadingPath,
};
use rptam::mesh::GpuMesh;
use rptam::stroke::StrokeTexture;
use rptam::style::Style;
use rptam::view_mesh::WorldMesh;
use serde::{Deserialize, Serialize};

use crate::cli::GpuArgs;

/// One row of Table 1.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub(super) struct Row {
    pub(super) name: String,
    pub(super) ms: f64,
    /// Median CPU time of lavapipe's rasterizer threads per frame (`None` on other
    /// drivers): unlike `ms`, not inflated by other load on a shared machine.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(super) raster_cpu_ms: Option<f64>,
    pub(super) paper_ms: Option<f64>,
    /// Hatching rows: the layers of the style, and what the timed frames skipped.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(super) layers: Option<RowLayers>,
}

/// The layers of a hatching row.
#[derive(Clone, Copy, Debug, Serialize, Deserialize)]
pub(super) struct RowLayers {
    /// Layers of the style.
    pub(super) style: u32,
    /// Layers shaded (some pixel may reach them).
    pub(super) shaded: u32,
    /// Layers skipped: no pixel's tone reaches them (not shaded, coverage not built).
    pub(super) skipped: u32,
    /// Layers whose coverage the warm-up frame built.
    pub(super) coverage_built: u32,
    /// Drawn paper white by the plain pass (nothing reached).
    pub(super) paper: bool,
}

/// A ratio of two rows, with the paper's value and the target.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub(super) struct Ratio {
    pub(super) name: String,
    /// `None` where a row of it was not run (`--rows`).
    pub(super) measured: Option<f64>,
    pub(super) paper: Option<f64>,
    pub(super) target: Option<Target>,
    /// Whether `measured` meets `target`.
    pub(super) met: Option<bool>,
    /// The same ratio of the rows' rasterizer CPU times (lavapipe only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(super) measured_raster_cpu: Option<f64>,
    /// Whether `measured_raster_cpu` meets `target`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub(super) met_raster_cpu: Option<bool>,
}

/// A target a ratio must meet: `measured op value`.
#[derive(Clone, Copy, Debug, Serialize, Deserialize)]
pub(super) struct Target {
    pub(super) op: TargetOp,
    pub(super) value: f64,
}

#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub(super) enum TargetOp {
    #[serde(rename = ">=")]
    AtLeast,
    #[serde(rename = "<=")]
    AtMost,
}

impl Target {
    const fn at_least(value: f64) -> Option<Self> {
        Some(Self {
            op: TargetOp::AtLeast,
            value,
        })
    }
    const fn at_most(value: f64) -> Option<Self> {
        Some(Self {
            op: TargetOp::AtMost,
            value,
        })
    }
    pub(super) fn met(&self, measured: f64) -> bool {
        match self.op {
            TargetOp::AtLeast => measured >= self.value,
            TargetOp::AtMost => measured <= self.value,
        }
    }
}

impl std::fmt::Display for Target {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let op = match self.op {
            TargetOp::AtLeast => ">=",
            TargetOp::AtMost => "<=",
        };
        write!(f, "{op} {}", self.value)
    }
}

/// The ratios of Table 1: (name, numerator row, denominator row, paper, target).
/// The targets are issue 11's; the paper's values are from its Table 1 (GTX 780).
type RatioSpec = (
    &'static str,
    &'static str,
    &'static str,
    Option<f64>,
    Option<Target>,
);
const RATIOS: [RatioSpec; 10] = [
    (
        "B64/C64",
        "B64",
        "C64",
        Some(16.6 / 1.81),
        Target::at_least(10.0),
    ),
    (
        "C64/TAM",
        "C64",
        "TAM",
        Some(1.81 / 0.28),
        Target::at_most(3.0),
    ),
    ("C64/floor", "C64", "FLOOR", None, Target::at_most(5.0)),
    (
        "C64/C16",
        "C64",
        "C16",
        Some(1.81 / 1.66),
        Target::at_most(1.2),
    ),
    ("C256/C16", "C256", "C16", None, Target::at_most(1.5)),
    (
        "C64 white/floor",
        ROW_WHITE,
        "FLOOR",
        None,
        Target::at_most(1.2),
    ),
    (
        "C64 first layer/one-layer style",
        ROW_FIRST_LAYER,
        ROW_ONE_LAYER,
        None,
        Target::at_most(1.3),
    ),
    (
        "C64 camera-relative/C64 (GPU)",
        ROW_CAMERA_RELATIVE,
        ROW_ALTERNATING,
        None,
        None,
    ),
    (
        "C64 camera-relative whole frame/C64",
        ROW_CAMERA_RELATIVE_FRAME,
        ROW_ALTERNATING,
        None,
        Target::at_most(1.05),
    ),
    // The same target for the part the path adds, without the noise of the pass
    // (the same triangles drawn the same way, at the eye).
    (
        "C64 camera-relative view mesh/C64",
        ROW_VIEW_MESH,
        ROW_ALTERNATING,
        None,
        Target::at_most(0.05),
    ),
];

/// The rows of the skip scenes (issue 11, item 5).
const ROW_WHITE: &str = "C64 white";
const ROW_FIRST_LAYER: &str = "C64 first layer";
const ROW_ONE_LAYER: &str = "C64 one-layer style";

const PAPER: [(&str, f64); 6] = [
    ("DST", 0.54),
    ("TAM", 0.28),
    ("B16", 4.80),
    ("C16", 1.66),
    ("B64", 16.6),
    ("C64", 1.81),
];

/// The rows of Table 1, in order: the baselines, the paper's rows and B256/C256,
/// the camera-relative C64, and the scenes of issue 11's item 5 (a white scene,
/// a scene whose tone reaches only the first layer, and the same scene drawn with a
/// style of that layer alone).
const BASELINE_ROWS: [(&str, BaselineKind); 3] = [
    ("FLOOR", BaselineKind::Floor),
    ("DST", BaselineKind::Dst),
    ("TAM", BaselineKind::Tam),
];
const ROW_CAMERA_RELATIVE: &str = "C64 camera-relative";
/// The C64 frame with the static mesh, timed alternately with the camera-relative
/// one.
const ROW_ALTERNATING: &str = "C64 (alternating with camera-relative)";
/// The camera-relative C64 frame whole: the pass, building and uploading the view
/// mesh.
const ROW_CAMERA_RELATIVE_FRAME: &str = "C64 camera-relative whole frame";
/// What the camera-relative path adds to a frame on the CPU: building and
/// uploading the view mesh (its "rasterizer CPU" column is this thread's CPU time).
const ROW_VIEW_MESH: &str = "C64 camera-relative view mesh";

/// The settings of the first-layer scene: the least ambient term (in steps of
/// 0.02, from 0.5) at which the hatcher's own tone bound lets no pixel of the
/// draw reach beyond the style's first layer (the one whose tone range starts
/// lowest), nor the fill.
fn first_layer_settings(
    style: &Style,
    draw: &Draw,
    settings: &HatchSettings,
) -> anyhow::Result<HatchSettings> {
    let textures = style
        .layers
        .iter()
        .map(|l| StrokeTexture::load(&l.stroke))
        .collect::<Result<Vec<_>, _>>()?;
    let first = 1u32 << shaded_layers(style, layer_mask(style.layers.len()))[0];
    for step in 25..=50 {
        let s = HatchSettings {
            ambient: f64::from(step) * 0.02,
            ..*settings
        };
        let calibration = Calibration::of(style, &textures, &s);
        let reach = Reach::of(style, &calibration, tone_bound(draw, &s));
        if reach.layers == first && !reach.fill {
            return Ok(s);
        }
    }
    bail!("no ambient term in 0.5..=1 keeps the scene's tone within the first layer")
}

pub(super) fn run(
    gpu: &GpuArgs,
    args: &BenchArgs,
    frames: u32,
    (w, h): (u32, u32),
    (sw, sh): (u32, u32),
) -> anyhow::Result<()> {
    let all_names: Vec<&str> = BASELINE_ROWS
        .iter()
        .map(|r| r.0)
        .chain(["B16", "C16", "B64", "C64", "B256", "C256"])
        .chain([
            ROW_CAMERA_RELATIVE,
            ROW_WHITE,
            ROW_FIRST_LAYER,
            ROW_ONE_LAYER,
        ])
        .collect();
    for name in &args.rows {
        if !all_names.contains(&name.as_str()) {
            bail!(
                "invalid --rows {:?}: expected names of Table 1's rows: {}",
                crate::cli::shorten(name),
                all_names.join(", ")
            );
        }
    }
    let selected = |name: &str| args.rows.is_empty() || args.rows.iter().any(|r| r == name);
    let load_before = load_average();
    let ctx = gpu.context()?;
    let tam = if args.quick {
        TamDesc {
            finest: Some(64),
            levels: 2,
            ..TamDesc::default()
        }
    } else {
        TamDesc::default()
    };

    // Table 1 on the teapot.
    let level = if args.quick { 4 } else { args.tessellation };
    let scene = crate::cli::scaling::bench_scene(
        args.model.as_deref(),
        &args.gltf,
        level,
        gpu.budget().limit(),
    )?;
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
    let style16 = Style::cross_hatch(16, 4, 1)?;
    let style64 = Style::cross_hatch(64, 4, 1)?;
    let style256 = Style::cross_hatch(256, 4, 1)?;
    // The first layer alone, and the scenes of the skip rows: a light that leaves
    // tone 0 everywhere, and one that leaves only the first layer reachable.
    let one_layer = Style {
        layers: style64.layers[..1].to_vec(),
        ..style64.clone()
    };
    let white = HatchSettings {
        ambient: 1.0,
        base_color: [1.2; 3],
        ..settings
    };
    let first_layer = first_layer_settings(&style64, &draw, &settings)?;
    let brute = |s: &HatchSettings| HatchSettings {
        path: ShadingPath::BruteForce,
        ..*s
    };
    // (name, style and settings); `None`: the camera-relative C64.
    let hatch_rows: Vec<(&str, Option<(&Style, HatchSettings)>)> = vec![
        ("B16", Some((&style16, brute(&settings)))),
        ("C16", Some((&style16, settings))),
        ("B64", Some((&style64, brute(&settings)))),
        ("C64", Some((&style64, settings))),
        ("B256", Some((&style256, brute(&settings)))),
        ("C256", Some((&style256, settings))),
        (ROW_CAMERA_RELATIVE, None),
        (ROW_WHITE, Some((&style64, white))),
        (ROW_FIRST_LAYER, Some((&style64, first_layer))),
        (ROW_ONE_LAYER, Some((&one_layer, first_layer))),
    ];
    let rows_total = all_names.iter().filter(|n| selected(n)).count()
        + if args.sweep {
            sweep_configs().len() + SWEEP_BASELINES.len()
        } else {
            0
        };
    let bar = indicatif::ProgressBar::new(rows_total as u64 * u64::from(frames + 1)).with_style(
        indicatif::ProgressStyle::with_template("{msg} {bar:40} {pos}/{len} frames, eta {eta}")
            .expect("valid template"),
    );
    bar.set_message("bench");
    // SAFETY: every submission that uses it is waited for (the renderers wait).
    let mut renderer = unsafe { rptam::gpu::Scoped::new(&ctx, Renderer::new(&ctx, w, h)?) };
    // SAFETY: every submission that uses it is waited for (the renderers wait).
    let mut baselines =
        unsafe { rptam::gpu::Scoped::new(&ctx, BaselineRenderer::new(&ctx, w, h, &tam)?) };
    let mut table: Vec<Row> = Vec::new();
    let mut builds = Vec::new();
    let row = |name: &str, ms: f64, raster_cpu_ms: Option<f64>, layers: Option<RowLayers>| Row {
        name: name.to_string(),
        ms,
        raster_cpu_ms,
        paper_ms: PAPER.iter().find(|p| p.0 == name).map(|p| p.1),
        layers,
    };
    for (name, kind) in BASELINE_ROWS {
        if selected(name) {
            let scene = (&draw, &style16, &camera, &settings);
            let (ms, cpu, _) = time_baseline(&ctx, &mut baselines, kind, scene, frames, &bar)?;
            table.push(row(name, ms, cpu, None));
        }
    }
    for (name, what) in hatch_rows {
        if !selected(name) {
            continue;
        }
        let Some((style, s)) = what else {
            // The same C64 frame through the camera-relative path of every model,
            // alternating with the static mesh.
            let world = WorldMesh::of_scene(&scene)?;
            let t = time_hatch_world(
                &ctx,
                &mut renderer,
                &draw,
                &world,
                &style64,
                &camera,
                &settings,
                frames,
                &bar,
            )?;
            table.push(row(ROW_ALTERNATING, t.fixed, t.fixed_raster_cpu, None));
            table.push(row(name, t.relative, t.relative_raster_cpu, None));
            table.push(row(ROW_CAMERA_RELATIVE_FRAME, t.frame, t.frame_cpu, None));
            table.push(row(ROW_VIEW_MESH, t.mesh, t.mesh_cpu, None));
            builds.push((format!("{name}: view mesh build (CPU)"), t.build));
            builds.push((format!("{name}: view mesh upload (CPU)"), t.upload));
            continue;
        };
        let t = time_hatch(&ctx, &mut renderer, &draw, style, &camera, &s, frames, &bar)?;
        if let Some(b) = t.build_ms {
            builds.push((format!("{name} coverage build + compact"), b));
        }
        table.push(row(name, t.ms, t.raster_cpu_ms, Some(t.layers)));
    }
    let ms_of = |name: &str| {
        table
            .iter()
            .find(|r| r.name == name)
            .map_or(f64::NAN, |r| r.ms)
    };
    let floor = ms_of("FLOOR");
    let ratios: Vec<Ratio> = RATIOS
        .iter()
        .map(|&(name, num, den, paper, target)| {
            let measured = Some(ms_of(num) / ms_of(den)).filter(|m| m.is_finite());
            let cpu_of = |name: &str| table.iter().find(|r| r.name == name)?.raster_cpu_ms;
            let measured_raster_cpu = cpu_of(num)
                .zip(cpu_of(den))
                .map(|(a, b)| a / b)
                .filter(|m| m.is_finite());
            Ratio {
                name: name.to_string(),
                measured,
                paper,
                target,
                met: target.zip(measured).map(|(t, m)| t.met(m)),
                measured_raster_cpu,
                met_raster_cpu: target.zip(measured_raster_cpu).map(|(t, m)| t.met(m)),
            }
        })
        .collect();

    // The sweep on the plane.
    let mut sweep = Vec::new();
    if args.sweep {
        sweep = run_sweep(&ctx, (sw, sh), frames, &tam, &bar)?;
    }
    bar.finish_and_clear();
    let fronts = if args.sweep {
        let timing = (frames, args.sweep_rounds);
        Some(crate::cli::coherence::fronts(
            &ctx,
            &args.coherence,
            args.quick,
            timing,
        )?)
    } else {
        None
    };
    crate::cli::check_validation(&ctx)?;
    let load_after = load_average();

    let info = ctx.info();
    let scene_name = match &args.model {
        Some(path) => format!("{}", path.display()),
        None => format!("the teapot (tessellation {level})"),
    };
    println!("Table 1 on {scene_name}, {w}x{h}, 4 layers, median of {frames} frames after one warm-up, on {} ({}: {}, Vulkan {})\n", info.name, info.driver_name, info.driver, info.api_version);
    println!("| row | ms | x floor | rasterizer CPU ms | x floor | layers shaded / skipped | paper ms (GTX 780, 1920x1200) |\n|---|---:|---:|---:|---:|---:|---:|");
    let floor_cpu = table
        .iter()
        .find(|r| r.name == "FLOOR")
        .and_then(|r| r.raster_cpu_ms);
    for r in &table {
        let paper = r.paper_ms.map_or("-".to_string(), |p| format!("{p}"));
        let layers = r.layers.map_or("-".to_string(), |l| {
            format!(
                "{} / {}{}",
                l.shaded,
                l.skipped,
                if l.paper { " (paper white)" } else { "" }
            )
        });
        let (cpu, cpu_floor) = r.raster_cpu_ms.map_or(("-".into(), "-".into()), |c| {
            (
                format!("{c:.2}"),
                floor_cpu.map_or("-".into(), |f| format!("{:.2}", c / f)),
            )
        });
        // "-" where the rows left FLOOR out.
        let x_floor = if floor.is_nan() {
            "-".to_string()
        } else {
            format!("{:.2}", r.ms / floor)
        };
        println!(
            "| {} | {:.2} | {x_floor} | {cpu} | {cpu_floor} | {layers} | {paper} |",
            r.name, r.ms
        );
    }
    for (name, ms) in &builds {
        println!("| {name} | {ms:.2} | | | | | |");
    }
    println!("\n| ratio | measured | rasterizer CPU | paper | target |\n|---|---:|---:|---:|---:|");
    for r in &ratios {
        let paper = r.paper.map_or("-".to_string(), |p| format!("{p:.2}"));
        // Judged on each column that has the ratio.
        let target = r.target.map_or("-".to_string(), |t| {
            let said = |met: Option<bool>| match met {
                Some(true) => "met",
                Some(false) => "not met",
                None => "",
            };
            match (said(r.met), said(r.met_raster_cpu)) {
                ("", "") => format!("{t}"),
                (wall, "") => format!("{t} ({wall})"),
                ("", cpu) => format!("{t} ({RASTER_CPU}: {cpu})"),
                (wall, cpu) => format!("{t} ({wall}; {RASTER_CPU}: {cpu})"),
            }
        });
        let measured = r.measured.map_or("-".to_string(), |m| format!("{m:.2}"));
        let cpu = r
            .measured_raster_cpu
            .map_or("-".to_string(), |m| format!("{m:.2}"));
        println!("| {} | {measured} | {cpu} | {paper} | {target} |", r.name);
    }
    println!(
        "\nScenes: standard ambient {}, base colour {:?}; white: ambient {}, base colour {:?}; first layer: ambient {}",
        settings.ambient, settings.base_color, white.ambient, white.base_color, first_layer.ambient
    );
    if let Some(l) = load_before.zip(load_after) {
        println!(
            "\nLoad average (1, 5, 15 min) before: {:?}, after: {:?}",
            l.0, l.1
        );
    }
    if !sweep.is_empty() {
        print_sweep(&sweep, (sw, sh));
        if let Some(path) = &args.plot {
            let size = args.plot_size.unwrap_or(crate::cli::plot::SIZE);
            write_plot(&sweep, (sw, sh), frames, &info.name, path, size)?;
        }
    }
    if let Some(f) = &fronts {
        println!("\n{}", crate::cli::coherence::fronts_markdown(f));
        if let Some(dir) = &args.fronts_plot {
            let size = args.plot_size.unwrap_or(crate::cli::plot::FRONT_SIZE);
            crate::cli::coherence::plot_fronts(f, dir, size)?;
        }
    }
    if let Some(path) = &args.json {
        let doc = serde_json::json!({
            "device": info.name, "driver": info.driver, "driver_name": info.driver_name,
            "api_version": info.api_version,
            "resolution": [w, h], "frames": frames,
            "scenes": {"standard": {"ambient": settings.ambient, "base_color": settings.base_color},
                       "white": {"ambient": white.ambient, "base_color": white.base_color},
                       "first_layer": {"ambient": first_layer.ambient, "base_color": first_layer.base_color}},
            "load_average": {"before": load_before, "after": load_after},
            "table": table, "coverage_build_ms": builds.iter().map(|(n, m)| serde_json::json!({"name": n, "ms": m})).collect::<Vec<_>>(),
            "ratios": ratios,
            "sweep": sweep, "sweep_resolution": [sw, sh], "fronts": fronts,
        });
        crate::cli::interrupt::write(path, serde_json::to_string_pretty(&doc)?.as_bytes())?;
    }
    Ok(())
}
