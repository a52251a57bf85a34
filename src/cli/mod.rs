//! Command-line interface: one module per subcommand.

mod bench;
mod coverage;
mod plot;
mod render;
mod seeds;
mod selftest;
mod view;

use anyhow::Context as _;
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
}

impl GpuArgs {
    /// Creates the context these options describe.
    fn context(&self) -> anyhow::Result<Context> {
        let mut desc = ContextDesc::from_env();
        desc.validation |= self.validation;
        if self.device.is_some() {
            desc.device.clone_from(&self.device);
        }
        Context::new(&desc).context("cannot set up Vulkan")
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
    /// with a Pareto plot; markdown on stdout, JSON with --json.
    Bench(bench::BenchArgs),
    /// Build the coverage textures (which seeds touch each texel of seed space) on
    /// the GPU and report list lengths, memory and build time; heat map and JSON.
    Coverage(coverage::CoverageArgs),
    /// Open an interactive window: orbit and zoom (without limit) the teapot or a
    /// glTF model, switch presets, layers, seeds, fading and brute force vs
    /// coverage with keys; the title shows each pass's GPU time.
    View(view::ViewArgs),
    /// Build the self-similar seed sets (quaternary de Bruijn sequences), print
    /// them with their quality scores, and optionally write JSON or a figure.
    Seeds(seeds::SeedsArgs),
}

/// Runs the parsed command line.
pub fn run(cli: Cli) -> anyhow::Result<()> {
    match &cli.command {
        Command::Render(args) => render::run(&cli.gpu, args),
        Command::Selftest(args) => selftest::run(&cli.gpu, args),
        Command::Seeds(args) => seeds::run(args),
        Command::Coverage(args) => coverage::run(&cli.gpu, args),
        Command::View(args) => view::run(&cli.gpu, args),
        Command::Bench(args) => bench::run(&cli.gpu, args),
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
