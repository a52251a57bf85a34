//! `rptam render`: the main job.

use std::path::PathBuf;

use anyhow::Context as _;
use clap::Args;

use super::GpuArgs;

/// Options of `rptam render`.
#[derive(Args, Debug)]
pub struct RenderArgs {
    /// Where to write the PNG.
    #[arg(long, short, default_value = "rptam.png", value_name = "FILE")]
    out: PathBuf,
    /// Image width in pixels.
    #[arg(long, default_value_t = 800)]
    width: u32,
    /// Image height in pixels.
    #[arg(long, default_value_t = 600)]
    height: u32,
}

pub fn run(gpu: &GpuArgs, args: &RenderArgs) -> anyhow::Result<()> {
    let ctx = gpu.context()?;
    let image = rptam::smoke::render_triangle(&ctx, args.width, args.height, &rptam::smoke::default_triangle())
        .context("rendering failed")?;
    super::check_validation(&ctx)?;
    rptam::output::save_png(&image, &args.out).with_context(|| format!("cannot write {}", args.out.display()))?;
    println!("wrote {} ({}x{}) on {}", args.out.display(), args.width, args.height, ctx.info().name);
    Ok(())
}
