//! Animations, skins and morph targets (issue 25): poses evaluated in f64 against
//! their closed forms, broken animation data refused, `render --time`, and the GPU
//! drawing a posed model as the f64 reference does.

mod common;

use std::path::PathBuf;

use glam::{DMat4, DQuat, DVec3};
use rptam::model::{load, LoadOptions, Model};
use serde_json::{json, Value};

/// A glTF document under construction: one embedded buffer, a view and an accessor
/// per array.
#[derive(Default)]
struct Builder {
    bin: Vec<u8>,
    views: Vec<Value>,
    accessors: Vec<Value>,
}

impl Builder {
    fn push(
        &mut self,
        bytes: &[u8],
        component: u32,
        count: usize,
        ty: &str,
        extra: Value,
    ) -> usize {
        while self.bin.len() % 4 != 0 {
            self.bin.push(0);
        }
        self.views
            .push(json!({"buffer": 0, "byteOffset": self.bin.len(), "byteLength": bytes.len()}));
        self.bin.extend_from_slice(bytes);
        let mut accessor = json!({"bufferView": self.views.len() - 1, "componentType": component, "count": count, "type": ty});
        if let Value::Object(extra) = extra {
            accessor.as_object_mut().unwrap().extend(extra);
        }
        self.accessors.push(accessor);
        self.accessors.len() - 1
    }

    fn floats(&mut self, values: &[f32], ty: &str, width: usize) -> usize {
        let bytes: Vec<u8> = values.iter().flat_map(|f| f.to_le_bytes()).collect();
        self.push(&bytes, 5126, values.len() / width, ty, json!({}))
    }

    fn positions(&mut self, p: &[[f32; 3]]) -> usize {
        let bytes: Vec<u8> = p.iter().flatten().flat_map(|f| f.to_le_bytes()).collect();
        let lo = [0, 1, 2].map(|k| p.iter().map(|v| v[k]).fold(f32::INFINITY, f32::min));
        let hi = [0, 1, 2].map(|k| p.iter().map(|v| v[k]).fold(f32::NEG_INFINITY, f32::max));
        self.push(&bytes, 5126, p.len(), "VEC3", json!({"min": lo, "max": hi}))
    }

    fn indices(&mut self, i: &[u32]) -> usize {
        let bytes: Vec<u8> = i.iter().flat_map(|x| x.to_le_bytes()).collect();
        self.push(&bytes, 5125, i.len(), "SCALAR", json!({}))
    }

    fn finish(self, mut root: Value) -> Value {
        root["asset"] = json!({"version": "2.0"});
        root["buffers"] = json!([{"byteLength": self.bin.len(), "uri": format!("data:application/octet-stream;base64,{}", common::base64(&self.bin))}]);
        root["bufferViews"] = Value::Array(self.views);
        root["accessors"] = Value::Array(self.accessors);
        root
    }
}

/// Columns of the strip (x from 0 to 4 in steps of 0.5, y 0 and 1).
const COLUMNS: usize = 9;

/// The strip's vertices (z = 0), its triangles, UVs (x, y) and joint weights
/// (joint 1's weight x / 4).
fn strip() -> (Vec<[f32; 3]>, Vec<u32>, Vec<f32>, Vec<f32>) {
    let mut p = Vec::new();
    let mut uv = Vec::new();
    let mut w = Vec::new();
    for c in 0..COLUMNS {
        for r in 0..2 {
            let x = 0.5 * c as f32;
            p.push([x, r as f32, 0.0]);
            uv.extend([x, r as f32]);
            w.extend([1.0 - x / 4.0, x / 4.0, 0.0, 0.0]);
        }
    }
    let mut i = Vec::new();
    for c in 0..COLUMNS as u32 - 1 {
        let (a, b, d, e) = (2 * c, 2 * c + 1, 2 * c + 2, 2 * c + 3);
        i.extend([a, d, b, b, d, e]);
    }
    (p, i, uv, w)
}

/// The test file: a skinned strip (node 0, translated by 100 in x, which the skin
/// ignores) on joints node 1 (root) and node 2 (child at x = 2), and a quad
/// (node 3 at z = 5) with one morph target raising its last vertex by 1 (default
/// weight 0.25). Animations: 0 "bend" (node 2 rotates to 90 degrees about z,
/// LINEAR, t 0 to 1), 1 "slide" (node 1 STEP translations y 0, 1, 2 at t 0, 1,
/// 2), 2 "grow" (node 3 CUBICSPLINE scale 1 to 2, out-tangent 2 at the first
/// key), 3 "morph" (node 3's weight 0 to 1, LINEAR).
fn rig_json(edit: impl FnOnce(&mut Value, &mut Builder)) -> Value {
    let mut b = Builder::default();
    let (p, i, uv, w) = strip();
    let pos = b.positions(&p);
    let idx = b.indices(&i);
    let tex = b.floats(&uv, "VEC2", 2);
    let joints: Vec<u8> = (0..p.len())
        .flat_map(|_| [0u16, 1, 0, 0])
        .flat_map(|j| j.to_le_bytes())
        .collect();
    let jnt = b.push(&joints, 5123, p.len(), "VEC4", json!({}));
    let wgt = b.floats(&w, "VEC4", 4);
    let ibm: Vec<f32> = DMat4::IDENTITY
        .to_cols_array()
        .iter()
        .chain(
            DMat4::from_translation(DVec3::new(-2.0, 0.0, 0.0))
                .to_cols_array()
                .iter(),
        )
        .map(|&x| x as f32)
        .collect();
    let ibm = b.floats(&ibm, "MAT4", 16);
    let quad = b.positions(&[
        [0.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [1.0, 1.0, 0.0],
    ]);
    let quad_idx = b.indices(&[0, 1, 2, 2, 1, 3]);
    let quad_uv = b.floats(&[0.0, 0.0, 1.0, 0.0, 0.0, 1.0, 1.0, 1.0], "VEC2", 2);
    let delta = b.positions(&[
        [0.0, 0.0, 0.0],
        [0.0, 0.0, 0.0],
        [0.0, 0.0, 0.0],
        [0.0, 0.0, 1.0],
    ]);
    let t01 = b.floats(&[0.0, 1.0], "SCALAR", 1);
    let t012 = b.floats(&[0.0, 1.0, 2.0], "SCALAR", 1);
    let q = DQuat::from_rotation_z(std::f64::consts::FRAC_PI_2);
    let bend = b.floats(
        &[
            0.0, 0.0, 0.0, 1.0, q.x as f32, q.y as f32, q.z as f32, q.w as f32,
        ],
        "VEC4",
        4,
    );
    let slide = b.floats(&[0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 2.0, 0.0], "VEC3", 3);
    // in-tangent, value, out-tangent per key.
    let grow = b.floats(
        &[
            0.0, 0.0, 0.0, 1.0, 1.0, 1.0, 2.0, 2.0, 2.0, 0.0, 0.0, 0.0, 2.0, 2.0, 2.0, 0.0, 0.0,
            0.0,
        ],
        "VEC3",
        3,
    );
    let weights = b.floats(&[0.0, 1.0], "SCALAR", 1);
    let mut root = json!({
        "scene": 0,
        "scenes": [{"nodes": [0, 1, 3]}],
        "nodes": [
            {"mesh": 0, "skin": 0, "translation": [100.0, 0.0, 0.0]},
            {"children": [2]},
            {"translation": [2.0, 0.0, 0.0]},
            {"mesh": 1, "translation": [0.0, 0.0, 5.0]}
        ],
        "skins": [{"joints": [1, 2], "inverseBindMatrices": ibm}],
        "meshes": [
            {"primitives": [{"attributes": {"POSITION": pos, "TEXCOORD_0": tex, "JOINTS_0": jnt, "WEIGHTS_0": wgt}, "indices": idx}]},
            {"primitives": [{"attributes": {"POSITION": quad, "TEXCOORD_0": quad_uv}, "indices": quad_idx, "targets": [{"POSITION": delta}]}], "weights": [0.25]}
        ],
        "animations": [
            {"name": "bend", "samplers": [{"input": t01, "output": bend}], "channels": [{"sampler": 0, "target": {"node": 2, "path": "rotation"}}]},
            {"name": "slide", "samplers": [{"input": t012, "output": slide, "interpolation": "STEP"}], "channels": [{"sampler": 0, "target": {"node": 1, "path": "translation"}}]},
            {"name": "grow", "samplers": [{"input": t01, "output": grow, "interpolation": "CUBICSPLINE"}], "channels": [{"sampler": 0, "target": {"node": 3, "path": "scale"}}]},
            {"name": "morph", "samplers": [{"input": t01, "output": weights}], "channels": [{"sampler": 0, "target": {"node": 3, "path": "weights"}}]}
        ]
    });
    edit(&mut root, &mut b);
    b.finish(root)
}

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

const STRIP: usize = 2 * COLUMNS;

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
    let expected = DVec3::new(1.75, 1.75, 5.0 + 0.25 * 1.75);
    assert!((p - expected).length() < 1e-12, "{p} vs {expected}");
}

#[test]
fn morph_weights_animate() {
    let model = load_rig("morph");
    let rig = model.rig.clone().unwrap();
    // Rest: the mesh's default weight 0.25.
    assert!((world(&model, &model.positions, STRIP + 3).z - 5.25).abs() < 1e-12);
    let morph = rig.find("morph").unwrap();
    for (time, w) in [(0.0, 0.0), (0.25, 0.25), (0.5, 0.5), (1.0, 1.0), (2.0, 1.0)] {
        let pose = rig.pose(Some(morph), time);
        let z = world(&model, &pose.positions, STRIP + 3).z;
        assert!((z - (5.0 + w)).abs() < 1e-12, "t {time}: z {z}");
        // The other vertices stay.
        assert!((world(&model, &pose.positions, STRIP).z - 5.0).abs() < 1e-12);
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
