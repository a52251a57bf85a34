//! `rptam bench --quick`: a smoke test of the benchmark tool (it runs, validation
//! clean, and its outputs parse). It checks no timing.

mod common;

#[test]
fn quick_bench_runs_and_its_outputs_parse() {
    let dir = std::path::PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("bench");
    std::fs::create_dir_all(&dir).unwrap();
    let (json, plot) = (dir.join("bench.json"), dir.join("pareto.png"));
    let out = common::succeeded(
        std::process::Command::new(env!("CARGO_BIN_EXE_rptam"))
            .args(["--validation", "bench", "--quick", "--sweep", "--json"])
            .arg(&json)
            .arg("--plot")
            .arg(&plot),
    );
    let stdout = String::from_utf8_lossy(&out.stdout);
    for row in [
        "| FLOOR |",
        "| DST |",
        "| TAM |",
        "| B16 |",
        "| C16 |",
        "| B64 |",
        "| C64 |",
        "| B64/C64 |",
        "| B256 |",
        "| C256 |",
        "| C64 camera-relative |",
        "| C64 (alternating with camera-relative) |",
        "| C64 camera-relative whole frame |",
        "| C64 camera-relative view mesh |",
        "| C64 white |",
        "| C64 first layer |",
        "| C64 one-layer style |",
        "| C64 camera-relative/C64 (GPU) |",
        "| C64 camera-relative whole frame/C64 |",
        "| C64 camera-relative view mesh/C64 |",
        "| C256/C16 |",
        "| C64 white/floor |",
    ] {
        assert!(stdout.contains(row), "missing {row} in\n{stdout}");
    }
    let doc: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    let table = doc["table"].as_array().unwrap();
    assert_eq!(table.len(), 16);
    assert!(doc["driver"].as_str().is_some_and(|d| !d.is_empty()));
    assert!(doc["driver_name"].as_str().is_some_and(|d| !d.is_empty()));
    // The skip rows count the layers they skipped: the white scene reaches none
    // (drawn paper white), the first-layer scene one of four.
    let layers = |name: &str| {
        let row = table.iter().find(|r| r["name"] == name).unwrap();
        row["layers"].clone()
    };
    assert_eq!(layers("C64 white")["skipped"], 4);
    assert_eq!(layers("C64 white")["paper"], true);
    assert_eq!(layers("C64 first layer")["shaded"], 1);
    assert_eq!(layers("C64 first layer")["skipped"], 3);
    assert_eq!(layers("C64 one-layer style")["skipped"], 0);
    assert_eq!(layers("C64")["style"], 4);
    // Every ratio with a target says whether it was met.
    let ratios = doc["ratios"].as_array().unwrap();
    let c256 = ratios.iter().find(|r| r["name"] == "C256/C16").unwrap();
    assert_eq!(c256["target"]["op"], "<=");
    assert_eq!(c256["target"]["value"], 1.5);
    assert!(c256["met"].is_boolean());
    // --summarize reads it back: a column per driver and resolution.
    let out = common::succeeded(
        std::process::Command::new(env!("CARGO_BIN_EXE_rptam"))
            .args(["bench", "--summarize"])
            .arg(&json)
            .arg(&json),
    );
    let summary = String::from_utf8_lossy(&out.stdout);
    assert!(summary.contains("64x48 (2 runs)"), "{summary}");
    assert!(summary.contains("| C64 white/floor |"), "{summary}");
    let sweep = doc["sweep"].as_array().unwrap();
    assert!(sweep.len() >= 10);
    // Coverage configurations equal brute force with the same seeds.
    for p in sweep {
        if let Some(d) = p["max_diff_vs_brute_force"].as_u64() {
            assert!(d <= 1, "{p}");
        }
    }
    // The plot (src/cli/plot.rs draws it, plot::SIZE).
    let img = image::open(&plot).unwrap();
    assert_eq!((img.width(), img.height()), (1000, 600));
    // --replot draws the same plot from the JSON.
    let again = dir.join("pareto-again.png");
    replot(&json, &again);
    assert_eq!(image::open(&again).unwrap(), img);
}

fn replot(json: &std::path::Path, plot: &std::path::Path) {
    common::succeeded(
        std::process::Command::new(env!("CARGO_BIN_EXE_rptam"))
            .args(["bench", "--replot"])
            .arg(json)
            .arg("--plot")
            .arg(plot),
    );
}

/// The README's plot is redrawn from the recorded docs/bench.json (no GPU needed).
#[test]
fn the_recorded_sweep_replots() {
    let dir = std::path::PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("bench-replot");
    std::fs::create_dir_all(&dir).unwrap();
    let plot = dir.join("pareto.png");
    replot(
        &std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("docs/bench.json"),
        &plot,
    );
    let img = image::open(&plot).unwrap();
    assert_eq!((img.width(), img.height()), (1000, 600));
}
