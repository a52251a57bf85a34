//! Animations, skins and morph targets (issue 25): poses evaluated in f64 against
//! their closed forms, quantized joints, weights and keys decoded exactly, broken
//! animation data refused, `render --time`, the GPU drawing a posed model as the
//! f64 reference does, and its strokes moving with a skinned surface (the motion
//! coherence of `rptam bench --coherence`).

mod common;

use std::path::PathBuf;

use common::rig::{rig_json, strip, Builder, COLUMNS, ROWS};
use glam::{DMat4, DQuat, DVec3};
use rptam::model::{load, LoadOptions, Model};
use rptam::reference::coherence::{ink, warp_deforming, Shot, Warp};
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
    let (_, _, _, w) = strip();
    bent_with(k, angle, f64::from(w[4 * k + 1]))
}

/// [`bent`] with joint 2's weight `w1` at vertex `k` (joint 1's 1 - w1).
fn bent_with(k: usize, angle: f64, w1: f64) -> DVec3 {
    let (p, ..) = strip();
    let p = DVec3::from_array(p[k].map(f64::from));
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

/// The largest value of an integer glTF component type, and its smallest.
fn range(component: u32) -> (i64, i64) {
    match component {
        5120 => (127, -128),
        5121 => (255, 0),
        5122 => (32767, -32768),
        5123 => (65535, 0),
        _ => panic!("component type {component}"),
    }
}

/// What the specification decodes a normalized component `c` to:
/// `max(c / MAX, -1)`.
fn decoded(component: u32, c: i64) -> f64 {
    (c as f64 / range(component).0 as f64).max(-1.0)
}

fn load_json(name: &str, json: &Value) -> Model {
    load(&write(name, json), &LoadOptions::default()).unwrap()
}

/// JOINTS_0 as unsigned bytes or shorts, WEIGHTS_0 as float or normalized
/// unsigned bytes or shorts: decoded exactly (the pose is linear blend skinning
/// with the weights c / MAX), and within half a quantization step of the weights
/// of the float file.
#[test]
fn quantized_joints_and_weights_pose_as_floats() {
    let (p, _, _, w) = strip();
    for (joints, weights) in [(5121, 5126), (5121, 5121), (5123, 5123), (5123, 5121)] {
        // Joint 2's weight quantized, joint 1's its complement: they sum to MAX,
        // as the specification asks of writers.
        // (The float file's own steps: those of unsigned shorts, for the bound.)
        let steps = range(if weights == 5126 { 5123 } else { weights }).0;
        let quantized: Vec<i64> = (0..p.len())
            .map(|k| (f64::from(w[4 * k + 1]) * steps as f64).round() as i64)
            .collect();
        let json = rig_json(|root, b| {
            let j: Vec<i64> = (0..p.len()).flat_map(|_| [0, 1, 0, 0]).collect();
            let j = b.ints(joints, &j, "VEC4", 4, false);
            let attributes = &mut root["meshes"][0]["primitives"][0]["attributes"];
            attributes["JOINTS_0"] = json!(j);
            if weights != 5126 {
                let max = range(weights).0;
                let v: Vec<i64> = quantized.iter().flat_map(|&q| [max - q, q, 0, 0]).collect();
                attributes["WEIGHTS_0"] = json!(b.ints(weights, &v, "VEC4", 4, true));
            }
        });
        let model = load_json(&format!("quantized_skin_{joints}_{weights}"), &json);
        let rig = model.rig.clone().unwrap();
        let mut largest = 0.0f64;
        for time in [0.5, 1.0] {
            let angle = std::f64::consts::FRAC_PI_2 * time;
            let pose = rig.pose(Some(0), time);
            for k in 0..STRIP {
                let w1 = if weights == 5126 {
                    f64::from(w[4 * k + 1])
                } else {
                    decoded(weights, quantized[k])
                };
                let at = world(&model, &pose.positions, k);
                // Exact decoding: off by the f32 key rotation only.
                let e = (at - bent_with(k, angle, w1)).length();
                assert!(e < 1e-6, "{joints}/{weights} t {time} vertex {k}: {e}");
                // The float file's pose: within half a step of the weight times
                // how far joint 2 moves the vertex.
                let float = bent(k, angle);
                let reach = (bent_with(k, angle, 1.0) - bent_with(k, angle, 0.0)).length();
                let step = 0.5 / steps as f64;
                let d = (at - float).length();
                assert!(
                    d <= step * reach + 1e-6,
                    "{joints}/{weights} vertex {k}: {d}"
                );
                largest = largest.max(d);
            }
        }
        // Negative control: byte weights do move the vertices off the float pose
        // (1/8 is not a multiple of 1/255).
        if weights == 5121 {
            assert!(largest > 1e-4, "{largest}");
        }
    }
}

/// Rotation keys as normalized signed and unsigned bytes and shorts decode as the
/// specification says (`max(c / MAX, -1)`, then normalized as every rotation key):
/// the poses are the closed form's at the decoded angles, and the float file's.
#[test]
fn quantized_rotation_keys_decode_exactly() {
    for component in [5120, 5122, 5121, 5123] {
        let (max, min) = range(component);
        let s = if max > 255 { 257 } else { 1 };
        // Key 0: signed types their most negative z (-1 after the clamp: -90
        // degrees about z), unsigned types the identity; key 1: z : w = 64 : 110.
        let keys = [
            0,
            0,
            if min < 0 { min } else { 0 },
            max,
            0,
            0,
            64 * s,
            110 * s,
        ];
        let angles = [
            2.0 * decoded(component, keys[2]).atan2(decoded(component, keys[3])),
            2.0 * (64.0f64).atan2(110.0),
        ];
        assert!(angles[0] <= 0.0 && angles[0] > -1.58, "{angles:?}");
        let json = rig_json(|root, b| {
            let v = b.ints(component, &keys, "VEC4", 4, true);
            root["animations"][0]["samplers"][0]["output"] = json!(v);
        });
        let model = load_json(&format!("quantized_rotation_{component}"), &json);
        // The float file with the decoded keys.
        let float_json = rig_json(|root, b| {
            let v: Vec<f32> = keys.iter().map(|&c| decoded(component, c) as f32).collect();
            root["animations"][0]["samplers"][0]["output"] = json!(b.floats(&v, "VEC4", 4));
        });
        let float = load_json(
            &format!("quantized_rotation_{component}_float"),
            &float_json,
        );
        for (time, angle) in [
            (0.0, angles[0]),
            (0.5, 0.5 * (angles[0] + angles[1])),
            (1.0, angles[1]),
        ] {
            let pose = model.rig.as_ref().unwrap().pose(Some(0), time);
            let float_pose = float.rig.as_ref().unwrap().pose(Some(0), time);
            for k in 0..STRIP {
                let at = world(&model, &pose.positions, k);
                let e = (at - bent(k, angle)).length();
                assert!(e < 1e-9, "type {component} t {time} vertex {k}: {e}");
                let d = (at - world(&float, &float_pose.positions, k)).length();
                assert!(
                    d < 1e-6,
                    "type {component} t {time} vertex {k}: {d} from the float file"
                );
            }
        }
    }
}

/// Morph weight keys as normalized signed and unsigned bytes and shorts: the
/// quad's raised vertex is at the decoded weight exactly, the float file's within
/// f32 rounding.
#[test]
fn quantized_morph_weight_keys_decode_exactly() {
    for component in [5120, 5122, 5121, 5123] {
        let (max, min) = range(component);
        let s = if max > 255 { 257 } else { 1 };
        let keys = [if min < 0 { min } else { 0 }, 100 * s];
        let json = rig_json(|root, b| {
            let v = b.ints(component, &keys, "SCALAR", 1, true);
            root["animations"][3]["samplers"][0]["output"] = json!(v);
        });
        let model = load_json(&format!("quantized_morph_{component}"), &json);
        let float_json = rig_json(|root, b| {
            let v: Vec<f32> = keys.iter().map(|&c| decoded(component, c) as f32).collect();
            root["animations"][3]["samplers"][0]["output"] = json!(b.floats(&v, "SCALAR", 1));
        });
        let float = load_json(&format!("quantized_morph_{component}_float"), &float_json);
        let [w0, w1] = keys.map(|c| decoded(component, c));
        for (time, weight) in [(0.0, w0), (0.5, 0.5 * (w0 + w1)), (1.0, w1)] {
            let z = |m: &Model| {
                let pose = m.rig.as_ref().unwrap().pose(Some(3), time);
                world(m, &pose.positions, STRIP + 3).z
            };
            assert!(
                (z(&model) - weight).abs() < 1e-12,
                "type {component} t {time}"
            );
            assert!(
                (z(&model) - z(&float)).abs() < 1e-7,
                "type {component} t {time}"
            );
        }
        if min < 0 {
            assert_eq!(w0, -1.0, "the most negative value decodes to -1");
        }
    }
}

/// Output types the specification does not allow are refused, naming the
/// accessor and what it should be: integer translations (not even normalized),
/// rotations that are integers but not normalized; joints that are normalized,
/// weights that are integers but not normalized.
#[test]
fn quantized_rig_data_outside_the_specification_is_refused() {
    let e = refused("translation_i16", |root, b| {
        let v = b.ints(5122, &[0, 0, 0, 0, 1000, 0, 0, 2000, 0], "VEC3", 3, true);
        root["animations"][1]["samplers"][0]["output"] = json!(v);
    });
    assert!(
        e.contains("animations[1].samplers[0]")
            && e.contains("normalized signed short")
            && e.contains("translation keys must be float"),
        "{e}"
    );
    let e = refused("rotation_int", |root, b| {
        let v = b.ints(5122, &[0, 0, 0, 1, 0, 0, 1, 1], "VEC4", 4, false);
        root["animations"][0]["samplers"][0]["output"] = json!(v);
    });
    assert!(
        e.contains("output accessor")
            && e.contains("component type signed short")
            && e.contains("rotation keys must be float or normalized"),
        "{e}"
    );
    let (p, ..) = strip();
    let e = refused("joints_normalized", |root, b| {
        let j: Vec<i64> = (0..p.len()).flat_map(|_| [0, 1, 0, 0]).collect();
        let j = b.ints(5121, &j, "VEC4", 4, true);
        root["meshes"][0]["primitives"][0]["attributes"]["JOINTS_0"] = json!(j);
    });
    assert!(
        e.contains("JOINTS_0 accessor") && e.contains("normalized unsigned byte"),
        "{e}"
    );
    let e = refused("weights_int", |root, b| {
        let w: Vec<i64> = (0..p.len()).flat_map(|_| [1, 0, 0, 0]).collect();
        let w = b.ints(5121, &w, "VEC4", 4, false);
        root["meshes"][0]["primitives"][0]["attributes"]["WEIGHTS_0"] = json!(w);
    });
    assert!(
        e.contains("WEIGHTS_0 accessor") && e.contains("component type unsigned byte;"),
        "{e}"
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
    framing_at(scene, DVec3::new(2.0, 0.0, 0.6), 3.8)
}

/// A camera `distance` in front of `target` (file coordinates), facing the strip.
fn framing_at(scene: &rptam::scene::Scene, target: DVec3, distance: f64) -> rptam::camera::Camera {
    let o = DVec3::from_array(scene.origin);
    let target = target - o;
    let lens = rptam::camera::Lens {
        fov_y: 60f64.to_radians(),
        near: 0.1,
        far: 100.0,
    };
    rptam::camera::Camera::look_at(
        target - DVec3::new(0.5 * distance / 3.8, distance, 0.0),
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

/// A rig file quantized throughout (unsigned byte joints, normalized unsigned
/// short weights, normalized signed short rotation keys, normalized signed byte
/// morph weight keys) poses as the float file does, and its skinned pose draws on
/// the GPU, validation-clean, as its f64 reference does.
#[test]
fn quantized_rig_draws_as_its_f64_reference() {
    let (p, _, _, w) = strip();
    let json = rig_json(|root, b| {
        let j: Vec<i64> = (0..p.len()).flat_map(|_| [0, 1, 0, 0]).collect();
        let q: Vec<i64> = (0..p.len())
            .flat_map(|k| {
                let w1 = (f64::from(w[4 * k + 1]) * 65535.0).round() as i64;
                [65535 - w1, w1, 0, 0]
            })
            .collect();
        let (j, q) = (
            b.ints(5121, &j, "VEC4", 4, false),
            b.ints(5123, &q, "VEC4", 4, true),
        );
        let attributes = &mut root["meshes"][0]["primitives"][0]["attributes"];
        attributes["JOINTS_0"] = json!(j);
        attributes["WEIGHTS_0"] = json!(q);
        let half = (std::f64::consts::FRAC_1_SQRT_2 * 32767.0).round() as i64;
        let r = b.ints(5122, &[0, 0, 0, 32767, 0, 0, half, half], "VEC4", 4, true);
        root["animations"][0]["samplers"][0]["output"] = json!(r);
        let m = b.ints(5120, &[0, 127], "SCALAR", 1, true);
        root["animations"][3]["samplers"][0]["output"] = json!(m);
    });
    let scene = rptam::scene::Scene::load(&rptam::scene::SceneSource::Gltf {
        path: write("gpu_quantized", &json),
        options: Default::default(),
    })
    .unwrap();
    let float = rig_scene("gpu_quantized_float");
    let camera = framing(&scene);
    let mut gpu = Gpu::new();
    // The morph keys' decoding is checked on the CPU above; the GPU draws the
    // skinned pose (joints, weights and rotation keys quantized).
    let bend = scene.rig.as_ref().unwrap().find("bend").unwrap();
    let (mesh, positions) = scene.posed(Some(bend), 0.75).unwrap();
    let (_, float_positions) = float.posed(Some(bend), 0.75).unwrap();
    // Half a step of the weights (1/131070) times how far joint 2 moves a vertex
    // (at most 4 units), and the keys' rounding (1/65534 of a unit quaternion, a
    // few times 1e-5 of a radian over 4 units).
    for (k, (q, f)) in positions.iter().zip(&float_positions).enumerate() {
        assert!((*q - *f).length() < 2e-4, "vertex {k}: {q} vs {f}");
    }
    let (_, cmp) = gpu.render(&mesh, &positions, &camera, "quantized-bend");
    assert!(
        common::within_tolerance(&cmp) && cmp.covered > 1000,
        "{cmp:?}"
    );
}

/// One frame of a posed scene for the motion-coherence metric of `rptam bench
/// --coherence` ([`rptam::reference::coherence`]): its shot (smoothed, as the bench
/// measures) and, per pixel, the mesh place its centre shows.
struct Frame {
    shot: Shot,
    places: Vec<Option<(usize, DVec3)>>,
    mesh: rptam::mesh::Mesh,
    positions: Vec<DVec3>,
    /// The triangles measured: the strip's unless changed.
    part: std::ops::Range<usize>,
}

/// The triangles of the strip (the first mesh; the quad's follow).
const STRIP_TRIANGLES: usize = 2 * (ROWS - 1) * (COLUMNS - 1);

impl Frame {
    /// Where the material point of each pixel of the measured part was in `pose`
    /// (the same triangle and barycentric weights on its positions); `None` off
    /// the part.
    fn points_in(&self, pose: &[DVec3]) -> Vec<Option<DVec3>> {
        self.places
            .iter()
            .map(|place| {
                let (k, w) = place.filter(|(k, _)| self.part.contains(k))?;
                let t = &self.mesh.indices[3 * k..3 * k + 3];
                Some(
                    pose[t[0] as usize] * w.x
                        + pose[t[1] as usize] * w.y
                        + pose[t[2] as usize] * w.z,
                )
            })
            .collect()
    }

    /// Per pixel, how far (log2) the map from UV to the screen stretches or
    /// shrinks from `earlier`'s pose to this one along the UV direction where it
    /// changes most (the level of detail follows it): per triangle, its corners
    /// projected (affine within the triangle, as at this size).
    fn level_change(&self, earlier: &Frame, camera: &rptam::camera::Camera) -> Vec<Option<f64>> {
        let vp = camera.view_proj();
        let screen = |q: DVec3| {
            let c = vp * q.extend(1.0);
            glam::DVec2::new(c.x / c.w * f64::from(W), c.y / c.w * f64::from(H)) * 0.5
        };
        let jacobian = |k: usize, p: &[DVec3]| {
            let t: [u32; 3] = self.mesh.indices[3 * k..3 * k + 3].try_into().unwrap();
            let s = t.map(|i| screen(p[i as usize]));
            let uv = t.map(|i| glam::DVec2::from(self.mesh.vertices[i as usize].uv.map(f64::from)));
            glam::DMat2::from_cols(s[1] - s[0], s[2] - s[0])
                * glam::DMat2::from_cols(uv[1] - uv[0], uv[2] - uv[0]).inverse()
        };
        self.places
            .iter()
            .map(|place| {
                let (k, _) = (*place)?;
                let (a, b) = (
                    jacobian(k, &earlier.positions),
                    jacobian(k, &self.positions),
                );
                Some((0..16).fold(0.0f64, |m, i| {
                    let h = glam::DVec2::from_angle(f64::from(i) * std::f64::consts::PI / 16.0);
                    m.max(((b * h).length() / (a * h).length()).log2().abs())
                }))
            })
            .collect()
    }
}

impl Gpu {
    /// The frame of `scene` at `time` of `animation` (GPU image, validation-clean;
    /// its correspondence from the f64 posed mesh).
    fn frame(
        &mut self,
        scene: &rptam::scene::Scene,
        animation: &str,
        time: f64,
        camera: &rptam::camera::Camera,
    ) -> Frame {
        let a = scene.rig.as_ref().unwrap().find(animation).unwrap();
        let (mesh, positions) = scene.posed(Some(a), time).unwrap();
        let world = rptam::view_mesh::WorldMesh::with_positions(&mesh, &positions, DMat4::IDENTITY)
            .unwrap();
        let (frame, _) = self
            .renderer
            .render_world(&self.ctx, &world, None, &self.style, camera, &self.settings)
            .unwrap();
        common::assert_validation_clean(&self.ctx);
        let reference =
            rptam::reference::ReferenceMesh::with_positions(&mesh, &positions, DMat4::IDENTITY)
                .unwrap();
        let shot = Shot {
            ink: ink(&frame.image),
            camera: *camera,
            offset: DVec3::ZERO,
            points: reference.surface_points(camera, &self.settings),
        };
        Frame {
            shot: shot.smoothed(),
            places: reference.surface_hits(camera),
            mesh,
            positions,
            part: 0..STRIP_TRIANGLES,
        }
    }
}

/// Motion coherence (the bench's: residual over unrelated, smoothed shots) from
/// `a` to `b` over the measured part's pixels ([`Frame::part`]) whose material
/// point is at `earlier` in `a`'s time, kept where `keep` holds; and the mean
/// on-screen distance (pixels) those points moved from `a` to `b`.
fn part_coherence(
    a: &Frame,
    b: &Frame,
    earlier: &[Option<DVec3>],
    keep: impl Fn(usize) -> bool,
) -> (Warp, f64) {
    let earlier: Vec<Option<DVec3>> = earlier
        .iter()
        .enumerate()
        .map(|(i, p)| p.filter(|_| keep(i)))
        .collect();
    let w = warp_deforming(&a.shot, &b.shot, &earlier).expect("pixels seen in both frames");
    let now = b.points_in(&b.positions);
    let (mut moved, mut n) = (0.0, 0usize);
    for (p, q) in earlier.iter().zip(&now) {
        if let (Some(p), Some(q)) = (p, q) {
            let (x0, y0, _) = a.shot.project(*p).unwrap();
            let (x1, y1, _) = b.shot.project(*q).unwrap();
            moved += (x1 - x0).hypot(y1 - y0);
            n += 1;
        }
    }
    (w, moved / n.max(1) as f64)
}

/// The strip skinned rigidly: every vertex on joint node 2 (weights 0, 1), so
/// "bend" turns the whole strip about (2, 0, 0) in its plane without stretching.
fn rigid_strip_scene() -> rptam::scene::Scene {
    let json = rig_json(|root, b| {
        let (p, ..) = strip();
        let w: Vec<f32> = (0..p.len()).flat_map(|_| [0.0, 1.0, 0.0, 0.0]).collect();
        let a = b.floats(&w, "VEC4", 4);
        root["meshes"][0]["primitives"][0]["attributes"]["WEIGHTS_0"] = json!(a);
    });
    rptam::scene::Scene::load(&rptam::scene::SceneSource::Gltf {
        path: write("gpu_coherence_rigid", &json),
        options: Default::default(),
    })
    .unwrap()
}

/// The skinned strip's strokes move with it: its motion coherence (the bench's
/// metric, through the exact correspondence of the posed f64 mesh: each pixel's
/// triangle and barycentrics, placed on the earlier pose) is near that of the same
/// strip turned rigidly at the same on-screen speed, and far below the unwarped
/// control's. What is left above the rigid figure is the level of detail
/// following the stretch of linear blend skinning (the blend shrinks the strip's
/// middle as it bends, by up to 0.2 octaves per 9 degrees): it sits where the
/// level of detail moves, and it shrinks with the step (a smooth change, no pop),
/// where the rigid figure (resampling the strokes) hardly does.
#[test]
fn strokes_move_with_the_skinned_surface() {
    let scene = rig_scene("gpu_coherence");
    // Closer than `framing`, so that the bent strip fills most of the image.
    let camera = framing_at(&scene, DVec3::new(1.8, 0.0, 1.2), 2.6);
    let mut gpu = Gpu::new();
    // Skinned: joint 2 turns from 45 degrees by 4.5 and by 9.
    let s: Vec<Frame> = [0.5, 0.55, 0.6]
        .map(|t| gpu.frame(&scene, "bend", t, &camera))
        .into();
    // The fairest rigid comparison: the same strip, lighting and camera, turned
    // rigidly from 9 degrees by 2.025 and by 4.05, which moves its pixels as far
    // on screen per step.
    let rigid_scene = rigid_strip_scene();
    let r: Vec<Frame> = [0.1, 0.1225, 0.145]
        .map(|t| gpu.frame(&rigid_scene, "bend", t, &camera))
        .into();
    let all = |_| true;
    let warped =
        |f: &[Frame], b: usize| part_coherence(&f[0], &f[b], &f[b].points_in(&f[0].positions), all);
    // Negative control: as if the surface had not moved (the later positions).
    let unwarped = |f: &[Frame], b: usize| {
        part_coherence(&f[0], &f[b], &f[b].points_in(&f[b].positions), all).0
    };
    let mut figures = Vec::new();
    for step in [1, 2] {
        let ((skinned, skinned_speed), (rigid, rigid_speed)) = (warped(&s, step), warped(&r, step));
        let (skinned_still, rigid_still) = (unwarped(&s, step), unwarped(&r, step));
        eprintln!(
            "step {step}: skinned {:.3} over {} px at {skinned_speed:.2} px, unwarped {:.3}; \
             rigid {:.3} over {} px at {rigid_speed:.2} px, unwarped {:.3}",
            skinned.coherence(),
            skinned.pixels,
            skinned_still.coherence(),
            rigid.coherence(),
            rigid.pixels,
            rigid_still.coherence(),
        );
        assert!(
            skinned.pixels > 2000 && rigid.pixels > 2000,
            "{skinned:?} {rigid:?}"
        );
        // The comparison is fair: the same on-screen speed within 10%.
        assert!(
            (skinned_speed / rigid_speed - 1.0).abs() < 0.1,
            "speeds {skinned_speed} vs {rigid_speed}"
        );
        for (w, still) in [(skinned, skinned_still), (rigid, rigid_still)] {
            assert!(
                still.coherence() > 3.0 * w.coherence(),
                "negative control: unwarped {still:?} vs warped {w:?}"
            );
        }
        figures.push((skinned.coherence(), rigid.coherence()));
    }
    // Measured (lavapipe, Mesa 22.3.6): 4.5 degrees, 2.1 px per step: skinned 0.069,
    // rigid 0.048, unwarped 0.33 and 0.60; 9 degrees, 4.2 px: skinned 0.126, rigid
    // 0.061, unwarped 0.48 and 0.82.
    let [(skinned, rigid), (skinned2, rigid2)] = figures[..] else {
        unreachable!()
    };
    assert!(
        skinned < 2.0 * rigid,
        "skinned {skinned:.3} vs rigid {rigid:.3}"
    );
    // The excess over rigid grows with the step (at least 2x for twice the step);
    // resampling, the rigid figure, much less.
    assert!(
        skinned2 - rigid2 > 2.0 * (skinned - rigid),
        "excess {:.3} at twice the step vs {:.3}",
        skinned2 - rigid2,
        skinned - rigid
    );
    assert!(rigid2 < 1.5 * rigid, "rigid {rigid:.3} then {rigid2:.3}");
    // At the larger step, the skinned pixels split by how much the level of detail
    // moves there: where it moves little, near the rigid figure; where more, above.
    let change = s[2].level_change(&s[0], &camera);
    let split = |low: bool| {
        part_coherence(&s[0], &s[2], &s[2].points_in(&s[0].positions), |i| {
            change[i].is_some_and(|c| (c < STRETCH) == low)
        })
        .0
    };
    let (low, high) = (split(true), split(false));
    eprintln!(
        "level of detail moving < {STRETCH} octaves: {:.3} over {} px; more: {:.3} over {} px",
        low.coherence(),
        low.pixels,
        high.coherence(),
        high.pixels
    );
    // Measured: 0.083 (1.36 times the rigid figure) over 1689 px, 0.174 over 1561 px.
    assert!(low.pixels > 500 && high.pixels > 500, "{low:?} {high:?}");
    assert!(
        low.coherence() < 1.6 * rigid2,
        "{low:?} vs rigid {rigid2:.3}"
    );
    assert!(
        high.coherence() > 1.5 * low.coherence(),
        "{high:?} vs {low:?}"
    );
}

/// The metric applies to morph targets as to skins: the quad morphed in its
/// own plane (sheared and stretched, each corner p moved by w (0.3 x + 0.4 y,
/// 0.2 y), so its lighting stays) keeps its strokes on it: its motion coherence is
/// far below the unwarped control's.
#[test]
fn strokes_move_with_the_morphing_surface() {
    let json = rig_json(|root, b| {
        let delta = b.positions(&[
            [0.0, 0.0, 0.0],
            [0.3, 0.0, 0.0],
            [0.4, 0.2, 0.0],
            [0.7, 0.2, 0.0],
        ]);
        root["meshes"][1]["primitives"][0]["targets"] = json!([{ "POSITION": delta }]);
    });
    let scene = rptam::scene::Scene::load(&rptam::scene::SceneSource::Gltf {
        path: write("gpu_coherence_morph", &json),
        options: Default::default(),
    })
    .unwrap();
    let camera = framing_at(&scene, DVec3::new(0.65, 0.0, -1.4), 1.5);
    let mut gpu = Gpu::new();
    let quad = STRIP_TRIANGLES..STRIP_TRIANGLES + 2;
    let [a, b] = [0.3, 0.5].map(|t| {
        let mut f = gpu.frame(&scene, "morph", t, &camera);
        f.part = quad.clone();
        f
    });
    let (warped, speed) = part_coherence(&a, &b, &b.points_in(&a.positions), |_| true);
    let (unwarped, _) = part_coherence(&a, &b, &b.points_in(&b.positions), |_| true);
    eprintln!(
        "morph: warped {:.3} over {} px at {speed:.2} px, unwarped {:.3}",
        warped.coherence(),
        warped.pixels,
        unwarped.coherence()
    );
    // Measured (lavapipe, Mesa 22.3.6): warped 0.107 over 1403 px at 4.8 px per
    // step, unwarped 0.944.
    assert!(warped.pixels > 1000 && speed > 2.0, "{warped:?} {speed}");
    assert!(
        unwarped.coherence() > 3.0 * warped.coherence(),
        "negative control: unwarped {unwarped:?} vs warped {warped:?}"
    );
}

/// The level-of-detail change (octaves, per step) that splits the skinned strip's
/// pixels in [`strokes_move_with_the_skinned_surface`]: the rigid turn's is below
/// 0.03, the blend's up to 0.2 where the strip's middle shrinks.
const STRETCH: f64 = 0.12;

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
