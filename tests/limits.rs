//! Limits where precision runs out are stated and checked (issue 23 item 2, issue
//! 27 item 10): zooms beyond what the scene's numbers resolve at 1/64 of a pixel,
//! and plane distances whose f32 positions or their squares leave the normal
//! numbers, are refused with the limit named, non-zero, nothing written; just
//! inside them the image meets its reference. A still that shows no pixel of the
//! model is refused the same way (before: a blank image, exit 0).

mod common;

use std::path::{Path, PathBuf};
use std::process::Output;

fn run(dir: &Path, args: &[&str]) -> (Output, PathBuf) {
    let out = dir.join("out.png");
    let _ = std::fs::remove_file(&out);
    let output = common::rptam()
        .args(["render", "--width", "160", "--height", "120"])
        .args(args)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    (output, out)
}

#[track_caller]
fn assert_refused(args: &[&str], says: &[&str]) {
    let dir = common::artifact_dir("limits");
    let (output, out) = run(&dir, args);
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(!output.status.success(), "{args:?} succeeded");
    for s in says {
        assert!(stderr.contains(s), "{args:?}: {stderr}");
    }
    assert!(!out.exists(), "{args:?} wrote {}", out.display());
}

/// Within the limit: the render succeeds and meets the reference's tolerance.
#[track_caller]
fn assert_meets_reference(args: &[&str]) {
    let dir = common::artifact_dir("limits");
    let reference = dir.join("reference.png");
    let (output, out) = run(
        &dir,
        &[
            args,
            &["--json", "--reference", reference.to_str().unwrap()],
        ]
        .concat(),
    );
    assert!(
        output.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&output.stderr)
    );
    assert!(out.exists());
    let report: serde_json::Value = serde_json::from_slice(&output.stdout).unwrap();
    let cmp = &report["reference"];
    println!("{args:?}: {cmp}");
    assert!(
        cmp["within_2"].as_f64().unwrap() >= 0.999 && cmp["mean_abs"].as_f64().unwrap() <= 0.5,
        "{args:?}: {cmp}"
    );
}

#[test]
fn plane_zoom_is_refused_where_its_uv_origin_runs_out() {
    // 160 x 120, default distance: up to 2^36.6 (measured: 100% within 2/255 at
    // 2^36, 98.7% at 2^39, 91.4% at 2^40.5 without the limit).
    assert_refused(
        &["--scene", "plane", "--zoom", "37"],
        &["--zoom 37", "2^36.6", "48 bits"],
    );
    assert_meets_reference(&["--scene", "plane", "--zoom", "36.5"]);
}

#[test]
fn plane_distances_beyond_f32_are_refused() {
    assert_refused(
        &["--scene", "plane", "--distance", "1e-30"],
        &["--zoom 0", "1e-15 to 1e15"],
    );
    // The range is worked out in logarithms: at 1e300 its quotients overflowed
    // and the message read "2^946.7 to 2^inf".
    assert_refused(
        &["--scene", "plane", "--distance", "1e300"],
        &[
            "--zoom 0",
            "1e-15 to 1e15",
            "only from 2^946.7 to 2^1032.8, outside the zooms --zoom accepts (-64 to 120): no --zoom draws this distance",
        ],
    );
    assert_refused(
        &["--scene", "plane", "--distance", "1e-300"],
        &[
            "--zoom 0",
            "only from 2^-1046.4 to 2^-960.3",
            "no --zoom draws",
        ],
    );
    for distance in ["1e300", "1e-30", "1.3e300"] {
        let output = run(
            &common::artifact_dir("limits"),
            &["--scene", "plane", "--distance", distance],
        )
        .0;
        let stderr = String::from_utf8_lossy(&output.stderr);
        assert!(
            !stderr.contains("2^inf") && !stderr.contains("NaN"),
            "{stderr}"
        );
    }
    assert_refused(
        &["--scene", "plane", "--zoom=-55"],
        &["--zoom -55", "2^-49.5"],
    );
}

#[test]
fn model_zoom_is_refused_where_f64_runs_out() {
    let duck = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/Duck.gltf");
    let duck = duck.to_str().unwrap();
    assert_refused(&["--model", duck, "--zoom", "40"], &["--zoom 40", "2^39.9"]);
    assert_meets_reference(&["--model", duck, "--zoom", "39.5"]);
}

#[test]
fn a_still_that_shows_nothing_is_refused() {
    assert_refused(&["--zoom=-20"], &["nothing to see", "--zoom -20"]);
    assert_refused(&["--zoom=-20", "--method", "floor"], &["nothing to see"]);
    // An animation none of whose frames shows the model: refused, no GIF, no
    // frames folder.
    let dir = common::artifact_dir("limits");
    let gif = dir.join("blank.gif");
    let output = common::rptam()
        .args(["render", "--width", "32", "--height", "24", "--frames", "2"])
        .args(["--zoom=-22:-20", "--out"])
        .arg(&gif)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(
        !output.status.success() && stderr.contains("no frame shows the model"),
        "{stderr}"
    );
    assert!(!gif.exists() && !dir.join("blank-frames").exists());
    // Negative control: zoomed out less, the teapot is a few pixels, drawn.
    let (output, out) = run(&dir, &["--zoom=-3"]);
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    assert!(out.exists());
}
