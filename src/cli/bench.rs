//! `rptam bench`: the paper's Table 1 on the teapot (DST, TAM, B16, C16, B64, C64,
//! the floor and the coverage build), and a sweep of run time against error on the
//! plane, where the f64 reference exists.

use super::measure::{cpu_ms, load_average, median, parse_size, raster_cpu_ns, thread_cpu_ns};
use std::collections::HashMap;
use std::path::{Path, PathBuf};

use anyhow::{anyhow, bail, Context as _};
use clap::Args;
use glam::DMat4;
use rptam::baseline::{tam::TamDesc, BaselineKind, BaselineRenderer};
use rptam::calibration::Calibration;
use rptam::camera::Camera;
use rptam::coverage::CoverageDesc;
use rptam::gpu::Context;
use rptam::hatch::{
    layer_mask, shaded_layers, tone_bound, Draw, HatchSettings, LodMode, Reach, Renderer,
    ShadingPath,
};
use rptam::mesh::GpuMesh;
use rptam::plane::PlaneView;
use rptam::reference;
use rptam::stroke::StrokeTexture;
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
    /// Draw the --plot of a sweep recorded with --json instead of measuring (no GPU;
    /// a regular file of at most 256 MiB; at most 200 points get a tag).
    #[arg(long, value_name = "FILE", requires = "plot")]
    replot: Option<PathBuf>,
    /// A tiny, fast run of everything (a smoke test of the tool, not a measurement).
    #[arg(long)]
    quick: bool,
    #[command(flatten)]
    cost: super::cost_model::CostArgs,
    #[command(flatten)]
    coherence: super::coherence::CoherenceArgs,
    /// Only these rows of Table 1 (comma-separated names, e.g. FLOOR,C64); the
    /// ratios of rows left out are NaN.
    #[arg(long, value_delimiter = ',', value_name = "NAMES")]
    rows: Vec<String>,
    /// Summarize recorded runs (JSON files of `--json`) instead of measuring: per
    /// driver and resolution, each row's and ratio's min-max over the runs, as
    /// markdown (no GPU; regular files of at most 256 MiB each, times and ratios
    /// finite and at least 0; names escaped for markdown).
    #[arg(long, value_name = "FILE", num_args = 1.., conflicts_with_all = ["replot", "sweep", "json", "plot"])]
    summarize: Vec<PathBuf>,
    /// Table 1 on this glTF 2.0 model (.gltf or .glb; drawn without its base
    /// colour textures) instead of the teapot.
    #[arg(long, value_name = "FILE")]
    model: Option<PathBuf>,
    #[command(flatten)]
    gltf: super::GltfArgs,
    /// Table 1's teapot: quads per patch side (1 to 256; about 64 N^2 triangles).
    #[arg(long, default_value_t = 16, value_name = "N", conflicts_with = "model")]
    tessellation: u32,
    #[command(flatten)]
    scaling: super::scaling::ScalingArgs,
}

/// One row of Table 1.
#[derive(Clone, Debug, Serialize, Deserialize)]
struct Row {
    name: String,
    ms: f64,
    /// Median CPU time of lavapipe's rasterizer threads per frame (`None` on other
    /// drivers): unlike `ms`, not inflated by other load on a shared machine.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    raster_cpu_ms: Option<f64>,
    paper_ms: Option<f64>,
    /// Hatching rows: the layers of the style, and what the timed frames skipped.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    layers: Option<RowLayers>,
}

/// The layers of a hatching row.
#[derive(Clone, Copy, Debug, Serialize, Deserialize)]
struct RowLayers {
    /// Layers of the style.
    style: u32,
    /// Layers shaded (some pixel may reach them).
    shaded: u32,
    /// Layers skipped: no pixel's tone reaches them (not shaded, coverage not built).
    skipped: u32,
    /// Layers whose coverage the warm-up frame built.
    coverage_built: u32,
    /// Drawn paper white by the plain pass (nothing reached).
    paper: bool,
}

/// A ratio of two rows, with the paper's value and the target.
#[derive(Clone, Debug, Serialize, Deserialize)]
struct Ratio {
    name: String,
    /// `None` where a row of it was not run (`--rows`).
    measured: Option<f64>,
    paper: Option<f64>,
    target: Option<Target>,
    /// Whether `measured` meets `target`.
    met: Option<bool>,
    /// The same ratio of the rows' rasterizer CPU times (lavapipe only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    measured_raster_cpu: Option<f64>,
    /// Whether `measured_raster_cpu` meets `target`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    met_raster_cpu: Option<bool>,
}

/// A target a ratio must meet: `measured op value`.
#[derive(Clone, Copy, Debug, Serialize, Deserialize)]
struct Target {
    op: TargetOp,
    value: f64,
}

#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
enum TargetOp {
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
    fn met(&self, measured: f64) -> bool {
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

/// How the summary names the rows and ratios of rasterizer CPU times.
const RASTER_CPU: &str = "rasterizer CPU";

/// The rasterizer CPU time of each frame of a row ([`raster_cpu_ns`]).
#[derive(Default)]
struct RasterCpu(Vec<f64>);

/// Runs one frame (which waits for its GPU work), with its rasterizer CPU time.
fn raster_timed<T>(render: impl FnOnce() -> rptam::Result<T>) -> rptam::Result<(T, Option<f64>)> {
    let before = raster_cpu_ns();
    let frame = render()?;
    Ok((frame, cpu_ms(before, raster_cpu_ns())))
}

impl RasterCpu {
    /// Runs one frame and records its rasterizer CPU time.
    fn frame<T>(&mut self, render: impl FnOnce() -> rptam::Result<T>) -> rptam::Result<T> {
        let (frame, ms) = raster_timed(render)?;
        self.0.extend(ms);
        Ok(frame)
    }

    /// The median, if the driver has rasterizer threads.
    fn median(self) -> Option<f64> {
        (!self.0.is_empty()).then(|| median(self.0))
    }
}

const PAPER: [(&str, f64); 6] = [
    ("DST", 0.54),
    ("TAM", 0.28),
    ("B16", 4.80),
    ("C16", 1.66),
    ("B64", 16.6),
    ("C64", 1.81),
];

/// What one hatching row measured.
struct Timed {
    /// Median GPU time of the hatching pass.
    ms: f64,
    /// Median rasterizer CPU time of a frame.
    raster_cpu_ms: Option<f64>,
    /// The warm-up frame's coverage build and compaction.
    build_ms: Option<f64>,
    image: image::RgbaImage,
    layers: RowLayers,
}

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
) -> anyhow::Result<Timed> {
    let warm = renderer.render(ctx, draw, style, camera, settings)?;
    bar.inc(1);
    let build_ms = warm
        .timings
        .coverage_build_ms
        .zip(warm.timings.coverage_compact_ms)
        .map(|(a, b)| a + b);
    let coverage_built = warm.skips.coverage_layers_built;
    let (mut times, mut cpu) = (Vec::new(), RasterCpu::default());
    let (mut image, mut skips) = (warm.image, warm.skips);
    for _ in 0..frames {
        let f = cpu.frame(|| renderer.render(ctx, draw, style, camera, settings))?;
        times.push(f.timings.hatch_ms);
        (image, skips) = (f.image, f.skips);
        bar.inc(1);
    }
    Ok(Timed {
        ms: median(times),
        raster_cpu_ms: cpu.median(),
        build_ms,
        image,
        layers: RowLayers {
            style: style.layers.len() as u32,
            shaded: skips.layers_shaded,
            skipped: skips.layers_skipped,
            coverage_built,
            paper: skips.paper,
        },
    })
}

/// What [`time_hatch_world`] measured (medians, ms).
struct WorldTimes {
    /// The static draw's hatching pass (GPU).
    fixed: f64,
    /// The camera-relative draw's hatching pass (GPU).
    relative: f64,
    /// Building the view mesh (CPU).
    build: f64,
    /// Uploading it (CPU, waits for the copy).
    upload: f64,
    /// Building and uploading the view mesh (CPU, wall).
    mesh: f64,
    /// The camera-relative frame: its pass, build and upload.
    frame: f64,
    /// Lavapipe's rasterizer threads' CPU time per frame, static and
    /// camera-relative (where the driver has them).
    fixed_raster_cpu: Option<f64>,
    relative_raster_cpu: Option<f64>,
    /// This thread's CPU time building and uploading the view mesh.
    mesh_cpu: Option<f64>,
    /// The camera-relative frame in CPU time: its rasterizer threads' time plus
    /// `mesh_cpu`.
    frame_cpu: Option<f64>,
}

/// The same frame drawn, alternately, with the model's static mesh (`draw`) and
/// through the camera-relative path (the view mesh built and uploaded in each
/// frame, as `Renderer::render_world` does: as if the camera moved in every
/// frame), so that both see the same load.
#[allow(clippy::too_many_arguments)]
fn time_hatch_world(
    ctx: &Context,
    renderer: &mut Renderer,
    draw: &Draw,
    world: &WorldMesh,
    style: &Style,
    camera: &Camera,
    settings: &HatchSettings,
    frames: u32,
    bar: &indicatif::ProgressBar,
) -> anyhow::Result<WorldTimes> {
    renderer.render(ctx, draw, style, camera, settings)?;
    renderer.render_world(ctx, world, None, style, camera, settings)?;
    bar.inc(1);
    let mut t: [Vec<f64>; 6] = Default::default();
    let (mut fixed_raster, mut relative_raster) = (RasterCpu::default(), RasterCpu::default());
    let (mut mesh_cpu, mut frame_cpu) = (Vec::new(), Vec::new());
    for _ in 0..frames {
        let fixed = fixed_raster.frame(|| renderer.render(ctx, draw, style, camera, settings))?;
        let started = std::time::Instant::now();
        let thread_before = thread_cpu_ns();
        let view = world.view_mesh(camera, style, settings.level_limit);
        let built = started.elapsed().as_secs_f64() * 1e3;
        let relative_draw = renderer.upload_view(ctx, &view, None)?;
        let uploaded = started.elapsed().as_secs_f64() * 1e3 - built;
        let thread_ms = cpu_ms(thread_before, thread_cpu_ns());
        let (f, raster_ms) =
            raster_timed(|| renderer.render(ctx, &relative_draw, style, &view.camera, settings))?;
        relative_raster.0.extend(raster_ms);
        let relative = f.timings.hatch_ms;
        mesh_cpu.extend(thread_ms);
        if let Some(cpu) = thread_ms.zip(raster_ms).map(|(t, r)| t + r) {
            frame_cpu.push(cpu);
        }
        for (v, x) in t.iter_mut().zip([
            fixed.timings.hatch_ms,
            relative,
            built,
            uploaded,
            built + uploaded,
            relative + built + uploaded,
        ]) {
            v.push(x);
        }
        bar.inc(1);
    }
    let [fixed, relative, build, upload, mesh, frame] = t.map(median);
    Ok(WorldTimes {
        fixed,
        relative,
        build,
        upload,
        mesh,
        frame,
        fixed_raster_cpu: fixed_raster.median(),
        relative_raster_cpu: relative_raster.median(),
        mesh_cpu: (!mesh_cpu.is_empty()).then(|| median(mesh_cpu)),
        frame_cpu: (!frame_cpu.is_empty()).then(|| median(frame_cpu)),
    })
}

fn time_baseline(
    ctx: &Context,
    renderer: &mut BaselineRenderer,
    kind: BaselineKind,
    scene: (&Draw, &Style, &Camera, &HatchSettings),
    frames: u32,
    bar: &indicatif::ProgressBar,
) -> anyhow::Result<(f64, Option<f64>, image::RgbaImage)> {
    let (draw, style, camera, settings) = scene;
    let mut image = renderer
        .render(ctx, kind, draw, style, camera, settings)?
        .image;
    bar.inc(1);
    let (mut times, mut cpu) = (Vec::new(), RasterCpu::default());
    for _ in 0..frames {
        let f = cpu.frame(|| renderer.render(ctx, kind, draw, style, camera, settings))?;
        times.push(f.ms);
        image = f.image;
        bar.inc(1);
    }
    Ok((median(times), cpu.median(), image))
}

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

pub fn run(gpu: &GpuArgs, args: &BenchArgs) -> anyhow::Result<()> {
    let (frames, (w, h), (sw, sh)) = if args.quick {
        (1, (64, 48), (48, 32))
    } else {
        (args.frames, args.resolution, args.sweep_resolution)
    };
    if let (Some(json), Some(plot)) = (&args.replot, &args.plot) {
        return replot(json, plot);
    }
    if !args.summarize.is_empty() {
        return summarize(&args.summarize);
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
    if args.coherence.requested() {
        return super::coherence::run(gpu, &args.coherence, args.quick, args.json.as_deref());
    }
    if args.scaling.requested() {
        return super::scaling::run(gpu, &args.scaling, frames, (w, h), args.json.as_ref());
    }
    if args.cost.requested() {
        return super::cost_model::run(gpu, &args.cost, frames, args.quick, args.json.as_deref());
    }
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
                super::shorten(name),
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
    let scene = super::scaling::bench_scene(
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
    super::check_validation(&ctx)?;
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
            "device": info.name, "driver": info.driver, "driver_name": info.driver_name,
            "api_version": info.api_version,
            "resolution": [w, h], "frames": frames,
            "scenes": {"standard": {"ambient": settings.ambient, "base_color": settings.base_color},
                       "white": {"ambient": white.ambient, "base_color": white.base_color},
                       "first_layer": {"ambient": first_layer.ambient, "base_color": first_layer.base_color}},
            "load_average": {"before": load_before, "after": load_after},
            "table": table, "coverage_build_ms": builds.iter().map(|(n, m)| serde_json::json!({"name": n, "ms": m})).collect::<Vec<_>>(),
            "ratios": ratios,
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

/// Draws the sweep's plot (`plot::SIZE`) and writes it to `path` as PNG.
fn write_plot(
    sweep: &[SweepPoint],
    (w, h): (u32, u32),
    frames: u32,
    device: &str,
    path: &Path,
) -> anyhow::Result<()> {
    // Built once: a sweep read back may hold any number of points.
    let known = series_and_tag();
    let named = sweep
        .iter()
        .map(|p| {
            known.get(&p.label).ok_or_else(|| {
                anyhow!(
                    "{:?} is not a configuration of this sweep",
                    super::shorten(&p.label)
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

/// The most bytes of a bench JSON file read back (`--summarize`, `--replot`): a
/// run's file is a few kB, a sweep of 320,000 points about 40 MB.
const MAX_BENCH_JSON_BYTES: u64 = 256 << 20;

/// The text of a bench JSON file: a regular file (a FIFO or device is refused
/// before it is opened) of at most [`MAX_BENCH_JSON_BYTES`].
fn read_bench_json(path: &Path) -> anyhow::Result<String> {
    rptam::util::input::read_text(path, MAX_BENCH_JSON_BYTES).with_context(|| {
        format!(
            "reading {} (expected the JSON of `rptam bench --json`, a regular file of at most {MAX_BENCH_JSON_BYTES} bytes)",
            path.display()
        )
    })
}

/// Fails unless `value` (the `what` of `path`) is a finite time or ratio, at
/// least 0.
fn check_measure(path: &Path, what: impl FnOnce() -> String, value: f64) -> anyhow::Result<()> {
    if !(value.is_finite() && value >= 0.0) {
        bail!(
            "{}: {} is {value}: expected a finite number, at least 0",
            path.display(),
            what()
        );
    }
    Ok(())
}

/// `--replot`: the plot of a recorded sweep, without the GPU.
fn replot(json: &Path, plot: &Path) -> anyhow::Result<()> {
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
        let point = || format!("sweep point {:?}", super::shorten(&p.label));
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
    )
}

/// What `--summarize` reads of a `--json` file.
#[derive(Deserialize)]
struct RecordedTable {
    device: String,
    driver: String,
    resolution: (u32, u32),
    table: Vec<Row>,
    ratios: Vec<Ratio>,
}

/// The runs of one driver at one resolution.
struct Group {
    label: String,
    pixels: u64,
    runs: usize,
    /// Per row (or ratio) name, every run's value.
    rows: Values,
    ratios: Values,
}

/// Values by name, in the order the names first came (a name's lookup is a hash,
/// so that reading many rows stays linear).
#[derive(Default)]
struct Values {
    names: Vec<(String, Vec<f64>)>,
    index: std::collections::HashMap<String, usize>,
}

impl Values {
    fn push(&mut self, name: &str, value: f64) {
        match self.index.get(name) {
            Some(&i) => self.names[i].1.push(value),
            None => {
                self.index.insert(name.to_string(), self.names.len());
                self.names.push((name.to_string(), vec![value]));
            }
        }
    }

    fn get(&self, name: &str) -> Option<&Vec<f64>> {
        self.index.get(name).map(|&i| &self.names[i].1)
    }
}

/// `text` for a markdown table cell: the characters markdown gives a meaning
/// (`|` ends the cell) escaped with a backslash, control characters (a newline
/// ends the table) shown as `\u{..}`, and at most [`super::shorten`]'s length.
fn markdown_cell(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in super::shorten(text).chars() {
        match c {
            '\\' | '`' | '*' | '_' | '[' | ']' | '<' | '>' | '|' | '#' | '~' | '!' | '&' => {
                out.push('\\');
                out.push(c);
            }
            c if c.is_control() => out.push_str(&format!("\\u{{{:x}}}", u32::from(c))),
            c => out.push(c),
        }
    }
    out
}

/// "min-max" of `values` (one value alone as itself).
fn min_max(values: &[f64]) -> String {
    let lo = values.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    if values.len() == 1 || lo == hi {
        format!("{lo:.2}")
    } else {
        format!("{lo:.2}-{hi:.2}")
    }
}

/// `--summarize`: the min-max over runs of every row and ratio, a column per driver
/// and resolution (the table BENCHMARKS.md carries), with the targets and whether
/// every run met them.
fn summarize(files: &[PathBuf]) -> anyhow::Result<()> {
    let mut groups: Vec<Group> = Vec::new();
    let mut targets: Vec<(String, Option<Target>)> = Vec::new();
    let mut target_names = std::collections::HashSet::new();
    for path in files {
        let text = read_bench_json(path)?;
        let doc: RecordedTable = serde_json::from_str(&text).with_context(|| {
            format!("{} is not the JSON of `rptam bench --json`", path.display())
        })?;
        for r in &doc.table {
            let row = || format!("row {:?}", super::shorten(&r.name));
            check_measure(path, || format!("the ms of {}", row()), r.ms)?;
            if let Some(c) = r.raster_cpu_ms {
                check_measure(path, || format!("the raster_cpu_ms of {}", row()), c)?;
            }
        }
        for r in &doc.ratios {
            let ratio = || format!("ratio {:?}", super::shorten(&r.name));
            for (field, value) in [
                ("measured", r.measured),
                ("measured_raster_cpu", r.measured_raster_cpu),
            ] {
                if let Some(v) = value {
                    check_measure(path, || format!("the {field} of {}", ratio()), v)?;
                }
            }
        }
        let (w, h) = doc.resolution;
        let (device, driver) = (markdown_cell(&doc.device), markdown_cell(&doc.driver));
        // lavapipe's device name adds nothing to its driver's.
        let label = if doc.device.starts_with("llvmpipe") {
            format!("{driver}, {w}x{h}")
        } else {
            format!("{device} ({driver}), {w}x{h}")
        };
        let g = match groups.iter().position(|g| g.label == label) {
            Some(i) => &mut groups[i],
            None => {
                groups.push(Group {
                    label,
                    pixels: u64::from(w) * u64::from(h),
                    runs: 0,
                    rows: Values::default(),
                    ratios: Values::default(),
                });
                groups.last_mut().expect("just pushed")
            }
        };
        g.runs += 1;
        for r in &doc.table {
            g.rows.push(&r.name, r.ms);
        }
        // The rasterizer CPU times follow the GPU times, as rows of their own.
        for r in &doc.table {
            if let Some(c) = r.raster_cpu_ms {
                g.rows.push(&format!("{} ({RASTER_CPU})", r.name), c);
            }
        }
        for r in &doc.ratios {
            if let Some(m) = r.measured {
                g.ratios.push(&r.name, m);
            }
            if target_names.insert(r.name.clone()) {
                targets.push((r.name.clone(), r.target));
                targets.push((format!("{} ({RASTER_CPU})", r.name), r.target));
            }
        }
        for r in &doc.ratios {
            if let Some(m) = r.measured_raster_cpu {
                g.ratios.push(&format!("{} ({RASTER_CPU})", r.name), m);
            }
        }
    }
    // By resolution, then driver.
    groups.sort_by(|a, b| {
        let pixels = |g: &Group| g.pixels;
        pixels(a)
            .cmp(&pixels(b))
            .then_with(|| a.label.cmp(&b.label))
    });
    let header = |first: &str, extra: &str| {
        let mut line = format!("| {first} |");
        let mut rule = "|---|".to_string();
        for g in &groups {
            line += &format!(
                " {} ({} run{}) |",
                g.label,
                g.runs,
                if g.runs == 1 { "" } else { "s" }
            );
            rule += "---:|";
        }
        if !extra.is_empty() {
            line += &format!(" {extra} |");
            rule += "---:|";
        }
        println!("{line}\n{rule}");
    };
    let cell = |values: Option<&Vec<f64>>| values.map_or("-".to_string(), |v| min_max(v));
    let mut row_names: Vec<&str> = Vec::new();
    let mut seen = std::collections::HashSet::new();
    for g in &groups {
        for (n, _) in &g.rows.names {
            if seen.insert(n.as_str()) {
                row_names.push(n);
            }
        }
    }
    println!("Table 1 on the teapot, ms (min-max over the runs)\n");
    header("row", "");
    for name in row_names {
        let mut line = format!("| {} |", markdown_cell(name));
        for g in &groups {
            line += &format!(" {} |", cell(g.rows.get(name)));
        }
        println!("{line}");
    }
    println!("\nRatios (min-max over the runs; \"met\": in every run)\n");
    header("ratio", "target");
    for (name, target) in &targets {
        let mut line = format!("| {} |", markdown_cell(name));
        for g in &groups {
            let values = g.ratios.get(name);
            let met = match (target, values) {
                (Some(t), Some(v)) => {
                    if v.iter().all(|&x| t.met(x)) {
                        " (met)"
                    } else {
                        " (not met)"
                    }
                }
                _ => "",
            };
            line += &format!(" {}{met} |", cell(values));
        }
        line += &format!(" {} |", target.map_or("-".to_string(), |t| t.to_string()));
        println!("{line}");
    }
    Ok(())
}
