//! The cost model's report: the configurations, their counts and times, and the
//! fitted models, as markdown.

use super::fit::Model;
use super::{Measured, TERMS};

pub(super) fn print_report(
    measured: &[Measured],
    models: &[Model],
    best: &[(&str, &str)],
    (w, h): (u32, u32),
    frames: u32,
    rounds: u32,
    info: &rptam::gpu::DeviceInfo,
) {
    println!(
        "Cost model of the coverage path's hatching pass: the plane at {w}x{h} (and / 2), tilt 0, 4 layers, raw tone curve, \
         analytic level of detail, {frames} frames x {rounds} alternating rounds per configuration, on {} ({}: {}, Vulkan {})\n",
        info.name, info.driver_name, info.driver, info.api_version
    );
    println!(
        "Counts per covered pixel, per pixel and per 8-lane group (every lane pays for the longest lane):\n"
    );
    println!("| # | configuration | list words | GPU timer ms | round medians ms | rasterizer CPU ms | layers | candidates | hits | group layers | group candidates | group hits | max diff vs counted /255 |");
    println!("|---:|---|---:|---:|---:|---|---:|---:|---:|---:|---:|---:|---:|");
    for (i, m) in measured.iter().enumerate() {
        let (p, g) = (m.per_pixel, m.per_group);
        let px = p.pixels.max(1.0);
        let rounds: Vec<String> = m.round_ms.iter().map(|t| format!("{t:.2}")).collect();
        println!(
            "| {} | {} | {} | {:.2} | {} | {} | {:.3} | {:.3} | {:.3} | {:.3} | {:.3} | {:.3} | {:.0} |",
            i + 1,
            m.config.label,
            m.list_words,
            m.ms,
            rounds.join(" "),
            m.raster_cpu_ms.map_or("-".into(), |t| format!("{t:.2}")),
            p.layers / px,
            p.candidates / px,
            p.hits / px,
            g.layers / px,
            g.candidates / px,
            g.hits / px,
            m.max_diff_vs_counted
        );
    }
    println!("\nFitted cost (median per configuration, non-negative least squares on relative error; per frame in ms, the rest in ns):\n");
    println!(
        "| model | time fitted | {} | rms residual | max residual |",
        TERMS.join(" | ")
    );
    println!("|---|---|---:|---:|---:|---:|---:|---:|---:|");
    for m in models {
        println!(
            "| {} | {} | {:.3} | {:.2} | {:.2} | {:.2} | {:.2} | {:.1}% | {:.1}% |",
            m.name,
            m.time,
            m.ns[0] * 1e-6,
            m.ns[1],
            m.ns[2],
            m.ns[3],
            m.ns[4],
            100.0 * m.rms_relative,
            100.0 * m.max_relative
        );
    }
    println!("\nResiduals per configuration (measured and predicted ms, predicted - measured in % of measured):\n");
    println!(
        "| # | {} |",
        models
            .iter()
            .map(|m| format!("{}, {}: measured | predicted | %", m.time, m.name))
            .collect::<Vec<_>>()
            .join(" | ")
    );
    println!("|---:|{}", "---:|---:|---:|".repeat(models.len()));
    for i in 0..measured.len() {
        let cells: Vec<String> = models
            .iter()
            .map(|model| {
                let (t, p) = (model.measured_ms[i], model.predicted_ms[i]);
                format!("{t:.2} | {p:.2} | {:+.1}", 100.0 * (p - t) / t)
            })
            .collect();
        println!("| {} | {} |", i + 1, cells.join(" | "));
    }
    for (time, name) in best {
        println!("\nBetter fit of the {time} (smaller rms residual): {name}");
    }
}
