//! `rptam bench --coherence`: the temporal-coherence measurement runs end to end on
//! tiny sizes, validation-clean, and writes JSON and markdown that hold every
//! method, scene and motion with figures in range. (The metrics themselves are
//! checked on constructed cases in src/cli/coherence/metrics.rs.)

mod common;

#[test]
fn coherence_bench_writes_every_method_scene_and_motion() {
    let dir = common::artifact_dir("coherence_bench");
    let (json, md) = (dir.join("coherence.json"), dir.join("coherence.md"));
    common::succeeded(common::rptam().args([
        "--validation",
        "bench",
        "--coherence",
        "--quick",
        "--coherence-scenes",
        "plane,teapot",
        "--json",
        json.to_str().unwrap(),
        "--coherence-markdown",
        md.to_str().unwrap(),
    ]));
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    let animations = report["animations"].as_array().unwrap();
    // 3 methods x 2 scenes x 4 motions.
    assert_eq!(animations.len(), 24);
    for method in ["rptam", "tam", "dst"] {
        for scene in ["plane", "teapot"] {
            for motion in ["orbit", "pan", "zoom", "light"] {
                let a = animations
                    .iter()
                    .find(|a| a["method"] == method && a["scene"] == scene && a["motion"] == motion)
                    .unwrap_or_else(|| panic!("{method} {scene} {motion} missing"));
                assert_eq!(a["frames"], 3);
                assert!(a["ms_median"].as_f64().unwrap() > 0.0);
                let tone = a["tone_error"].as_f64().unwrap();
                assert!((0.0..=1.0).contains(&tone), "{a}");
                if let Some(c) = a["continuity"].as_object() {
                    let m = c["motion_coherence"].as_f64().unwrap();
                    assert!((0.0..3.0).contains(&m), "{a}");
                }
            }
        }
    }
    // The light turns about the plane's normal and the camera stays: the tone (and
    // so the drawing) barely changes, and the warp is the identity; the zoom
    // changes the drawing (negative control).
    let change = |motion: &str| {
        animations
            .iter()
            .find(|a| a["method"] == "rptam" && a["scene"] == "plane" && a["motion"] == motion)
            .unwrap()["continuity"]["median_change"]
            .as_f64()
            .unwrap()
    };
    assert!(change("light") < 1e-3, "{}", change("light"));
    assert!(change("zoom") > 10.0 * change("light").max(1e-4));
    assert_eq!(report["flatness"].as_array().unwrap().len(), 3);
    let text = std::fs::read_to_string(&md).unwrap();
    assert!(text.contains("| plane | Orbit | Rptam |"), "{text}");
    assert!(text.contains("Mesa") || text.contains("driver"), "{text}");
}

/// `--knobs --quick`: every configuration on every axis it has, the fronts, and
/// the plots redrawn from the JSON without a GPU.
#[test]
fn knobs_report_fronts_and_replot() {
    let dir = common::artifact_dir("coherence_knobs");
    let json = dir.join("knobs.json");
    for f in std::fs::read_dir(&dir).unwrap().flatten() {
        let _ = std::fs::remove_file(f.path());
    }
    common::succeeded(common::rptam().args([
        "--validation",
        "bench",
        "--coherence",
        "--knobs",
        "--quick",
        "--json",
        json.to_str().unwrap(),
    ]));
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    let points = report["points"].as_array().unwrap();
    assert!(points.len() >= 10, "{points:?}");
    for label in ["rptam", "brute force", "TAM", "DST"] {
        assert!(
            points.iter().any(|p| p["label"] == label),
            "{label} missing"
        );
    }
    // Exact modes stay exact: brute force and coverage draw the same error.
    let error = |label: &str| {
        points.iter().find(|p| p["label"] == label).unwrap()["reference_error"]
            .as_f64()
            .unwrap()
    };
    assert_eq!(error("rptam"), error("brute force"));
    assert!(points.iter().find(|p| p["label"] == "TAM").unwrap()["reference_error"].is_null());
    let fronts = report["fronts"].as_array().unwrap();
    assert_eq!(fronts.len(), 5);
    assert!(fronts.iter().all(|f| !f[1].as_array().unwrap().is_empty()));
    // The plots from the recorded JSON (no GPU).
    common::succeeded(common::rptam().args([
        "bench",
        "--coherence",
        "--coherence-replot",
        json.to_str().unwrap(),
        "--coherence-plot",
        dir.to_str().unwrap(),
    ]));
    for axis in [
        "motion_coherence",
        "continuity",
        "tone_error",
        "reference_error",
    ] {
        let png = dir.join(format!("front-{axis}.png"));
        let img = image::open(&png).unwrap_or_else(|e| panic!("{}: {e}", png.display()));
        assert!(img.width() >= 800);
    }
}
