//! The broken-file corpus in `tests/corpus/` (see its README.md) and robustness checks.

use std::path::{Path, PathBuf};

use super::gltf_load::load_bytes;
use super::*;

fn corpus(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/corpus")
        .join(name)
}

const STRICT: LoadOptions = LoadOptions { fallback_uv: false };

/// File and a substring its error must contain (the same table as the README).
const BROKEN: &[(&str, &str)] = &[
    (
        "missing_texcoord.gltf",
        "mesh 0 (\"quad\") primitive 0: no TEXCOORD_0 (use --fallback-uv to project UVs)",
    ),
    (
        "draco_required.gltf",
        "requires extension KHR_draco_mesh_compression, which rptam does not support",
    ),
    (
        "accessor_out_of_bounds.gltf",
        "mesh 0 (\"quad\") primitive 0: accessor 0 (POSITION) out of bounds",
    ),
    (
        "view_past_buffer.gltf",
        "buffer view 2 (bytes 120 to 152) extends past the end of buffer 0 (140 bytes)",
    ),
    (
        "index_past_vertex_count.gltf",
        "index 7 (at position 5) is past the vertex count 4",
    ),
    (
        "nan_position.gltf",
        "primitive 0: POSITION of vertex 2 is not finite",
    ),
    ("points_only.gltf", "no triangles (only points/lines)"),
    ("lines_only.gltf", "no triangles (only points/lines)"),
    ("truncated.gltf", "malformed glTF JSON: EOF while parsing"),
    (
        "malformed.gltf",
        "malformed glTF JSON: expected ident at line 1 column 2",
    ),
    ("truncated.glb", "truncated GLB"),
    ("bad_magic.glb", "not a GLB file: bad magic \"GLTF\""),
    (
        "missing_buffer_file.gltf",
        "buffer 0 (\"missing_buffer_file.bin\"): cannot read",
    ),
    (
        "bad_percent_uri.gltf",
        "not valid UTF-8 after percent-decoding",
    ),
    (
        "buffer_too_short.gltf",
        "buffer 0 (data URI): has 140 bytes, but its byteLength is 400",
    ),
    ("no_meshes.gltf", "no meshes"),
    ("node_cycle.gltf", "is reached twice"),
    (
        "invalid_reference.gltf",
        "invalid glTF: meshes[0].primitives[0].attributes[\"POSITION\"]",
    ),
    ("does_not_exist.gltf", "cannot read: "),
];

fn finite(model: &Model) -> bool {
    let v = &model.mesh.vertices;
    v.iter().all(|v| {
        v.position
            .iter()
            .chain(&v.normal)
            .chain(&v.uv)
            .chain(&v.tangent_u)
            .chain(&v.tangent_v)
            .all(|x| x.is_finite())
    }) && model.mesh.indices.iter().all(|&i| (i as usize) < v.len())
        && model.mesh.indices.len() % 3 == 0
        && model
            .base_color
            .iter()
            .chain(&model.bounds.0)
            .chain(&model.bounds.1)
            .all(|x| x.is_finite())
}

#[test]
fn broken_files_give_their_errors() {
    for (name, expected) in BROKEN {
        let path = corpus(name);
        let error = load(&path, &STRICT).expect_err(name).to_string();
        assert!(
            error.contains(expected),
            "{name}: {error:?} lacks {expected:?}"
        );
        assert!(
            error.starts_with(&path.display().to_string()),
            "{name}: {error:?} does not name the file"
        );
    }
}

#[test]
fn fallback_uv_projects_instead() {
    let model = load(
        &corpus("missing_texcoord.gltf"),
        &LoadOptions { fallback_uv: true },
    )
    .unwrap();
    assert!(finite(&model));
    let uvs: Vec<[f32; 2]> = model.mesh.vertices.iter().map(|v| v.uv).collect();
    assert_eq!(uvs, vec![[0.0, 0.0], [1.0, 0.0], [0.0, 1.0], [1.0, 1.0]]);
}

#[test]
fn good_triangle() {
    let model = load(&corpus("good_triangle.gltf"), &STRICT).unwrap();
    assert!(finite(&model));
    assert_eq!(model.mesh.vertices.len(), 4);
    assert_eq!(model.mesh.indices, vec![0, 1, 2, 2, 1, 3]);
    assert_eq!(model.bounds, ([0.0, 0.0, 0.0], [1.0, 1.0, 0.0]));
    for (got, want) in model.base_color.iter().zip([0.8, 0.6, 0.4]) {
        assert!((got - want).abs() < 1e-6);
    }
    for v in &model.mesh.vertices {
        assert_eq!(v.normal, [0.0, 0.0, 1.0]);
        // P = (u, v, 0).
        assert_eq!(v.tangent_u, [1.0, 0.0, 0.0]);
        assert_eq!(v.tangent_v, [0.0, 1.0, 0.0]);
    }
}

#[test]
fn good_strip() {
    let model = load(&corpus("good_strip.glb"), &STRICT).unwrap();
    assert!(finite(&model));
    assert_eq!(model.mesh.vertices.len(), 6);
    assert_eq!(model.mesh.indices.len(), 4 * 3);
    // translation (1, 2, 3) after scale 2 of x in [0, 2], y in [0, 1], z = 0.
    assert_eq!(model.bounds, ([1.0, 2.0, 3.0], [5.0, 4.0, 3.0]));
    assert_eq!(model.base_color, [1.0; 3]);
    for v in &model.mesh.vertices {
        // Computed normals: the strip is wound counter-clockwise seen from -z.
        assert!((v.normal[2].abs() - 1.0).abs() < 1e-6, "{v:?}");
        // u = x_local / 2 so dP/du = (4, 0, 0) after the scale; v = y_local: (0, 2, 0).
        assert!(
            (glam::Vec3::from(v.tangent_u) - glam::Vec3::new(4.0, 0.0, 0.0)).length() < 1e-5,
            "{v:?}"
        );
        assert!(
            (glam::Vec3::from(v.tangent_v) - glam::Vec3::new(0.0, 2.0, 0.0)).length() < 1e-5,
            "{v:?}"
        );
    }
    let n0 = model.mesh.vertices[0].normal[2];
    assert!(model.mesh.vertices.iter().all(|v| v.normal[2] == n0));
    // Every triangle is wound the same way as the normal.
    for t in model.mesh.indices.chunks_exact(3) {
        let p = |k: usize| glam::Vec3::from(model.mesh.vertices[t[k] as usize].position);
        assert!((p(1) - p(0)).cross(p(2) - p(0)).z * n0 > 0.0);
    }
}

/// Every prefix and many single-byte corruptions of the good files: errors, no panics.
#[test]
fn corrupted_good_files_never_panic() {
    let dir = corpus("");
    for name in ["good_triangle.gltf", "good_strip.glb"] {
        let bytes = std::fs::read(corpus(name)).unwrap();
        let glb = name.ends_with(".glb");
        for len in 0..bytes.len() {
            let _ = load_bytes(name, &bytes[..len], glb, &dir, &STRICT);
        }
        for at in 0..bytes.len() {
            for value in [0u8, b'9', b'-', 0xff, b'"', b'e'] {
                let mut copy = bytes.clone();
                copy[at] = value;
                if let Ok(model) =
                    load_bytes(name, &copy, glb, &dir, &LoadOptions { fallback_uv: true })
                {
                    assert!(finite(&model), "{name} with byte {at} = {value}");
                }
            }
        }
    }
}

#[test]
fn y_up_to_z_up_rotates_everything() {
    let mut model = load(&corpus("good_strip.glb"), &STRICT).unwrap();
    let before = model.clone();
    model.y_up_to_z_up();
    // World y in [2, 4], z = 3 becomes z in [2, 4], y = -3.
    assert_eq!(model.bounds, ([1.0, -3.0, 2.0], [5.0, -3.0, 4.0]));
    for (a, b) in before.mesh.vertices.iter().zip(&model.mesh.vertices) {
        assert_eq!(b.position, [a.position[0], -a.position[2], a.position[1]]);
        assert_eq!(
            b.tangent_v,
            [a.tangent_v[0], -a.tangent_v[2], a.tangent_v[1]]
        );
    }
}
