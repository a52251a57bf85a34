//! `rptam bench --quick`: a smoke test of the benchmark tool (it runs, validation
//! clean, and its outputs parse). It checks no timing.

mod common;

#[test]
fn quick_bench_runs_and_its_outputs_parse() {
    let dir = std::path::PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("bench");
    std::fs::create_dir_all(&dir).unwrap();
    let (json, plot) = (dir.join("bench.json"), dir.join("pareto.png"));
    let fronts_dir = dir.join("fronts");
    let _ = std::fs::remove_dir_all(&fronts_dir);
    std::fs::create_dir_all(&fronts_dir).unwrap();
    let out = common::succeeded(
        std::process::Command::new(env!("CARGO_BIN_EXE_rptam"))
            .args(["--validation", "bench", "--quick", "--sweep", "--json"])
            .arg(&json)
            .arg("--plot")
            .arg(&plot)
            .arg("--fronts-plot")
            .arg(&fronts_dir),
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
    fronts_report_every_axis_and_replot(&doc["fronts"], &json, &fronts_dir);
}

/// The fronts of `--sweep`: every configuration on every axis it has, exact
/// modes exact, the approximations off the exact error, one front per axis, and
/// the plots drawn and redrawn from the JSON without a GPU.
fn fronts_report_every_axis_and_replot(
    report: &serde_json::Value,
    json: &std::path::Path,
    dir: &std::path::Path,
) {
    let points = report["points"].as_array().unwrap();
    assert!(points.len() >= 15, "{points:?}");
    for label in [
        "rptam",
        "brute force",
        "cap 2 candidates",
        "stop at ink 0.7",
        "TAM",
        "DST",
    ] {
        assert!(
            points.iter().any(|p| p["label"] == label),
            "{label} missing"
        );
    }
    assert_eq!(report["rounds"], 3);
    for p in points {
        assert_eq!(p["round_ms"].as_array().unwrap().len(), 3, "{p}");
        assert!(p["ms"].as_f64().unwrap() > 0.0, "{p}");
    }
    let error = |label: &str| {
        points.iter().find(|p| p["label"] == label).unwrap()["reference_error"]
            .as_f64()
            .unwrap()
    };
    // Exact modes stay exact: brute force, coverage and its exact knobs draw the
    // same error; the approximations do not (negative control).
    assert_eq!(error("rptam"), error("brute force"));
    assert_eq!(error("rptam"), error("lists of 2 IDs"));
    assert!(error("cap 2 candidates") > error("rptam") + 1.0);
    assert!(points.iter().find(|p| p["label"] == "TAM").unwrap()["reference_error"].is_null());
    let fronts = report["fronts"].as_array().unwrap();
    assert_eq!(fronts.len(), 5);
    assert!(fronts.iter().all(|f| !f[1].as_array().unwrap().is_empty()));
    let axes = [
        "motion_coherence",
        "continuity",
        "tone_error",
        "reference_error",
    ];
    let drawn: Vec<_> = axes
        .iter()
        .map(|axis| std::fs::read(dir.join(format!("front-{axis}.png"))).unwrap())
        .collect();
    // The plots from the recorded JSON (no GPU): the same images.
    for axis in axes {
        std::fs::remove_file(dir.join(format!("front-{axis}.png"))).unwrap();
    }
    common::succeeded(
        std::process::Command::new(env!("CARGO_BIN_EXE_rptam"))
            .args(["bench", "--replot"])
            .arg(json)
            .arg("--fronts-plot")
            .arg(dir),
    );
    for (axis, before) in axes.iter().zip(drawn) {
        let png = dir.join(format!("front-{axis}.png"));
        let img = image::open(&png).unwrap_or_else(|e| panic!("{}: {e}", png.display()));
        assert!(img.width() >= 800);
        assert_eq!(
            image::load_from_memory(&before).unwrap(),
            img,
            "{axis} redrawn"
        );
    }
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

/// `--plot-size` sets the size of the replotted sweep and of each front (the
/// bench_json fuzz target draws at the smallest, 64x48), with the same data
/// checks: a size outside 64x48 to 4096x4096 is refused before the file is read,
/// naming the range, and so is a sweep point with a negative time at the
/// smallest size, with nothing written.
#[test]
fn replots_at_a_given_size() {
    let dir = std::path::PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("bench-plot-size");
    let fronts = dir.join("fronts");
    std::fs::create_dir_all(&fronts).unwrap();
    let docs = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("docs");
    let rptam = || std::process::Command::new(env!("CARGO_BIN_EXE_rptam"));
    let plot = dir.join("small.png");
    common::succeeded(
        rptam()
            .args(["bench", "--replot"])
            .arg(docs.join("bench.json"))
            .arg("--plot")
            .arg(&plot)
            .args(["--plot-size", "64x48"]),
    );
    let img = image::open(&plot).unwrap();
    assert_eq!((img.width(), img.height()), (64, 48));
    // Something is drawn: not a blank image.
    assert!(img.to_rgb8().pixels().any(|p| p.0 != [255, 255, 255]));
    common::succeeded(
        rptam()
            .args(["bench", "--replot"])
            .arg(docs.join("sweep.json"))
            .arg("--fronts-plot")
            .arg(&fronts)
            .args(["--plot-size", "320x200"]),
    );
    let front = image::open(fronts.join("front-tone_error.png")).unwrap();
    assert_eq!((front.width(), front.height()), (320, 200));
    for size in ["63x48", "64x47", "4097x100"] {
        let out = rptam()
            .args(["bench", "--replot", "/nonexistent.json", "--plot"])
            .arg(dir.join("refused.png"))
            .args(["--plot-size", size])
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success(), "{size}");
        assert!(
            stderr.contains(&format!("invalid --plot-size {size}"))
                && stderr.contains("64x48 to 4096x4096"),
            "{stderr}"
        );
    }
    // The data is checked as at full size: a negative time is refused.
    let text = std::fs::read_to_string(docs.join("bench.json")).unwrap();
    let mut doc: serde_json::Value = serde_json::from_str(&text).unwrap();
    doc["sweep"][0]["ms"] = serde_json::json!(-1.0);
    let bad = dir.join("negative.json");
    std::fs::write(&bad, doc.to_string()).unwrap();
    let refused = dir.join("negative.png");
    let out = rptam()
        .args(["bench", "--replot"])
        .arg(&bad)
        .arg("--plot")
        .arg(&refused)
        .args(["--plot-size", "64x48"])
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        !out.status.success() && stderr.contains("expected a finite number"),
        "{stderr}"
    );
    assert!(!refused.exists());
}
