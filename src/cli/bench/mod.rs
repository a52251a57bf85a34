//! `rptam bench`: the paper's Table 1 on the teapot (DST, TAM, B16, C16, B64, C64,
//! the floor and the coverage build), and a sweep of run time against error on the
//! plane, where the f64 reference exists. The modes: [`table`] (Table 1),
//! [`sweep`] (the sweep and its plot), [`summary`] (`--summarize`), with the timing
//! of one row in [`timing`]; `--coherence`, `--scaling` and `--cost-model` are
//! modules of their own.

mod summary;
mod sweep;
mod table;
mod timing;

use super::measure::parse_size;
use std::path::{Path, PathBuf};

use anyhow::{bail, Context as _};
use clap::Args;

use super::GpuArgs;

/// Options of `rptam bench`.
#[derive(Args, Debug)]
#[command(group(clap::ArgGroup::new("plot_or_fronts").args(["plot", "fronts_plot"]).multiple(true)))]
#[command(group(clap::ArgGroup::new("coherence_or_sweep").args(["coherence", "sweep"]).multiple(true)))]
pub struct BenchArgs {
    /// Image size of the Table 1 rows (the paper used 1920x1200).
    #[arg(long, default_value = "640x400", value_parser = parse_size, value_name = "WxH")]
    resolution: (u32, u32),
    /// Timed frames per row (after one warm-up frame); the median is reported (1 to
    /// 1000).
    #[arg(long, default_value_t = 5)]
    frames: u32,
    /// Also measure run time against error on the plane: the sweep of the error
    /// against the f64 reference (seeds, coverage resolution, list size, level of
    /// detail, baselines), then the fronts: every knob that trades error for time
    /// (seeds, layers, coverage resolution and list size, candidate caps, saturation
    /// stops, level of detail, fading), TAM and DST, each on every error axis
    /// (motion coherence, continuity, tone error, flatness, reference error; sizes
    /// from --coherence-resolution, --coherence-steps, --flatness-size, the style
    /// from --coherence-style), timed in --sweep-rounds rounds of --frames frames
    /// that alternate over the configurations.
    #[arg(long)]
    sweep: bool,
    /// Timing rounds of the fronts (1 to 50), alternating over the configurations;
    /// each configuration's time is the median of its rounds' medians.
    #[arg(long, default_value_t = 3, value_name = "N")]
    sweep_rounds: u32,
    /// Write the fronts' plots, one per error axis (front-AXIS.png), into this
    /// existing folder (with --sweep, or with --replot).
    #[arg(long, value_name = "DIR")]
    fronts_plot: Option<PathBuf>,
    /// Image size of the sweep.
    #[arg(long, default_value = "320x200", value_parser = parse_size, value_name = "WxH")]
    sweep_resolution: (u32, u32),
    /// Write all results as JSON here.
    #[arg(long, value_name = "FILE")]
    json: Option<PathBuf>,
    /// Write the sweep's time-against-error plot (PNG) here.
    #[arg(long, value_name = "FILE")]
    plot: Option<PathBuf>,
    /// Size of the --plot image and of each --fronts-plot image, with --sweep or
    /// --replot (64x48 to 4096x4096; default 1000x600 for --plot, 1000x620 for
    /// each front). Every element is drawn at any size; below 1000x600 the text
    /// shrinks with the plot (a thumbnail), and below about 640x400 titles,
    /// legend and labels crowd each other.
    #[arg(long, value_parser = parse_size, value_name = "WxH", requires = "plot_or_fronts")]
    plot_size: Option<(u32, u32)>,
    /// Draw the --plot (and the --fronts-plot) of a sweep recorded with --json
    /// instead of measuring (no GPU; a regular file of at most 256 MiB; at most 200
    /// points get a tag).
    #[arg(long, value_name = "FILE", requires = "plot_or_fronts")]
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
    #[arg(long, value_name = "FILE", num_args = 1.., conflicts_with_all = ["replot", "sweep", "json", "plot", "fronts_plot"])]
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

/// How the summary names the rows and ratios of rasterizer CPU times.
const RASTER_CPU: &str = "rasterizer CPU";

pub fn run(gpu: &GpuArgs, args: &BenchArgs) -> anyhow::Result<()> {
    let (frames, (w, h), (sw, sh)) = if args.quick {
        (1, (64, 48), (48, 32))
    } else {
        (args.frames, args.resolution, args.sweep_resolution)
    };
    if let Some((w, h)) = args.plot_size {
        let (lo, hi) = (super::plot::MIN_SIZE, super::plot::MAX_SIZE);
        if !(lo.0..=hi.0).contains(&w) || !(lo.1..=hi.1).contains(&h) {
            bail!(
                "invalid --plot-size {w}x{h}: expected {}x{} to {}x{} (each side within those)",
                lo.0,
                lo.1,
                hi.0,
                hi.1
            );
        }
    }
    if let Some(json) = &args.replot {
        if let Some(plot) = &args.plot {
            sweep::replot(json, plot, args.plot_size.unwrap_or(super::plot::SIZE))?;
        }
        if let Some(dir) = &args.fronts_plot {
            sweep::replot_fronts(json, dir, args.plot_size.unwrap_or(super::plot::FRONT_SIZE))?;
        }
        return Ok(());
    }
    if !args.summarize.is_empty() {
        return summary::summarize(&args.summarize);
    }
    super::check_range("--frames", args.frames, 1, 1000, "")?;
    super::check_range("--sweep-rounds", args.sweep_rounds, 1, 50, "")?;
    if args.plot.is_some() && !args.sweep {
        bail!("--plot needs --sweep");
    }
    if let Some(dir) = &args.fronts_plot {
        if !args.sweep {
            bail!("--fronts-plot needs --sweep (or --replot)");
        }
        sweep::check_folder(dir)?;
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
    table::run(gpu, args, frames, (w, h), (sw, sh))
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
