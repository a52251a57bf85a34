//! Scale extremes (issue 23 item 7, issue 27 item 13): models of 1e-6 to 1e30
//! units render and match the f64 reference (the Box under a root scale, the
//! tool's default render at 160 x 120); box charts of primitives beyond 2^±20
//! units are in units of the power of two nearest their size, so a 1e25-unit model
//! is hatched like a 1-unit one (before: flat grey faces and noise, 29% within
//! 2/255), and view meshes deeper than 2^50 are drawn scaled (f32 squares in the
//! shaders). A triangle of 1e-6 of the model next to the whole model matches the
//! reference both at the framing view and from close by.

mod common;

use glam::DVec3;
use rptam::camera::{Camera, Lens};
use rptam::hatch::{HatchSettings, Renderer};
use rptam::reference::ReferenceMesh;
use rptam::scene::{Scene, SceneSource};
use rptam::style::Style;
use rptam::view_mesh::WorldMesh;

fn render_scaled(scale: f64) -> serde_json::Value {
    let root = serde_json::json!({ "scale": [scale, scale, scale] });
    let model = common::wrapped_gltf("scale_extremes", "Box", root, &format!("box-{scale:e}"));
    let dir = common::artifact_dir("scale_extremes");
    let output = common::succeeded(
        common::rptam()
            .args([
                "render", "--width", "160", "--height", "120", "--json", "--model",
            ])
            .arg(&model)
            .arg("--out")
            .arg(dir.join(format!("box-{scale:e}.png")))
            .arg("--reference")
            .arg(dir.join(format!("box-{scale:e}-reference.png"))),
    );
    serde_json::from_slice(&output.stdout).unwrap()
}

#[track_caller]
fn assert_matches(scale: f64) {
    let report = render_scaled(scale);
    let cmp = &report["reference"];
    println!("Box x {scale:e}: {cmp}, ink {}", report["ink"]);
    assert!(
        cmp["within_2"].as_f64().unwrap() >= 0.999 && cmp["mean_abs"].as_f64().unwrap() <= 0.5,
        "x {scale:e}: {cmp}"
    );
    assert!(cmp["pixels"].as_u64().unwrap() > 160 * 120 / 5, "{cmp}");
    // Hatched, not flat: some ink, far from black.
    let ink = report["ink"].as_f64().unwrap();
    assert!((0.05..0.6).contains(&ink), "x {scale:e}: ink {ink}");
}

#[test]
fn micro_and_mega_boxes_match_the_reference() {
    assert_matches(1e-6);
    assert_matches(1e6);
}

#[test]
fn boxes_of_1e25_and_1e30_units_match_the_reference() {
    assert_matches(1e25);
    assert_matches(1e30);
}

/// A unit quad with a triangle 1e-6 across floating 1e-3 above its middle.
fn quad_and_speck() -> Scene {
    let e = 1e-6f32;
    let (cx, cy, z) = (0.5f32, 0.5f32, 1e-3f32);
    let positions = [
        [0.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [1.0, 1.0, 0.0],
        [cx, cy, z],
        [cx + e, cy, z],
        [cx, cy + e, z + e * 0.5],
    ];
    // Node rotation: the file's +y up, the quad in the file's x-y plane.
    let path = common::mesh_gltf(
        "scale_extremes",
        "quad-and-speck",
        &positions,
        &[0, 1, 2, 2, 1, 3, 4, 5, 6],
        4,
        serde_json::json!({}),
    );
    Scene::load(&SceneSource::Gltf {
        path,
        options: Default::default(),
    })
    .unwrap()
}

#[test]
fn a_speck_next_to_the_whole_model_matches_the_reference() {
    let scene = quad_and_speck();
    let ctx = common::validated_context();
    let (w, h) = (96, 64);
    let mut renderer = Renderer::new(&ctx, w, h).unwrap();
    let world = WorldMesh::of_scene(&scene).unwrap();
    let reference = ReferenceMesh::of_scene(&scene)
        .unwrap()
        .with_sub_pixel_bits(ctx.info().limits.sub_pixel_precision_bits);
    let style = Style::cross_hatch(16, 4, 3).unwrap();
    let settings = HatchSettings {
        light_dir: [0.2, -1.0, 1.2],
        ambient: 0.25,
        base_color: scene.base_color,
        ..HatchSettings::default()
    };
    // The speck's centre in the scene frame (z up: the file's (x, y, z) is
    // (x, -z, y)), seen from 3e-6 away, and the framing view.
    let speck = DVec3::new(0.5 + 3e-7, -1e-3, 0.5 + 3e-7);
    let close = Camera::look_at(
        speck + DVec3::new(1.0, -2.0, 0.7).normalize() * 3e-6,
        speck,
        DVec3::Z,
        &Lens {
            fov_y: 40f64.to_radians(),
            near: 1e-7,
            far: 3.0,
        },
        w,
        h,
    );
    for (camera, label) in [
        (scene.camera(w, h, 0.0, 0.0, 0.0), "framing"),
        (close, "close"),
    ] {
        let (frame, _) = renderer
            .render_world(&ctx, &world, None, &style, &camera, &settings)
            .unwrap();
        let expected = reference.render(&style, renderer.stroke_textures(), &settings, &camera);
        let cmp = common::compare_with_reference("scale_extremes", label, &frame.image, &expected);
        println!("speck {label}: {cmp:?}");
        assert!(common::within_tolerance(&cmp), "{label}: {cmp:?}");
        assert!(cmp.pixels > (w * h / 8) as usize, "{label}: {cmp:?}");
    }
    common::assert_validation_clean(&ctx);
    renderer.destroy(&ctx);
}

/// A vertex at 3.4e38 (issue 27 item 8): listed but unused, it does not move the
/// framing (the bounding sphere holds the vertices the triangles use), and the
/// triangle renders and matches the reference; used in a sliver triangle 1 unit
/// wide and 3.4e38 long, nothing covers a pixel centre and the tool says so
/// (non-zero, nothing written) instead of writing a blank image.
#[test]
fn a_vertex_at_3_4e38() {
    let positions = [
        [0.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [3.4e38, 0.0, 0.0],
    ];
    let dir = common::artifact_dir("scale_extremes");
    let unused = common::mesh_gltf(
        "scale_extremes",
        "far-unused",
        &positions,
        &[0, 1, 2],
        4,
        serde_json::json!({}),
    );
    let output = common::succeeded(
        common::rptam()
            .args([
                "render", "--width", "160", "--height", "120", "--json", "--model",
            ])
            .arg(&unused)
            .arg("--out")
            .arg(dir.join("far-unused.png"))
            .arg("--reference")
            .arg(dir.join("far-unused-reference.png")),
    );
    let report: serde_json::Value = serde_json::from_slice(&output.stdout).unwrap();
    let cmp = &report["reference"];
    assert!(cmp["within_2"].as_f64().unwrap() >= 0.999, "{cmp}");
    assert!(cmp["pixels"].as_u64().unwrap() > 160 * 120 / 20, "{cmp}");
    let sliver = common::mesh_gltf(
        "scale_extremes",
        "far-sliver",
        &positions,
        &[0, 1, 2, 1, 3, 2],
        4,
        serde_json::json!({}),
    );
    let out = dir.join("far-sliver.png");
    let _ = std::fs::remove_file(&out);
    let output = common::rptam()
        .args(["render", "--width", "160", "--height", "120", "--model"])
        .arg(&sliver)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(
        !output.status.success() && stderr.contains("nothing to see"),
        "{stderr}"
    );
    assert!(!out.exists());
}
