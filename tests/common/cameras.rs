//! A model with two glTF cameras, perspective and orthographic (tests/gltf_cameras.rs,
//! tests/viewer.rs).

use std::path::PathBuf;

/// Two squares of side 2 facing +z (glTF axes): one in z = 0 centred on the z
/// axis, one 3 units behind it (z = -3) spanning x 0.5 to 2.5, all under a root
/// node translated by `offset` along x, y and z (times 1, 0.5, -0.25). Camera 0
/// is perspective (yfov 2 atan(2/3), znear 0.5, zfar 10) and camera 1
/// orthographic (xmag 2, ymag 2, znear 0.5, zfar 10), both at (0, 0, 3) looking
/// down -z, written to `artifact_dir(test)`: at the front square a pixel of either covers the same 1/30 unit of
/// a 160x120 image, behind it the perspective one's covers twice that.
pub fn two_squares(test: &str, offset: f64) -> PathBuf {
    let path = super::mesh_gltf(
        test,
        "two-squares",
        &[
            [-1.0, -1.0, 0.0],
            [1.0, -1.0, 0.0],
            [1.0, 1.0, 0.0],
            [-1.0, 1.0, 0.0],
            [0.5, -1.0, -3.0],
            [2.5, -1.0, -3.0],
            [2.5, 1.0, -3.0],
            [0.5, 1.0, -3.0],
        ],
        &[0, 1, 2, 0, 2, 3, 4, 5, 6, 4, 6, 7],
        4,
        serde_json::json!({}),
    );
    let mut doc: serde_json::Value =
        serde_json::from_slice(&std::fs::read(&path).unwrap()).unwrap();
    doc["nodes"] = serde_json::json!([
        {"mesh": 0},
        {"camera": 0, "translation": [0.0, 0.0, 3.0]},
        {"camera": 1, "translation": [0.0, 0.0, 3.0]},
        {"children": [0, 1, 2], "translation": [offset, 0.5 * offset, -0.25 * offset]}
    ]);
    doc["scenes"] = serde_json::json!([{"nodes": [3]}]);
    doc["cameras"] = serde_json::json!([
        {"type": "perspective", "perspective": {"yfov": 2.0 * (2.0f64 / 3.0).atan(), "znear": 0.5, "zfar": 10.0}},
        {"type": "orthographic", "orthographic": {"xmag": 2.0, "ymag": 2.0, "znear": 0.5, "zfar": 10.0}}
    ]);
    let out = path.with_file_name(format!("two-squares-{offset:e}.gltf"));
    super::write_whole(&out, doc.to_string().as_bytes());
    out
}
