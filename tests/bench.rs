//! `rptam bench --quick`: a smoke test of the benchmark tool (it runs, validation
//! clean, and its outputs parse). It checks no timing.

#[test]
fn quick_bench_runs_and_its_outputs_parse() {
    let dir = std::path::PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("bench");
    std::fs::create_dir_all(&dir).unwrap();
    let (json, plot) = (dir.join("bench.json"), dir.join("pareto.png"));
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_rptam"))
        .args(["--validation", "bench", "--quick", "--sweep", "--json"])
        .arg(&json)
        .arg("--plot")
        .arg(&plot)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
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
        "| C64 camera-relative |",
        "| C64 camera-relative/C64 |",
    ] {
        assert!(stdout.contains(row), "missing {row} in\n{stdout}");
    }
    let doc: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(doc["table"].as_array().unwrap().len(), 8);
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
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_rptam"))
        .args(["bench", "--replot"])
        .arg(json)
        .arg("--plot")
        .arg(plot)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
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
