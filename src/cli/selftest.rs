//! `rptam selftest`: is the Vulkan setup usable?

use anyhow::{bail, Context as _};
use clap::Args;
use rptam::smoke;

use super::GpuArgs;

/// Options of `rptam selftest`.
#[derive(Args, Debug)]
pub struct SelftestArgs {
    /// Print the result as JSON instead of text.
    #[arg(long)]
    json: bool,
}

pub fn run(gpu: &GpuArgs, args: &SelftestArgs) -> anyhow::Result<()> {
    let ctx = gpu.context()?;
    let (w, h) = (64, 48);
    let params = smoke::default_triangle();
    let image =
        smoke::render_triangle(&ctx, w, h, &params).context("triangle smoke test failed to run")?;
    let expected_inside = params.color.map(|c| (c * 255.0).round() as u8);
    let mut wrong_pixels = 0u32;
    for (x, y, p) in image.enumerate_pixels() {
        let want = match smoke::triangle_coverage(&params, w, h, x, y, 1.0) {
            Some(true) => expected_inside,
            Some(false) => [255; 4],
            None => continue,
        };
        wrong_pixels += u32::from(p.0 != want);
    }
    let values: Vec<u32> = (0..4096u32)
        .map(|i| i.wrapping_mul(2_654_435_761) >> 7)
        .collect();
    let words =
        smoke::run_atomic_or(&ctx, &values, 97).context("atomic OR smoke test failed to run")?;
    let wrong_words = words
        .iter()
        .zip(smoke::atomic_or_reference(&values, 97))
        .filter(|(a, b)| **a != *b)
        .count();
    super::check_validation(&ctx)?;
    let info = ctx.info();
    if args.json {
        let doc = serde_json::json!({
            "device": info.name, "driver": info.driver,
            "triangle_wrong_pixels": wrong_pixels, "atomic_or_wrong_words": wrong_words,
        });
        println!("{}", serde_json::to_string_pretty(&doc)?);
    } else {
        println!("device: {} ({})", info.name, info.driver);
        println!("triangle: {wrong_pixels} wrong pixels of {}", w * h);
        println!("atomic OR: {wrong_words} wrong words of 97");
    }
    if wrong_pixels > 0 || wrong_words > 0 {
        bail!("the device produced wrong results");
    }
    Ok(())
}
