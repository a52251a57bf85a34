//! `rptam seeds`: build, score and export the seed sets of the hatching layers.

use std::path::PathBuf;

use anyhow::{Context, Result};
use rptam::seeds::{
    comparison_table, figure_png, layer_sets, order_for_count, quality, to_json, SeedSet,
};

/// Options of the `seeds` subcommand.
#[derive(clap::Args, Debug, Clone)]
pub struct SeedsArgs {
    /// Seeds per layer N; must be a power of 4: 4, 16, 64, 256 or 1024 (N = 4^K).
    #[arg(long = "seeds", value_name = "N", default_value_t = 64)]
    pub seeds: u64,

    /// Number of hatching layers L (1 to 8); each layer gets its own de Bruijn
    /// sequence.
    #[arg(long, value_name = "L", default_value_t = 4)]
    pub layers: u32,

    /// Best-of-M selection: score M random de Bruijn sets per layer and keep the best
    /// (1 to 64).
    #[arg(long, value_name = "M", default_value_t = 16)]
    pub candidates: u32,

    /// Seed of the deterministic random generator; the same seed gives the same sets.
    #[arg(long = "rng-seed", value_name = "S", default_value_t = 0x5EED_2014)]
    pub rng_seed: u64,

    /// Write the seed sets as JSON (format "rptam-seeds" version 1, see docs/seeds.md).
    #[arg(long, value_name = "FILE")]
    pub json: Option<PathBuf>,

    /// Write a PNG figure of layer 0 (its 2x2 repetition, grid, survivors, nesting).
    #[arg(long, value_name = "FILE")]
    pub png: Option<PathBuf>,

    /// Width and height of the PNG figure in pixels (64 to 8192).
    #[arg(long = "png-size", value_name = "PX", default_value_t = 768)]
    pub png_size: u32,

    /// Print the quality comparison table (selected and unselected de Bruijn sets,
    /// uniform random, Halton) for N = 16, 64 and 256 instead of building layers.
    #[arg(long)]
    pub compare: bool,
}

/// Runs the `seeds` subcommand.
pub fn run(args: &SeedsArgs) -> Result<()> {
    super::check_range("--png-size", args.png_size, 64, 8192, " pixels")?;
    super::check_range("--layers", args.layers, 1, rptam::layout::MAX_LAYERS, "")?;
    super::check_range(
        "--candidates",
        args.candidates,
        1,
        rptam::seeds::MAX_CANDIDATES,
        "",
    )?;
    if let Some(path) = &args.json {
        super::check_output("--json", path, None)?;
    }
    if let Some(path) = &args.png {
        super::check_output("--png", path, Some("png"))?;
    }
    if let (Some(a), Some(b)) = (&args.json, &args.png) {
        super::check_distinct(&[("--json", a), ("--png", b)])?;
    }
    if args.compare {
        let ignored: Vec<&str> = [
            ("--png", args.png.is_some()),
            ("--json", args.json.is_some()),
            ("--seeds", args.seeds != 64),
            ("--layers", args.layers != 4),
            ("--png-size", args.png_size != 768),
        ]
        .iter()
        .filter(|o| o.1)
        .map(|o| o.0)
        .collect();
        if !ignored.is_empty() {
            anyhow::bail!(
                "{} {} no effect with --compare, which prints the comparison table for N = 16, 64 and 256 only (it writes no file); leave {} out",
                ignored.join(", "),
                if ignored.len() == 1 { "has" } else { "have" },
                if ignored.len() == 1 { "it" } else { "them" }
            );
        }
        let table = comparison_table(&[2, 3, 4], args.candidates, args.rng_seed)
            .context("building the comparison table")?;
        print!("{table}");
        return Ok(());
    }
    let order = order_for_count(args.seeds).context("invalid --seeds")?;
    let sets = layer_sets(args.layers, order, args.candidates, args.rng_seed)
        .context("selecting the seed sets")?;
    for (l, set) in sets.iter().enumerate() {
        print_layer(l, set);
    }
    if let Some(path) = &args.json {
        let text =
            serde_json::to_string_pretty(&to_json(&sets)).context("serialising the seed sets")?;
        super::interrupt::write(path, format!("{text}\n").as_bytes())?;
        println!("wrote {}", path.display());
    }
    if let Some(path) = &args.png {
        let img = figure_png(&sets[0], args.png_size);
        super::interrupt::save_png(&img, path)?;
        println!("wrote {}", path.display());
    }
    Ok(())
}

/// A bit or digit string, shortened to its ends when long.
fn compact(s: &str) -> String {
    if s.len() <= 64 {
        s.to_string()
    } else {
        format!("{}...{} ({} digits)", &s[..32], &s[s.len() - 32..], s.len())
    }
}

fn print_layer(l: usize, set: &SeedSet) {
    let to_str = |b: &[u8]| -> String { b.iter().map(|&x| char::from(b'0' + x)).collect() };
    let q = quality(&set.points_f64());
    println!(
        "layer {l}: N = {} (K = {}), de Bruijn: {}",
        set.len(),
        set.order(),
        if set.is_de_bruijn() { "yes" } else { "no" }
    );
    println!("  digits  {}", compact(&to_str(set.digits())));
    println!("  u bits  {}", compact(&to_str(set.u_bits())));
    println!("  v bits  {}", compact(&to_str(set.v_bits())));
    println!(
        "  quality min_dist {:.3}  min_dist_dense {:.3}  direction_bias {:.3}  score {:.3}",
        q.min_dist, q.min_dist_dense, q.direction_bias, q.score
    );
}
