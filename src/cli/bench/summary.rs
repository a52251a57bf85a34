//! `bench --summarize`: the min-max over recorded runs of every row and ratio of
//! Table 1, per driver and resolution, as markdown.

use std::path::PathBuf;

use super::table::{Ratio, Row, Target};
use super::{check_measure, read_bench_json, RASTER_CPU};
use anyhow::Context as _;
use serde::Deserialize;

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
/// ends the table) shown as `\u{..}`, and at most [`crate::cli::shorten`]'s length.
fn markdown_cell(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    for c in crate::cli::shorten(text).chars() {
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
pub(super) fn summarize(files: &[PathBuf]) -> anyhow::Result<()> {
    let mut groups: Vec<Group> = Vec::new();
    let mut targets: Vec<(String, Option<Target>)> = Vec::new();
    let mut target_names = std::collections::HashSet::new();
    for path in files {
        let text = read_bench_json(path)?;
        let doc: RecordedTable = serde_json::from_str(&text).with_context(|| {
            format!("{} is not the JSON of `rptam bench --json`", path.display())
        })?;
        for r in &doc.table {
            let row = || format!("row {:?}", crate::cli::shorten(&r.name));
            check_measure(path, || format!("the ms of {}", row()), r.ms)?;
            if let Some(c) = r.raster_cpu_ms {
                check_measure(path, || format!("the raster_cpu_ms of {}", row()), c)?;
            }
        }
        for r in &doc.ratios {
            let ratio = || format!("ratio {:?}", crate::cli::shorten(&r.name));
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
