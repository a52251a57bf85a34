//! glTF cameras (issue 23, item 6): `render --camera N` renders through the file's
//! camera N, placed by its node: a perspective one with its yfov, znear and zfar,
//! an orthographic one with its ymag, znear and zfar (parallel rays, GPU against
//! the f64 reference with both levels of detail and outlines, and far from the
//! origin); invalid, missing or unplaced cameras and options that move the
//! framing camera are refused with the camera and the reason named.

mod common;

use std::path::{Path, PathBuf};

use common::rptam;

/// A square of side 2 in z = 0 facing +z (glTF axes), with camera 0 (perspective,
/// yfov 2 atan(2/3): the square spans half the image height from 3 units) at
/// (0, 0, 3) looking down -z, camera 1 orthographic (xmag 0: invalid) on a second
/// node, camera 2 placed by no node, camera 3 (orthographic) looking away from
/// the square (+z), and cameras 4 (orthographic, ymag 1e-14) and 5 (perspective,
/// yfov 1e-14) with pixels finer than f64 resolves 3 units from the origin.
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
        {"camera": 1, "translation": [0.0, 0.0, 3.0]},
        {"camera": 3, "translation": [0.0, 0.0, 3.0], "rotation": [0.0, 1.0, 0.0, 0.0]},
        {"camera": 4, "translation": [0.0, 0.0, 3.0]},
        {"camera": 5, "translation": [0.0, 0.0, 3.0]}
    ]);
    doc["scenes"] = serde_json::json!([{"nodes": [0, 1, 2, 3, 4, 5]}]);
    doc["cameras"] = serde_json::json!([
        {"type": "perspective", "perspective": {"yfov": 2.0 * (2.0f64 / 3.0).atan(), "znear": 0.5, "zfar": 10.0}},
        {"type": "orthographic", "orthographic": {"xmag": 0.0, "ymag": 1.0, "znear": 0.0, "zfar": 10.0}},
        {"type": "perspective", "perspective": {"yfov": 0.5, "znear": 0.1}},
        {"type": "orthographic", "orthographic": {"xmag": 1.0, "ymag": 1.0, "znear": 0.0, "zfar": 10.0}},
        {"type": "orthographic", "orthographic": {"xmag": 1e-14, "ymag": 1e-14, "znear": 0.0, "zfar": 10.0}},
        {"type": "perspective", "perspective": {"yfov": 1e-14, "znear": 0.5, "zfar": 10.0}}
    ]);
    let out = path.with_file_name("square-cameras.gltf");
    common::write_whole(&out, doc.to_string().as_bytes());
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
            "cameras[1].orthographic.xmag: 0; expected above 0",
        ],
    );
    refused(
        &["--camera", "2"],
        &["camera 2", "no node of the scene uses it"],
    );
    refused(
        &["--camera", "3"],
        &["nothing to see", "through --camera 3 meets the model"],
    );
    refused(
        &["--camera", "4"],
        &[
            "camera 4",
            "2 ymag / height",
            "finer than f64 resolves",
            "raise ymag",
        ],
    );
    refused(
        &["--camera", "5"],
        &[
            "camera 5",
            "where the model comes nearest",
            "finer than f64 resolves",
        ],
    );
    refused(
        &["--camera", "6"],
        &["the model has 6 camera(s); expected 0 to 5"],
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

/// Renders `model` through `--camera camera` at 160x120 with `extra` options and
/// its f64 reference; asserts the reference's tolerance and returns the image
/// and what `render` wrote to stderr.
fn through_camera(
    model: &Path,
    camera: &str,
    extra: &[&str],
    name: &str,
) -> (image::RgbaImage, String) {
    let dir = common::artifact_dir("gltf_cameras");
    let png = dir.join(format!("{name}.png"));
    let out = common::succeeded(
        rptam()
            .args(["render", "--width", "160", "--height", "120", "--json"])
            .args(["--camera", camera])
            .args(extra)
            .arg("--reference")
            .arg(dir.join(format!("{name}-reference.png")))
            .arg("--model")
            .arg(model)
            .arg("--out")
            .arg(&png),
    );
    let report: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(
        report["camera"]["index"],
        camera.parse::<u64>().unwrap(),
        "{name}"
    );
    let r = &report["reference"];
    let (within, mean) = (
        r["within_2"].as_f64().unwrap(),
        r["mean_abs"].as_f64().unwrap(),
    );
    println!("{name}: reference {r}");
    assert!(within >= 0.999 && mean <= 0.5, "{name}: reference {r}");
    (
        image::open(&png).unwrap().to_rgba8(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// The fraction of pixels of `a` within 2/255 of `b`'s.
fn within_2(a: &image::RgbaImage, b: &image::RgbaImage) -> f64 {
    let close = a
        .pixels()
        .zip(b.pixels())
        .filter(|(p, q)| p.0[0].abs_diff(q.0[0]) <= 2)
        .count();
    close as f64 / f64::from(a.width() * a.height())
}

fn ink_box_of(img: &image::RgbaImage) -> (u32, u32, u32, u32) {
    let path = common::artifact_dir("gltf_cameras").join(format!(
        "box-{}.png",
        std::thread::current()
            .name()
            .unwrap_or("t")
            .replace("::", "-")
    ));
    img.save(&path).unwrap();
    ink_box(&path)
}

/// Through the orthographic camera both squares span rows 30 to 89 (the view is
/// 4 units high, 30 pixels a unit at every depth) and columns 50 to 154 (the back
/// one's right side at x = 2.5: 80 + 75), GPU and f64 reference agreeing (default
/// level of detail: derivatives); the image's 4:3 differs from xmag / ymag, and a
/// note says so. The perspective camera of the same footprint at the front
/// square (the negative control) shrinks the back square to columns up to 117.
#[test]
fn an_orthographic_camera_casts_parallel_rays() {
    let model = common::cameras::two_squares("gltf_cameras", 0.0);
    let (ortho, stderr) = through_camera(&model, "1", &[], "ortho");
    let report = common::succeeded(
        rptam()
            .args([
                "render", "--width", "160", "--height", "120", "--json", "--camera", "1",
            ])
            .arg("--model")
            .arg(&model)
            .arg("--out")
            .arg(common::artifact_dir("gltf_cameras").join("ortho-json.png")),
    );
    let report: serde_json::Value = serde_json::from_slice(&report.stdout).unwrap();
    let camera = &report["camera"];
    let close = |v: &serde_json::Value, x: f64| (v.as_f64().unwrap() - x).abs() < 1e-9;
    assert!(
        camera["projection"] == "orthographic"
            && close(&camera["view_height"], 4.0)
            && close(&camera["view_width"], 16.0 / 3.0),
        "{camera}"
    );
    let (top, bottom, left, right) = ink_box_of(&ortho);
    let near = |a: u32, b: u32| a.abs_diff(b) <= 2;
    assert!(
        near(top, 30) && near(bottom, 89) && near(left, 50) && near(right, 154),
        "orthographic: ink in rows {top}..{bottom}, columns {left}..{right}"
    );
    assert!(
        stderr.contains("camera 1's xmag / ymag is 1.0000; the image's 160x120 (1.3333) is used")
            && stderr.contains("--height 160 gives the file's"),
        "{stderr}"
    );
    // At the file's aspect ratio (160x160) the view is 2 xmag = 4 units wide, 40
    // pixels a unit: the front square starts at column 40, and no note.
    let square = common::artifact_dir("gltf_cameras").join("ortho-square.png");
    let out = common::succeeded(
        rptam()
            .args([
                "render", "--width", "160", "--height", "160", "--camera", "1",
            ])
            .arg("--model")
            .arg(&model)
            .arg("--out")
            .arg(&square),
    );
    let (top, _, left, _) = ink_box(&square);
    assert!(
        near(top, 40) && near(left, 40),
        "160x160: ink from row {top}, column {left}"
    );
    assert!(!String::from_utf8_lossy(&out.stderr).contains("xmag / ymag"));
    let (persp, _) = through_camera(&model, "0", &[], "ortho-control");
    let (_, _, pl, pr) = ink_box_of(&persp);
    assert!(
        near(pl, 50) && near(pr, 117),
        "perspective: columns {pl}..{pr}"
    );
    let same = within_2(&ortho, &persp);
    println!("orthographic vs perspective: {same} within 2/255");
    assert!(
        same < 0.95,
        "orthographic and perspective images {same} alike"
    );
}

/// The orthographic view with the analytic level of detail (and a strong
/// specular highlight) and with outlines (a silhouette of the front square over
/// the back one: the depth test on the orthographic surface depth) meets the
/// reference's tolerance too.
#[test]
fn an_orthographic_camera_matches_the_reference_analytic_and_outlined() {
    let model = common::cameras::two_squares("gltf_cameras", 0.0);
    // A strong highlight: its view vector is the camera's backward axis everywhere.
    through_camera(
        &model,
        "1",
        &["--lod", "analytic", "--specular", "4"],
        "ortho-analytic-specular",
    );
    let (outlined, _) = through_camera(&model, "1", &["--outline"], "ortho-outline");
    let (plain, _) = through_camera(&model, "1", &["--lod", "analytic"], "ortho-plain");
    // The outline draws: the outlined image is darker than the plain one along
    // the front square's silhouette over the back one (x = 1: column 110).
    let ink = |img: &image::RgbaImage| -> u32 {
        (35..85)
            .map(|y| u32::from(255 - img.get_pixel(110, y).0[0]))
            .sum()
    };
    assert!(
        ink(&outlined) > ink(&plain) + 50 * 100,
        "outline ink along x = 1: {} against {}",
        ink(&outlined),
        ink(&plain)
    );
}

/// The view through `camera` of the two squares at each of `offsets` (camera and
/// squares moved together) is the view at the origin: 99.9% of the pixels within
/// 2/255, and the reference agrees there too.
fn far_from_the_origin(camera: &str, offsets: &[f64]) {
    let label = |o: f64| format!("camera{camera}-{o:e}");
    let model = |o: f64| common::cameras::two_squares("gltf_cameras", o);
    let (origin, _) = through_camera(&model(0.0), camera, &[], &label(0.0));
    for &offset in offsets {
        let (far, _) = through_camera(&model(offset), camera, &[], &label(offset));
        let same = within_2(&far, &origin);
        println!("camera {camera}, offset {offset:e}: {same} within 2/255 of the origin's");
        assert!(
            same >= 0.999,
            "camera {camera}, offset {offset:e}: {same} within 2/255 of the origin's"
        );
    }
}

/// The orthographic camera 6.4e6 and 1e12 units from the origin.
#[test]
fn an_orthographic_camera_far_from_the_origin_sees_the_same() {
    far_from_the_origin("1", &[6.4e6, 1e12]);
}

/// The perspective camera 1e12 units from the origin.
#[test]
fn a_perspective_camera_far_from_the_origin_sees_the_same() {
    far_from_the_origin("0", &[1e12]);
}
