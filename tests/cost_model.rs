//! `rptam bench --cost-model --quick`: a smoke test of the cost-model mode (it
//! runs with validation clean, its counts are those of the image the GPU drew,
//! and its outputs parse). It checks no timing.

mod common;

use std::process::Command;

fn rptam(args: &[&str]) -> Command {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_rptam"));
    cmd.args(args);
    cmd
}

#[test]
fn quick_cost_model_runs_and_counts_the_drawn_image() {
    let dir = std::path::PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("cost-model");
    std::fs::create_dir_all(&dir).unwrap();
    let json = dir.join("cost.json");
    let out = common::succeeded(&mut rptam(&[
        "--validation",
        "bench",
        "--cost-model",
        "--quick",
        "--json",
        json.to_str().unwrap(),
    ]));
    let stdout = String::from_utf8_lossy(&out.stdout);
    for text in [
        "| per pixel | GPU timer |",
        "| per 8-lane group (4x2 pixels) | GPU timer |",
        "Better fit of the GPU timer",
    ] {
        assert!(stdout.contains(text), "missing {text:?} in\n{stdout}");
    }
    let doc: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert!(!doc["driver"].as_str().unwrap().is_empty());
    // Two countings of the GPU timer, and of the rasterizer CPU time on lavapipe.
    assert!([2, 4].contains(&doc["models"].as_array().unwrap().len()));
    for m in doc["models"].as_array().unwrap() {
        let ns = m["ns"].as_array().unwrap();
        assert_eq!(ns.len(), 5);
        assert!(ns.iter().all(|v| v.as_f64().unwrap() >= 0.0), "{m}");
    }
    let configs = doc["configs"].as_array().unwrap();
    assert!(configs.len() >= 5);
    let count = |c: &serde_json::Value, per: &str, k: &str| c[per][k].as_f64().unwrap();
    for c in configs {
        // The counted evaluation composites the image the GPU drew.
        assert!(c["max_diff_vs_counted"].as_f64().unwrap() <= 2.0, "{c}");
        let [w, h] = [0, 1].map(|i| c["resolution"][i].as_f64().unwrap());
        for per in ["per_pixel", "per_group"] {
            // The plane fills the image.
            assert_eq!(count(c, per, "pixels"), w * h, "{c}");
            assert!(count(c, per, "layers") <= 4.0 * w * h, "{c}");
            assert!(count(c, per, "hits") <= count(c, per, "candidates"), "{c}");
        }
        // A group pays at least what its lanes do.
        for k in ["layers", "candidates", "hits"] {
            assert!(count(c, "per_group", k) >= count(c, "per_pixel", k), "{c}");
        }
        if c["no_layer"].as_bool().unwrap() {
            assert_eq!(count(c, "per_pixel", "layers"), 0.0, "{c}");
        } else {
            assert!(count(c, "per_pixel", "hits") > 0.0, "{c}");
        }
    }
}

#[test]
fn cost_model_options_are_checked() {
    let out = rptam(&["bench", "--cost-model", "--cost-resolution", "30x20"])
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("--cost-resolution 30x20"), "{err}");
    let out = rptam(&["bench", "--cost-model", "--sweep"])
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("--sweep"), "{err}");
}
