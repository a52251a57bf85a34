//! The default light of a model follows the view (issue 23, item 5): a key light
//! above, left of and in front of the camera (`rptam::camera::KEY_LIGHT`), so that
//! a surface facing the camera takes a mid tone instead of paper white; a render
//! whose visible surface is all paper white says so.

mod common;

use common::rptam;

/// A square of side 2 through the origin facing `normal` (glTF axes, y up), as a
/// glTF file in the test's artifact folder.
fn square(normal: [f32; 3], name: &str) -> std::path::PathBuf {
    let n = glam::Vec3::from_array(normal).normalize();
    let t = glam::Vec3::Y.cross(n).normalize();
    let b = n.cross(t);
    let corners = [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)]
        .map(|(s, u): (f32, f32)| (t * s + b * u).to_array());
    common::mesh_gltf(
        "key_light",
        name,
        &corners,
        &[0, 1, 2, 0, 2, 3],
        4,
        serde_json::json!({}),
    )
}

/// The framing view looks from (1, -1.4, 0.9) in the z-up scene frame: in glTF's
/// axes (y up), (1, 0.9, 1.4).
const TOWARDS_CAMERA: [f32; 3] = [1.0, 0.9, 1.4];

fn render(model: &std::path::Path, style: Option<&std::path::Path>) -> (f64, bool, String) {
    let dir = common::artifact_dir("key_light");
    let mut cmd = rptam();
    cmd.args([
        "render", "--width", "160", "--height", "120", "--json", "--model",
    ])
    .arg(model)
    .arg("--out")
    .arg(dir.join(format!(
        "{}-{}.png",
        model.file_stem().unwrap().to_string_lossy(),
        style.is_some()
    )));
    if let Some(s) = style {
        cmd.arg("--style").arg(s);
    }
    let out = common::succeeded(&mut cmd);
    let report: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    (
        report["ink"].as_f64().unwrap(),
        report["paper_white"].as_bool().unwrap(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// A square facing the camera shows strokes under the default light (with the
/// old fixed light, 29 degrees off the line of sight, it was paper white: ink
/// 8e-5); lit head-on from the camera by a style's own `light_dir` (the negative
/// control), it is paper white and the note says so and how to change it.
#[test]
fn a_surface_facing_the_camera_is_never_paper_white() {
    let model = square(TOWARDS_CAMERA, "facing-camera");
    let (ink, paper, stderr) = render(&model, None);
    assert!(ink > 0.02 && !paper, "ink {ink}: {stderr}");
    assert!(!stderr.contains("paper white"), "{stderr}");
    let style: serde_json::Value = serde_json::from_slice(
        &std::fs::read(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/styles/cross-hatch.json"
        ))
        .unwrap(),
    )
    .unwrap();
    let mut head_on = style;
    head_on["light_dir"] = serde_json::json!([1.0, -1.4, 0.9]);
    head_on["ambient"] = serde_json::json!(0.25);
    let path = common::artifact_dir("key_light").join("head-on.json");
    std::fs::write(&path, head_on.to_string()).unwrap();
    let (ink, paper, stderr) = render(&model, Some(&path));
    assert!(ink == 0.0 && paper, "ink {ink}");
    assert!(
        stderr.contains("note: the visible surface is paper white everywhere")
            && stderr.contains("light_dir")
            && stderr.contains("--yaw"),
        "{stderr}"
    );
}

/// The light turns with the view: the same square seen from the other side of
/// an orbit (`--yaw 180`, its back towards the camera) takes strokes lit by the
/// key light of that view (ink 0.10; the old fixed light gave 0.015).
#[test]
fn the_key_light_follows_an_orbit() {
    let model = square(TOWARDS_CAMERA, "facing-camera-orbit");
    let dir = common::artifact_dir("key_light");
    let out = common::succeeded(
        rptam()
            .args([
                "render", "--width", "160", "--height", "120", "--json", "--yaw", "180", "--model",
            ])
            .arg(&model)
            .arg("--out")
            .arg(dir.join("orbit.png")),
    );
    let report: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let ink = report["ink"].as_f64().unwrap();
    assert!(ink > 0.05, "ink {ink}");
}
