//! Animations, skins and morph targets (issue 25): poses evaluated in f64 against
//! their closed forms, broken animation data refused, `render --time`, and the GPU
//! drawing a posed model as the f64 reference does.

mod common;

use std::path::PathBuf;

use common::rig::{rig_json, strip, Builder, COLUMNS, ROWS};
use glam::{DMat4, DQuat, DVec3};
use rptam::model::{load, LoadOptions, Model};
use serde_json::{json, Value};

fn write(name: &str, json: &Value) -> PathBuf {
    let path = common::artifact_dir("posing").join(format!("{name}.gltf"));
    std::fs::write(&path, serde_json::to_vec(json).unwrap()).unwrap();
    path
}

fn load_rig(name: &str) -> Model {
    load(&write(name, &rig_json(|_, _| {})), &LoadOptions::default()).unwrap()
}

/// The strip's vertex `k` at joint 2's rotation `angle` about z (closed form of
/// linear blend skinning with weights 1 - x/4 and x/4), in the file's world.
fn bent(k: usize, angle: f64) -> DVec3 {
    let (p, _, _, w) = strip();
    let p = DVec3::from_array(p[k].map(f64::from));
    let w1 = f64::from(w[4 * k + 1]);
    let c = DVec3::new(2.0, 0.0, 0.0);
    let rotated = DQuat::from_rotation_z(angle) * (p - c) + c;
    p * (1.0 - w1) + rotated * w1
}

const STRIP: usize = ROWS * COLUMNS;

fn world(model: &Model, positions: &[DVec3], k: usize) -> DVec3 {
    positions[k] + DVec3::from_array(model.origin)
}

#[test]
fn skin_bends_the_strip_in_f64() {
    let model = load_rig("skin");
    let rig = model.rig.clone().expect("a rig");
    assert_eq!(rig.animations().len(), 4);
    // The skin ignores node 0's translation by 100 (whose placement anchors the
    // model frame): the rest pose is the bind pose.
    assert_eq!(model.origin, [100.0, 0.0, 0.0]);
    for k in 0..STRIP {
        assert!((world(&model, &model.positions, k) - bent(k, 0.0)).length() < 1e-12);
    }
    let bend = rig.find("bend").unwrap();
    for (time, angle) in [
        (0.5, std::f64::consts::FRAC_PI_4),
        (1.0, std::f64::consts::FRAC_PI_2),
        (3.0, std::f64::consts::FRAC_PI_2),
        (-1.0, 0.0),
    ] {
        let pose = rig.pose(Some(bend), time);
        for k in 0..STRIP {
            let e = (world(&model, &pose.positions, k) - bent(k, angle)).length();
            // f32 key rotations: about 1e-7 of a unit.
            assert!(e < 1e-6, "t {time} vertex {k}: off by {e}");
        }
        // Negative control: the bent tip is far from the rest tip.
        if angle > 0.5 {
            let tip = STRIP - 1;
            assert!((world(&model, &pose.positions, tip) - bent(tip, 0.0)).length() > 0.5);
        }
        // The tangent frame follows: dP/du of the last column is joint 2's x axis
        // bent by the angle (its weight is 1 there... up to the blend).
        let tu = pose.tangent_u[STRIP - 1];
        assert!(tu.is_finite() && tu.length() > 0.1);
    }
}

#[test]
fn node_animations_step_linear_and_cubic() {
    let model = load_rig("trs");
    let rig = model.rig.clone().unwrap();
    let slide = rig.find("slide").unwrap();
    assert_eq!(rig.find("1").unwrap(), slide);
    // STEP: the key at or before the time; before the first and after the last
    // the end values.
    for (time, y) in [
        (-1.0, 0.0),
        (0.0, 0.0),
        (0.99, 0.0),
        (1.5, 1.0),
        (2.0, 2.0),
        (9.0, 2.0),
    ] {
        let pose = rig.pose(Some(slide), time);
        for k in 0..STRIP {
            let expected = bent(k, 0.0) + DVec3::new(0.0, y, 0.0);
            assert!(
                (world(&model, &pose.positions, k) - expected).length() < 1e-12,
                "t {time}"
            );
        }
    }
    // CUBICSPLINE scale of node 3 at s = 0.5: v0 (1) h00 + dt b0 (2) h10 + v1 (2) h01
    // = 0.5 + 0.25 + 1 = 1.75.
    let grow = rig.find("grow").unwrap();
    let pose = rig.pose(Some(grow), 0.5);
    let quad = STRIP;
    let p = world(&model, &pose.positions, quad + 3);
    // The last quad vertex (1, 1, 0.25 by the default morph weight), scaled.
    let expected = DVec3::new(1.75, -2.0 + 1.75, 0.25 * 1.75);
    assert!((p - expected).length() < 1e-12, "{p} vs {expected}");
}

#[test]
fn morph_weights_animate() {
    let model = load_rig("morph");
    let rig = model.rig.clone().unwrap();
    // Rest: the mesh's default weight 0.25.
    assert!((world(&model, &model.positions, STRIP + 3).z - 0.25).abs() < 1e-12);
    let morph = rig.find("morph").unwrap();
    for (time, w) in [(0.0, 0.0), (0.25, 0.25), (0.5, 0.5), (1.0, 1.0), (2.0, 1.0)] {
        let pose = rig.pose(Some(morph), time);
        let z = world(&model, &pose.positions, STRIP + 3).z;
        assert!((z - w).abs() < 1e-12, "t {time}: z {z}");
        // The other vertices stay.
        assert!(world(&model, &pose.positions, STRIP).z.abs() < 1e-12);
    }
}

#[test]
fn unknown_animation_lists_the_names() {
    let model = load_rig("names");
    let err = model.rig.unwrap().find("walk").unwrap_err();
    assert!(
        err.contains("0 (\"bend\")") && err.contains("3 (\"morph\")"),
        "{err}"
    );
}

/// Loads the file with `edit` applied and returns the error message.
fn refused(name: &str, edit: impl FnOnce(&mut Value, &mut Builder)) -> String {
    let path = write(name, &rig_json(edit));
    load(&path, &LoadOptions::default())
        .unwrap_err()
        .to_string()
}

#[test]
fn broken_animation_data_is_refused_with_the_accessor_named() {
    let e = refused("times", |root, b| {
        let t = b.floats(&[0.0, 1.0, 1.0], "SCALAR", 1);
        root["animations"][1]["samplers"][0]["input"] = json!(t);
    });
    assert!(
        e.contains("animations[1].samplers[0]") && e.contains("strictly increasing"),
        "{e}"
    );
    let e = refused("joint", |root, b| {
        let (p, ..) = strip();
        let joints: Vec<u8> = (0..p.len())
            .flat_map(|_| [0u16, 7, 0, 0])
            .flat_map(|j| j.to_le_bytes())
            .collect();
        let a = b.push(&joints, 5123, p.len(), "VEC4", json!({}));
        root["meshes"][0]["primitives"][0]["attributes"]["JOINTS_0"] = json!(a);
    });
    assert!(
        e.contains("JOINTS_0 accessor") && e.contains("joint 7") && e.contains("2 joints"),
        "{e}"
    );
    let e = refused("output", |root, b| {
        let v = b.floats(&[0.0, 0.0, 0.0], "VEC3", 3);
        root["animations"][1]["samplers"][0]["output"] = json!(v);
    });
    assert!(e.contains("output accessor") && e.contains("need 3"), "{e}");
    let e = refused("negative", |root, b| {
        let (p, ..) = strip();
        let w: Vec<f32> = (0..p.len()).flat_map(|_| [1.5, -0.5, 0.0, 0.0]).collect();
        let a = b.floats(&w, "VEC4", 4);
        root["meshes"][0]["primitives"][0]["attributes"]["WEIGHTS_0"] = json!(a);
    });
    assert!(
        e.contains("WEIGHTS_0 accessor") && e.contains("not negative"),
        "{e}"
    );
    let e = refused("targets", |root, _| {
        let targets: Vec<Value> = (0..65).map(|_| json!({"POSITION": 0})).collect();
        root["meshes"][1]["primitives"][0]["targets"] = json!(targets);
    });
    assert!(
        e.contains("morph targets") && e.contains("limit of 64"),
        "{e}"
    );
    // Negative control: the unedited file loads.
    assert!(load(
        &write("valid", &rig_json(|_, _| {})),
        &LoadOptions::default()
    )
    .is_ok());
}

#[test]
fn non_unit_rotation_keys_are_normalized() {
    let path = write(
        "unit",
        &rig_json(|root, b| {
            let q = DQuat::from_rotation_z(std::f64::consts::FRAC_PI_2) * 3.0;
            let v = b.floats(
                &[
                    0.0, 0.0, 0.0, 2.0, q.x as f32, q.y as f32, q.z as f32, q.w as f32,
                ],
                "VEC4",
                4,
            );
            root["animations"][0]["samplers"][0]["output"] = json!(v);
        }),
    );
    let model = load(&path, &LoadOptions::default()).unwrap();
    let pose = model.rig.clone().unwrap().pose(Some(0), 1.0);
    let tip = STRIP - 1;
    assert!(
        (world(&model, &pose.positions, tip) - bent(tip, std::f64::consts::FRAC_PI_2)).length()
            < 1e-6
    );
}

#[test]
fn render_time_still_and_animation() {
    let path = write("cli", &rig_json(|_, _| {}));
    let dir = common::artifact_dir("posing");
    let out = dir.join("still.png");
    let json = common::succeeded(
        common::rptam()
            .args([
                "render",
                "--width",
                "96",
                "--height",
                "72",
                "--time",
                "0.5",
                "--animation",
                "bend",
                "--json",
                "--model",
            ])
            .arg(&path)
            .arg("--out")
            .arg(&out),
    );
    let report: Value = serde_json::from_slice(&json.stdout).unwrap();
    assert!(report["ink"].as_f64().unwrap() > 0.0);
    let gif = dir.join("bend.gif");
    let _ = std::fs::remove_dir_all(dir.join("bend-frames"));
    common::succeeded(
        common::rptam()
            .args([
                "render", "--width", "64", "--height", "48", "--time", "0:1", "--frames", "3",
                "--model",
            ])
            .arg(&path)
            .arg("--out")
            .arg(&gif),
    );
    assert!(gif.exists());
    let frames: Vec<_> = std::fs::read_dir(dir.join("bend-frames"))
        .unwrap()
        .collect();
    assert_eq!(frames.len(), 3);
    // Errors: an unknown animation, --time on the teapot, FROM:TO without --frames.
    for (args, message) in [
        (
            vec!["--animation", "walk", "--time", "0"],
            "no animation is named or numbered",
        ),
        (vec!["--time", "0:1"], "give --frames"),
        (vec!["--animation", "bend"], "give --time"),
    ] {
        let o = common::rptam()
            .args(["render", "--width", "32", "--height", "24"])
            .args(&args)
            .arg("--model")
            .arg(&path)
            .arg("--out")
            .arg(dir.join("x.png"))
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert!(
            !o.status.success() && stderr.contains(message),
            "{args:?}: {stderr}"
        );
    }
    let o = common::rptam()
        .args(["render", "--time", "1", "--out"])
        .arg(dir.join("y.png"))
        .output()
        .unwrap();
    assert!(!o.status.success() && String::from_utf8_lossy(&o.stderr).contains("--time"));
}

/// GPU rendering of posed scenes (the camera-relative path) and their f64
/// reference, one validated context.
struct Gpu {
    ctx: rptam::gpu::Context,
    renderer: rptam::hatch::Renderer,
    style: rptam::style::Style,
    settings: rptam::hatch::HatchSettings,
}

const W: u32 = 160;
const H: u32 = 120;

impl Gpu {
    fn new() -> Self {
        let ctx = common::validated_context();
        let renderer = rptam::hatch::Renderer::new(&ctx, W, H).unwrap();
        Self {
            ctx,
            renderer,
            style: rptam::style::Style::cross_hatch(16, 4, 3).unwrap(),
            settings: rptam::hatch::HatchSettings {
                light_dir: [0.2, -1.0, 1.2],
                ambient: 0.25,
                base_color: [1.0; 3],
                ..rptam::hatch::HatchSettings::default()
            },
        }
    }

    /// The GPU image of `mesh` (f64 `positions`) from `camera`, and the f64
    /// reference's comparison with it.
    fn render(
        &mut self,
        mesh: &rptam::mesh::Mesh,
        positions: &[DVec3],
        camera: &rptam::camera::Camera,
        label: &str,
    ) -> (image::RgbaImage, rptam::reference::Comparison) {
        let world =
            rptam::view_mesh::WorldMesh::with_positions(mesh, positions, DMat4::IDENTITY).unwrap();
        let (frame, _) = self
            .renderer
            .render_world(&self.ctx, &world, None, &self.style, camera, &self.settings)
            .unwrap();
        let reference =
            rptam::reference::ReferenceMesh::with_positions(mesh, positions, DMat4::IDENTITY)
                .unwrap()
                .with_sub_pixel_bits(self.ctx.info().limits.sub_pixel_precision_bits)
                .render(
                    &self.style,
                    self.renderer.stroke_textures(),
                    &self.settings,
                    camera,
                );
        let cmp = common::compare_with_reference("posing", label, &frame.image, &reference);
        common::assert_validation_clean(&self.ctx);
        (frame.image, cmp)
    }
}

fn rig_scene(name: &str) -> rptam::scene::Scene {
    rptam::scene::Scene::load(&rptam::scene::SceneSource::Gltf {
        path: write(name, &rig_json(|_, _| {})),
        options: Default::default(),
    })
    .unwrap()
}

/// A camera facing the strip and the quad (the scene's x-z plane, z up, seen
/// from -y).
fn framing(scene: &rptam::scene::Scene) -> rptam::camera::Camera {
    let o = DVec3::from_array(scene.origin);
    let target = DVec3::new(2.0, 0.0, 0.6) - o;
    let lens = rptam::camera::Lens {
        fov_y: 60f64.to_radians(),
        near: 0.1,
        far: 100.0,
    };
    rptam::camera::Camera::look_at(
        target - DVec3::new(0.5, 3.8, 0.0),
        target,
        DVec3::Z,
        &lens,
        W,
        H,
    )
}

#[test]
fn posed_meshes_match_the_f64_reference() {
    let scene = rig_scene("gpu_reference");
    let camera = framing(&scene);
    let mut gpu = Gpu::new();
    let (rest, _) = gpu.render(&scene.mesh, &scene.positions, &camera, "rest");
    for (animation, time) in [("bend", 0.75), ("grow", 0.5), ("morph", 1.0)] {
        let a = scene.rig.as_ref().unwrap().find(animation).unwrap();
        let (mesh, positions) = scene.posed(Some(a), time).unwrap();
        let (image, cmp) = gpu.render(&mesh, &positions, &camera, animation);
        assert!(
            common::within_tolerance(&cmp),
            "{animation} at {time}: {cmp:?}"
        );
        assert!(cmp.covered > 1000, "{animation}: {cmp:?}");
        // The pose shows: the rest pose's image differs.
        let differ = image
            .pixels()
            .zip(rest.pixels())
            .filter(|(a, b)| a.0[0].abs_diff(b.0[0]) > 8)
            .count();
        assert!(differ > 200, "{animation}: only {differ} pixels changed");
    }
}

/// Per pixel centre, the triangle and barycentrics (of its 2nd and 3rd vertex) the
/// ray meets first, on `positions`.
fn hits(
    camera: &rptam::camera::Camera,
    mesh: &rptam::mesh::Mesh,
    positions: &[DVec3],
) -> Vec<Option<(usize, f64, f64)>> {
    let inv = camera.view_proj().inverse();
    let eye = camera.eye();
    let tris: Vec<[usize; 3]> = mesh
        .indices
        .chunks_exact(3)
        .map(|t| [t[0] as usize, t[1] as usize, t[2] as usize])
        .collect();
    let mut out = Vec::new();
    for y in 0..H {
        for x in 0..W {
            let ndc = |z: f64| {
                let p = inv
                    * glam::DVec4::new(
                        (f64::from(x) + 0.5) / f64::from(W) * 2.0 - 1.0,
                        (f64::from(y) + 0.5) / f64::from(H) * 2.0 - 1.0,
                        z,
                        1.0,
                    );
                p.truncate() / p.w
            };
            let dir = (ndc(0.5) - eye).normalize();
            let mut best: Option<(f64, usize, f64, f64)> = None;
            for (k, t) in tris.iter().enumerate() {
                let [a, b, c] = t.map(|i| positions[i]);
                let (e1, e2) = (b - a, c - a);
                let p = dir.cross(e2);
                let det = e1.dot(p);
                if det.abs() < 1e-14 {
                    continue;
                }
                let s = eye - a;
                let u = s.dot(p) / det;
                let q = s.cross(e1);
                let v = dir.dot(q) / det;
                let d = e2.dot(q) / det;
                if u >= 0.0 && v >= 0.0 && u + v <= 1.0 && d > 0.0 && best.is_none_or(|b| d < b.0) {
                    best = Some((d, k, u, v));
                }
            }
            out.push(best.map(|(_, k, u, v)| (k, u, v)));
        }
    }
    out
}

/// Mean |ink(t1) - ink(t0) at the surface point| over pixels that show the surface
/// in both (`points_t0` places each t1 pixel's material point in frame t0), and
/// the same with frame t0 sampled [`SHIFT`] away (unrelated patterns): their
/// ratio is the motion coherence of the metrics of `rptam bench --coherence`.
const SHIFT: (f64, f64) = (23.0, 13.0);

fn coherence(
    camera: &rptam::camera::Camera,
    t0: &image::RgbaImage,
    t1: &image::RgbaImage,
    covered0: &[Option<(usize, f64, f64)>],
    hits1: &[Option<(usize, f64, f64)>],
    mesh: &rptam::mesh::Mesh,
    points_t0: &[DVec3],
) -> (f64, usize) {
    let ink =
        |img: &image::RgbaImage, x: u32, y: u32| 1.0 - f64::from(img.get_pixel(x, y).0[0]) / 255.0;
    let sample = |x: f64, y: f64| -> Option<f64> {
        let (x0, y0) = (x.floor(), y.floor());
        if x0 < 0.0 || y0 < 0.0 || x0 + 1.0 >= f64::from(W) || y0 + 1.0 >= f64::from(H) {
            return None;
        }
        let (xi, yi) = (x0 as u32, y0 as u32);
        for (dx, dy) in [(0, 0), (1, 0), (0, 1), (1, 1)] {
            covered0[((yi + dy) * W + xi + dx) as usize]?;
        }
        let (fx, fy) = (x - x0, y - y0);
        Some(
            (ink(t0, xi, yi) * (1.0 - fx) + ink(t0, xi + 1, yi) * fx) * (1.0 - fy)
                + (ink(t0, xi, yi + 1) * (1.0 - fx) + ink(t0, xi + 1, yi + 1) * fx) * fy,
        )
    };
    let vp = camera.view_proj();
    let (mut same, mut other, mut n) = (0.0, 0.0, 0usize);
    for (i, hit) in hits1.iter().enumerate() {
        let Some((k, u, v)) = *hit else { continue };
        let t = &mesh.indices[3 * k..3 * k + 3];
        let p = points_t0[t[0] as usize] * (1.0 - u - v)
            + points_t0[t[1] as usize] * u
            + points_t0[t[2] as usize] * v;
        let clip = vp * p.extend(1.0);
        let x = (clip.x / clip.w + 1.0) * 0.5 * f64::from(W) - 0.5;
        let y = (clip.y / clip.w + 1.0) * 0.5 * f64::from(H) - 0.5;
        let (Some(a), Some(b)) = (sample(x, y), sample(x + SHIFT.0, y + SHIFT.1)) else {
            continue;
        };
        let here = ink(t1, i as u32 % W, i as u32 / W);
        same += (here - a).abs();
        other += (here - b).abs();
        n += 1;
    }
    (same / other.max(1e-12), n)
}

#[test]
fn strokes_move_with_the_skinned_surface() {
    let scene = rig_scene("gpu_coherence");
    let camera = framing(&scene);
    let bend = scene.rig.as_ref().unwrap().find("bend").unwrap();
    let mut gpu = Gpu::new();
    let (mesh0, p0) = scene.posed(Some(bend), 0.5).unwrap();
    let (mesh1, p1) = scene.posed(Some(bend), 0.6).unwrap();
    let (img0, _) = gpu.render(&mesh0, &p0, &camera, "coherence0");
    let (img1, _) = gpu.render(&mesh1, &p1, &camera, "coherence1");
    let hits0 = hits(&camera, &mesh0, &p0);
    let hits1 = hits(&camera, &mesh1, &p1);
    // Warped by the skin's known motion (each material point's position at t0).
    let (warped, n) = coherence(&camera, &img0, &img1, &hits0, &hits1, &mesh1, &p0);
    // Negative control: as if the surface had not moved (the t1 positions).
    let (still, m) = coherence(&camera, &img0, &img1, &hits0, &hits1, &mesh1, &p1);
    // The rigid reference: the quad scaled by a node animation (a similarity, its
    // strokes glued to its UVs); the same measure for that known motion.
    let grow = scene.rig.as_ref().unwrap().find("grow").unwrap();
    let (mesh2, p2) = scene.posed(Some(grow), 0.5).unwrap();
    let (mesh3, p3) = scene.posed(Some(grow), 0.55).unwrap();
    let (img2, _) = gpu.render(&mesh2, &p2, &camera, "rigid0");
    let (img3, _) = gpu.render(&mesh3, &p3, &camera, "rigid1");
    let (rigid, r) = coherence(
        &camera,
        &img2,
        &img3,
        &hits(&camera, &mesh2, &p2),
        &hits(&camera, &mesh3, &p3),
        &mesh3,
        &p2,
    );
    eprintln!("motion coherence: skinned {warped:.3} over {n} pixels, unwarped {still:.3} over {m}, rigid {rigid:.3} over {r}");
    assert!(n > 500 && m > 500 && r > 500, "{n} {m} {r}");
    // Measured (lavapipe): skinned 0.14, unwarped 0.51, rigid 0.03. The skinned
    // residual is above the rigid one by the level of detail following the blend's
    // stretch; far below the unwarped one.
    assert!(
        warped < 0.3,
        "skinned strokes do not follow the surface: {warped}"
    );
    assert!(
        still > 2.5 * warped,
        "negative control: unwarped {still} vs warped {warped}"
    );
    assert!(warped < rigid + 0.2, "skinned {warped} vs rigid {rigid}");
}

/// The offset ladder's precision holds while posing: the rig under a root node
/// translated by (1e12, 5e11, -2.5e11) poses, relative to its model frame, as the
/// rig at the origin does (skin and node animation alike), within 1e-9 units where
/// f64 alone spaces its numbers 1.2e-4 apart.
#[test]
fn far_from_the_origin_poses_as_at_it() {
    let near = load_rig("near");
    let far_json = rig_json(|root, _| {
        let nodes = root["nodes"].as_array_mut().unwrap();
        nodes.push(json!({"translation": [1e12, 5e11, -2.5e11], "children": [0, 1, 3]}));
        root["scenes"] = json!([{"nodes": [4]}]);
    });
    let far = load(&write("far", &far_json), &LoadOptions::default()).unwrap();
    assert_eq!(far.origin, [1e12 + 100.0, 5e11, -2.5e11]);
    for (animation, time) in [(None, 0.0), (Some(0), 0.7), (Some(2), 0.3)] {
        let a = near.rig.as_ref().unwrap().pose(animation, time);
        let b = far.rig.as_ref().unwrap().pose(animation, time);
        for (k, (p, q)) in a.positions.iter().zip(&b.positions).enumerate() {
            assert!(
                (*p - *q).length() < 1e-9,
                "{animation:?} at {time}, vertex {k}: {p} vs {q}"
            );
        }
    }
}
