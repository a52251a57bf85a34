//! `rptam coverage`: build the coverage textures of a style and report on them.

use std::path::PathBuf;

use anyhow::Context as _;
use clap::Args;
use rptam::coverage::{self, CoverageDesc, CoveragePlan, GpuCoverage, LayerStats};
use rptam::style::Style;

use super::measure::median;
use super::GpuArgs;

/// Options of `rptam coverage`.
#[derive(Args, Debug)]
pub struct CoverageArgs {
    /// Seeds per layer (4, 16, 64, 256 or 1024).
    #[arg(long, default_value_t = 64, value_name = "N")]
    seeds: u64,
    /// Number of hatching layers (1 to 8).
    #[arg(long, default_value_t = 4, value_name = "L")]
    layers: u32,
    /// Coverage texels per side (a power of two, 8 to 1024).
    #[arg(long, default_value_t = CoverageDesc::default().resolution, value_name = "R")]
    resolution: u32,
    /// Words per texel of the ID lists: one count word plus two 16-bit IDs per word.
    #[arg(long, default_value_t = CoverageDesc::default().list_words, value_name = "W")]
    list_words: u32,
    /// Seed of the seed-set selection.
    #[arg(long, default_value_t = 1)]
    rng_seed: u64,
    /// Build this many times and report the median GPU time (1 to 1000).
    #[arg(long, default_value_t = 5)]
    repeat: u32,
    /// Write a heat map of list lengths (one panel per layer) to this PNG.
    #[arg(long, value_name = "FILE")]
    png: Option<PathBuf>,
    /// Write the lists and statistics as JSON (format "rptam-coverage" version 1,
    /// documented in docs/coverage.md).
    #[arg(long, value_name = "FILE")]
    json: Option<PathBuf>,
    /// Print the statistics as JSON on stdout instead of a table.
    #[arg(long)]
    json_stats: bool,
}

pub fn run(gpu: &GpuArgs, args: &CoverageArgs) -> anyhow::Result<()> {
    super::check_range("--repeat", args.repeat, 1, 1000, "")?;
    super::check_range("--layers", args.layers, 1, rptam::layout::MAX_LAYERS, "")?;
    if let Some(path) = &args.png {
        super::check_output("--png", path, Some("png"))?;
    }
    if let Some(path) = &args.json {
        super::check_output("--json", path, None)?;
    }
    if let (Some(a), Some(b)) = (&args.png, &args.json) {
        super::check_distinct(&[("--png", a), ("--json", b)])?;
    }
    let style =
        Style::cross_hatch(args.seeds, args.layers, args.rng_seed).context("invalid style")?;
    let desc = CoverageDesc {
        resolution: args.resolution,
        list_words: args.list_words,
    };
    let plan = CoveragePlan::new(&style, &desc).context("invalid coverage parameters")?;
    let ctx = gpu.context()?;
    let mut runs: Vec<GpuCoverage> = Vec::new();
    for _ in 0..args.repeat {
        runs.push(
            coverage::build_on_gpu(&ctx, plan.clone()).context("building the coverage failed")?,
        );
    }
    super::check_validation(&ctx)?;
    let build_ms = median(runs.iter().map(|r| r.build_ms).collect::<Vec<_>>());
    let compact_ms = median(runs.iter().map(|r| r.compact_ms).collect::<Vec<_>>());
    let result = runs.pop().expect("at least one run");
    let stats: Vec<LayerStats> = result
        .data
        .stats
        .iter()
        .map(|s| LayerStats::from_raw(s, desc.resolution))
        .collect();
    let summary = serde_json::json!({
        "device": ctx.info().name, "driver": ctx.info().driver,
        "seeds": args.seeds, "layers": args.layers, "resolution": desc.resolution,
        "list_capacity": desc.list_capacity(), "memory_bytes": plan.memory_bytes(),
        "build_ms": build_ms, "compact_ms": compact_ms, "per_layer": stats,
    });
    if args.json_stats {
        println!("{}", serde_json::to_string_pretty(&summary)?);
    } else {
        println!(
            "coverage {r}x{r}, {} layers x {} seeds, lists of {} IDs, {:.1} KiB, build {build_ms:.3} ms + compact {compact_ms:.3} ms (median of {}) on {}",
            args.layers,
            args.seeds,
            desc.list_capacity(),
            plan.memory_bytes() as f64 / 1024.0,
            args.repeat,
            ctx.info().name,
            r = desc.resolution
        );
        println!("| layer | angle | mean IDs | max IDs | empty texels | overflow texels |");
        println!("|---|---|---|---|---|---|");
        for (l, (s, layer)) in stats.iter().zip(&style.layers).enumerate() {
            println!(
                "| {l} | {} | {:.2} | {} | {} | {} |",
                layer.angle_deg, s.mean_ids, s.max_ids, s.empty_texels, s.overflow_texels
            );
        }
    }
    if let Some(path) = &args.png {
        let image = heat_map(&plan, &result);
        super::interrupt::save_png(&image, path)?;
    }
    if let Some(path) = &args.json {
        let texels = (desc.resolution * desc.resolution) as usize;
        let layers: Vec<_> = (0..plan.layers.len())
            .map(|l| {
                let lists: Vec<Vec<u32>> = (0..texels)
                    .map(|t| coverage::texel_ids(&plan, l, t, &result.data.masks, &result.data.lists))
                    .collect();
                serde_json::json!({
                    "seed_count": style.layers[l].seeds.len(),
                    "angle_deg": style.layers[l].angle_deg,
                    "stroke_px": style.layers[l].stroke_px,
                    "digits": style.layers[l].seeds.digits().iter().map(|d| char::from(b'0' + d)).collect::<String>(),
                    "stats": stats[l],
                    "lists": lists,
                })
            })
            .collect();
        let doc = serde_json::json!({
            "format": "rptam-coverage", "version": 1,
            "resolution": desc.resolution, "density": style.density,
            "footprint_margin": coverage::FOOTPRINT_MARGIN,
            "layers": layers,
        });
        super::interrupt::write(path, serde_json::to_string(&doc)?.as_bytes())?;
    }
    Ok(())
}

/// One panel per layer, list length as brightness (black = empty, white = longest
/// list of all layers), overflowing texels in red.
fn heat_map(plan: &CoveragePlan, result: &GpuCoverage) -> image::RgbImage {
    let res = plan.desc.resolution;
    let scale = (256 / res).max(1);
    let panel = res * scale;
    let gap = 8;
    let n = plan.layers.len() as u32;
    let mut image =
        image::RgbImage::from_pixel(n * panel + (n - 1) * gap, panel, image::Rgb([40, 40, 60]));
    let max = result
        .data
        .stats
        .iter()
        .map(|s| s.max_ids)
        .max()
        .unwrap_or(1)
        .max(1) as f64;
    for (l, layer) in plan.layers.iter().enumerate() {
        for texel in 0..(res * res) as usize {
            let count = result.data.lists
                [layer.list_offset as usize + texel * plan.desc.list_words as usize];
            let color = if count > plan.desc.list_capacity() {
                image::Rgb([230, 40, 40])
            } else {
                let v = (f64::from(count) / max * 255.0).round() as u8;
                image::Rgb([v, v, v])
            };
            let (tx, ty) = ((texel as u32 % res) * scale, (texel as u32 / res) * scale);
            for dy in 0..scale {
                for dx in 0..scale {
                    // Seed space v grows upwards: flip rows so the picture is upright.
                    image.put_pixel(
                        l as u32 * (panel + gap) + tx + dx,
                        panel - 1 - (ty + dy),
                        color,
                    );
                }
            }
        }
    }
    image
}
