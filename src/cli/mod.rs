//! Command-line interface: one module per subcommand.

mod bench;
mod coherence;
mod cost_model;
mod coverage;
mod frames;
pub mod interrupt;
mod measure;
mod plot;
mod render;
mod scaling;
mod seeds;
mod selftest;
mod tone;
mod view;

use std::path::{Path, PathBuf};

use anyhow::{bail, Context as _};
use clap::builder::{PossibleValuesParser, TypedValueParser};
use clap::{Args, Parser, Subcommand};
use rptam::gpu::{Context, ContextDesc};
use rptam::names::{self, Named};

/// rptam: real-time procedural hatching with Recursive Procedural Tonal Art Maps,
/// rendered headless on Vulkan (lavapipe or any Vulkan 1.3 GPU).
#[derive(Parser, Debug)]
#[command(version, about, long_about = None, propagate_version = true)]
pub struct Cli {
    #[command(flatten)]
    gpu: GpuArgs,
    #[command(subcommand)]
    command: Command,
}

/// Options shared by every subcommand that uses the GPU.
#[derive(Args, Debug)]
struct GpuArgs {
    /// Use the first Vulkan device whose name contains this text (case-insensitive).
    /// Default: $RPTAM_DEVICE, else the first device that meets the requirements.
    #[arg(long, global = true, value_name = "NAME")]
    device: Option<String>,
    /// Run with the Khronos validation layer and synchronization validation, and
    /// fail if it reports anything. Default: on if $RPTAM_VALIDATION=1.
    #[arg(long, global = true)]
    validation: bool,
    /// The most memory one job may need, in bytes with an optional suffix K, M, G
    /// or T (powers of 1024), 64M to 1024T; default 8G. Lowered to the process's
    /// RLIMIT_AS and RLIMIT_DATA (less 1 GiB for the Vulkan driver) and to the
    /// system's available memory. Work whose memory is known from the arguments
    /// (image and animation sizes, the cost model's images) is refused at once
    /// when it needs more. A glTF model's load is held to the smaller of this and
    /// 2 GiB, counted from the file's sizes before anything is read.
    #[arg(long, global = true, value_name = "BYTES", value_parser = rptam::util::budget::parse_bytes)]
    memory_limit: Option<u64>,
}

/// How glTF models are loaded (`render --model`, `view`).
#[derive(Args, Debug)]
struct GltfArgs {
    /// glTF: where the stroke UVs come from. auto: TEXCOORD_0 where a primitive has
    /// it and it is usable, automatic box charts (per face, from its normal, in
    /// model units) where it has none or where more than 1% of its area has UVs
    /// degenerate or stretched beyond 16:1; always: box charts for every primitive,
    /// for models whose UVs are a texture atlas rather than a parameterization
    /// meant for strokes.
    #[arg(long, value_parser = choice::<rptam::model::Charts>(), default_value_t = rptam::model::Charts::Auto)]
    charts: rptam::model::Charts,
    /// Retired: primitives without TEXCOORD_0 get automatic charts by default now.
    /// Accepted (with a note) so that old command lines keep working.
    #[arg(long, hide = true)]
    fallback_uv: bool,
    /// glTF: let buffer URIs name files outside the model's folder (absolute paths,
    /// `..`, symbolic links that leave it); refused by default.
    #[arg(long)]
    allow_outside_uris: bool,
}

impl GltfArgs {
    /// The loader's options (with a note on stderr for the retired --fallback-uv);
    /// `memory_limit` is the process's budget (`--memory-limit`): the loader checks
    /// its counted sizes against the smaller of it and the loader's own default
    /// cap ([`rptam::model::gltf_load::DEFAULT_MEMORY_LIMIT`], 2 GiB) before it
    /// allocates.
    fn load_options(&self, memory_limit: u64) -> rptam::model::LoadOptions {
        if self.fallback_uv {
            eprintln!(
                "note: --fallback-uv is retired and has no effect: primitives without \
                 TEXCOORD_0 get automatic box charts by default (--charts always forces them)"
            );
        }
        rptam::model::LoadOptions {
            charts: self.charts,
            allow_outside_folder: self.allow_outside_uris,
            memory_limit: memory_limit.min(rptam::model::gltf_load::DEFAULT_MEMORY_LIMIT),
        }
    }
}

/// The line that says a scene's UVs are (partly) automatic charts, if they are.
fn charts_note(scene: &rptam::scene::Scene) -> Option<String> {
    (scene.charted_primitives > 0).then(|| {
        format!(
            "automatic box charts for {} of {} primitives (no TEXCOORD_0, UVs stretched beyond 16:1, or --charts always)",
            scene.charted_primitives, scene.triangle_primitives
        )
    })
}

impl GpuArgs {
    /// The context description these options (and the environment) give.
    fn desc(&self) -> anyhow::Result<ContextDesc> {
        let var = rptam::gpu::context::VALIDATION_ENV;
        match std::env::var(var).as_deref() {
            Ok("" | "0" | "1") | Err(std::env::VarError::NotPresent) => {}
            Ok(v) => bail!("invalid ${var} {v:?}: expected 1 (on) or 0 (off)"),
            Err(std::env::VarError::NotUnicode(v)) => {
                bail!("invalid ${var} {v:?}: expected 1 (on) or 0 (off)")
            }
        }
        let mut desc = ContextDesc::from_env();
        desc.validation |= self.validation;
        if self.device.is_some() {
            desc.device.clone_from(&self.device);
        }
        Ok(desc)
    }

    /// The memory budget of this process (see `--memory-limit`).
    fn budget(&self) -> rptam::util::budget::MemoryBudget {
        rptam::util::budget::MemoryBudget::for_process(self.memory_limit)
    }

    /// Creates the context these options describe.
    fn context(&self) -> anyhow::Result<Context> {
        Context::new(&self.desc()?).context("cannot set up Vulkan")
    }
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Render the teapot (default), a glTF model or the analytic plane to a PNG, or
    /// a zoom animation to a GIF (the main job).
    Render(render::RenderArgs),
    /// Check the Vulkan setup: draw a triangle and run an atomic-OR kernel, and
    /// compare both with their exact CPU expectation.
    Selftest(selftest::SelftestArgs),
    /// Benchmark: the paper's Table 1 on the teapot (DST, TAM, B16, C16, B64, C64,
    /// floor, coverage build) and, with --sweep, run time against error on the plane
    /// with a Pareto plot; with --cost-model, ns per pixel, layer, candidate seed and
    /// textured hit of the coverage path instead; markdown on stdout, JSON with --json.
    Bench(bench::BenchArgs),
    /// Build the coverage textures (which seeds touch each texel of seed space) on
    /// the GPU and report list lengths, memory and build time; heat map and JSON.
    Coverage(coverage::CoverageArgs),
    /// Open an interactive window: orbit and zoom the teapot or a glTF model (from
    /// 2^-24 to 2^40 without losing precision: each frame's mesh is built
    /// relative to the camera in f64), switch presets, layers, seeds, fading,
    /// calibrated or raw tones and brute force vs coverage with keys; the title
    /// shows each pass's GPU time.
    View(view::ViewArgs),
    /// Tone reproduction: render the plane at constant target tones from 0 to 1 and
    /// measure the mean ink, per preset, fading mode and tone curve (calibrated or
    /// raw), at several level-of-detail fractions and tilts; table, JSON and plot.
    Tone(tone::ToneArgs),
    /// Build the self-similar seed sets (quaternary de Bruijn sequences), print
    /// them with their quality scores, and optionally write JSON or a figure.
    Seeds(seeds::SeedsArgs),
}

/// Runs the parsed command line.
pub fn run(cli: &Cli) -> anyhow::Result<()> {
    match &cli.command {
        Command::Render(args) => render::run(&cli.gpu, args),
        Command::Selftest(args) => selftest::run(&cli.gpu, args),
        Command::Seeds(args) => seeds::run(args),
        Command::Coverage(args) => coverage::run(&cli.gpu, args),
        Command::View(args) => view::run(&cli.gpu, args),
        Command::Bench(args) => bench::run(&cli.gpu, args),
        Command::Tone(args) => tone::run(&cli.gpu, args),
    }
}

/// Fails if validation (when on) reported anything.
fn check_validation(ctx: &Context) -> anyhow::Result<()> {
    ctx.check_validation()
        .context("the validation layer reported problems")
}

/// The value parser of an option that takes one of the library's named values:
/// `--help` lists the names, and the value is read with [`names::parse`].
fn choice<T: Named + Send + Sync>() -> impl TypedValueParser<Value = T> {
    PossibleValuesParser::new(T::ALL.iter().map(|v| v.name())).try_map(|s| names::parse::<T>(&s))
}

/// Reads a finite number (clap value parser): NaN and infinities are refused.
fn finite(s: &str) -> Result<f64, String> {
    s.trim()
        .parse::<f64>()
        .ok()
        .filter(|v| v.is_finite())
        .ok_or(format!("{s:?} is not a finite number"))
}

/// Fails unless `lo <= value <= hi`, naming the option and the range.
fn check_range<T: PartialOrd + std::fmt::Display>(
    option: &str,
    value: T,
    lo: T,
    hi: T,
    unit: &str,
) -> anyhow::Result<()> {
    if !(lo <= value && value <= hi) {
        bail!("invalid {option} {value}: expected {lo} to {hi}{unit}");
    }
    Ok(())
}

/// Longest user string quoted whole in a message, in characters.
const QUOTE_CHARS: usize = 80;

/// A user string for a message: whole up to [`QUOTE_CHARS`] characters, else its
/// first ones, "..." and its length in bytes, so that a 100 kB argument does not
/// fill the terminal.
fn shorten(s: &str) -> String {
    match s.char_indices().nth(QUOTE_CHARS) {
        None => s.to_string(),
        Some((end, _)) => format!("{}... ({} bytes)", &s[..end], s.len()),
    }
}

/// Largest image or window side, in pixels (also Vulkan's guaranteed minimum of
/// `maxImageDimension2D` on desktop GPUs).
const MAX_SIDE: u32 = 16384;

/// Checks an output before any work: its name ends in `.EXT` (rptam writes that
/// format only; a character device such as /dev/null is written in place whatever
/// its name), and `rptam::output::check` accepts it (its folder exists, it is not
/// a FIFO, ...). `ext` is `None` for outputs of any name (JSON).
fn check_output(option: &str, path: &Path, ext: Option<&str>) -> anyhow::Result<()> {
    if let Some(ext) = ext {
        let has = path
            .extension()
            .and_then(|e| e.to_str())
            .is_some_and(|e| e.eq_ignore_ascii_case(ext));
        if !has && !rptam::output::is_device(path) {
            bail!(
                "invalid {option} {}: expected a .{ext} name (this output is written as {} only)",
                path.display(),
                ext.to_uppercase()
            );
        }
    }
    rptam::output::check(path).with_context(|| option.to_string())
}

/// The file an output path names, for comparing outputs: the real folder and the
/// file name (the path as given when its folder does not exist).
fn output_identity(path: &Path) -> PathBuf {
    let file = std::fs::canonicalize(path).ok();
    file.or_else(|| {
        let dir = match path.parent() {
            Some(p) if !p.as_os_str().is_empty() => p,
            _ => Path::new("."),
        };
        Some(std::fs::canonicalize(dir).ok()?.join(path.file_name()?))
    })
    .unwrap_or_else(|| path.to_path_buf())
}

/// Fails if two of the outputs are the same file (one would overwrite the other).
fn check_distinct(outputs: &[(&str, &Path)]) -> anyhow::Result<()> {
    for (i, (a, pa)) in outputs.iter().enumerate() {
        for (b, pb) in &outputs[i + 1..] {
            if !rptam::output::is_device(pa) && output_identity(pa) == output_identity(pb) {
                bail!(
                    "{a} and {b} both name {}: expected different files",
                    pa.display()
                );
            }
        }
    }
    Ok(())
}
