//! glTF cameras (issue 23, item 6): `render --camera N` renders through the file's
//! camera N, placed by its node, with its yfov, znear and zfar; orthographic
//! cameras, missing or unplaced ones and options that move the framing camera are
//! refused with the camera and the reason named.

mod common;

use std::path::{Path, PathBuf};

use common::rptam;

/// A square of side 2 in z = 0 facing +z (glTF axes), with camera 0 (perspective,
/// yfov 2 atan(2/3): the square spans half the image height from 3 units) at
/// (0, 0, 3) looking down -z, camera 1 orthographic on a second node, and camera 2
/// placed by no node.
fn model() -> PathBuf {
    let path = common::mesh_gltf(
        "gltf_cameras",
        "square",
        &[
            [-1.0, -1.0, 0.0],
            [1.0, -1.0, 0.0],
            [1.0, 1.0, 0.0],
            [-1.0, 1.0, 0.0],
        ],
        &[0, 1, 2, 0, 2, 3],
        4,
        serde_json::json!({}),
    );
    let mut doc: serde_json::Value =
        serde_json::from_slice(&std::fs::read(&path).unwrap()).unwrap();
    doc["nodes"] = serde_json::json!([
        {"mesh": 0},
        {"camera": 0, "translation": [0.0, 0.0, 3.0]},
        {"camera": 1, "translation": [0.0, 0.0, 3.0]}
    ]);
    doc["scenes"] = serde_json::json!([{"nodes": [0, 1, 2]}]);
    doc["cameras"] = serde_json::json!([
        {"type": "perspective", "perspective": {"yfov": 2.0 * (2.0f64 / 3.0).atan(), "znear": 0.5, "zfar": 10.0}},
        {"type": "orthographic", "orthographic": {"xmag": 1.0, "ymag": 1.0, "znear": 0.0, "zfar": 10.0}},
        {"type": "perspective", "perspective": {"yfov": 0.5, "znear": 0.1}}
    ]);
    let out = path.with_file_name("square-cameras.gltf");
    std::fs::write(&out, doc.to_string()).unwrap();
    out
}

/// The rows and columns with ink: (first row, last row, first column, last column).
fn ink_box(png: &Path) -> (u32, u32, u32, u32) {
    let img = image::open(png).unwrap().to_rgba8();
    let inked: Vec<(u32, u32)> = img
        .enumerate_pixels()
        .filter(|(_, _, p)| p.0[0] < 250)
        .map(|(x, y, _)| (x, y))
        .collect();
    assert!(!inked.is_empty(), "{} shows nothing", png.display());
    let rows = inked.iter().map(|p| p.1);
    let cols = inked.iter().map(|p| p.0);
    (
        rows.clone().min().unwrap(),
        rows.max().unwrap(),
        cols.clone().min().unwrap(),
        cols.max().unwrap(),
    )
}

/// Through camera 0 the square fills rows 30 to 90 and columns 50 to 110 of a
/// 160x120 image (half its height, centred), GPU and f64 reference agreeing; the
/// framing view (no --camera, the negative control) puts it elsewhere.
#[test]
fn a_perspective_camera_places_the_view() {
    let model = model();
    let dir = common::artifact_dir("gltf_cameras");
    let png = dir.join("camera0.png");
    let out = common::succeeded(
        rptam()
            .args([
                "render",
                "--width",
                "160",
                "--height",
                "120",
                "--camera",
                "0",
                "--json",
                "--reference",
            ])
            .arg(dir.join("camera0-reference.png"))
            .arg("--model")
            .arg(&model)
            .arg("--out")
            .arg(&png),
    );
    let report: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let within = report["reference"]["within_2"].as_f64().unwrap();
    assert!(within >= 0.999, "{}", report["reference"]);
    let (top, bottom, left, right) = ink_box(&png);
    let near = |a: u32, b: u32| a.abs_diff(b) <= 2;
    assert!(
        near(top, 30) && near(bottom, 89) && near(left, 50) && near(right, 109),
        "ink in rows {top}..{bottom}, columns {left}..{right}"
    );
    let framed = dir.join("framed.png");
    common::succeeded(
        rptam()
            .args(["render", "--width", "160", "--height", "120", "--model"])
            .arg(&model)
            .arg("--out")
            .arg(&framed),
    );
    assert_ne!(ink_box(&framed), (top, bottom, left, right));
}

fn refused(args: &[&str], expected: &[&str]) {
    let model = model();
    let out = rptam()
        .args(["render", "--width", "64", "--height", "48"])
        .args(args)
        .arg("--model")
        .arg(&model)
        .arg("--out")
        .arg(common::artifact_dir("gltf_cameras").join("refused.png"))
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "{args:?} succeeded");
    for e in expected {
        assert!(stderr.contains(e), "{args:?}: expected {e:?} in {stderr}");
    }
}

#[test]
fn cameras_rptam_cannot_use_are_refused_by_name() {
    refused(
        &["--camera", "1"],
        &[
            "--camera 1 of",
            "square-cameras.gltf",
            "is orthographic",
            "perspective cameras only",
        ],
    );
    refused(
        &["--camera", "2"],
        &["camera 2", "no node of the scene uses it"],
    );
    refused(
        &["--camera", "3"],
        &["the model has 3 camera(s); expected 0 to 2"],
    );
    refused(
        &["--camera", "0", "--yaw", "30"],
        &["--yaw has no effect on the view through --camera 0"],
    );
    // The Duck's camera has no `type` (the model still loads without --camera).
    let duck = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/Duck.gltf");
    let out = rptam()
        .args([
            "render", "--width", "64", "--height", "48", "--camera", "0", "--model", duck, "--out",
        ])
        .arg(common::artifact_dir("gltf_cameras").join("duck.png"))
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        !out.status.success() && stderr.contains("cameras[0].type: missing"),
        "{stderr}"
    );
}
