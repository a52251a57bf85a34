//! The broken-file corpus in `tests/corpus/` (see its README.md) and robustness checks.

use std::path::{Path, PathBuf};

use super::gltf_load::load_bytes;
use super::*;

fn corpus(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/corpus")
        .join(name)
}

const STRICT: LoadOptions = LoadOptions {
    charts: Charts::Auto,
    allow_outside_folder: false,
};

/// File and a substring its error must contain (the same table as the README).
const BROKEN: &[(&str, &str)] = &[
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
    (
        "buffer_outside_folder.gltf",
        "buffer 0 (\"../scenes.rs\"): resolves to ",
    ),
    (
        "buffer_absolute_path.gltf",
        "buffer 0 (\"/etc/passwd\"): is an absolute path; URIs must name files inside the model's folder",
    ),
    (
        "buffer_dev_zero.gltf",
        "buffer 0 (\"/dev/zero\"): is an absolute path",
    ),
    (
        "buffer_symlink_outside.gltf",
        "buffer 0 (\"link_outside.bin\"): resolves to ",
    ),
    (
        "buffer_byte_length_too_large.gltf",
        "buffer 0 (data URI): byteLength 1099511627776 is larger than rptam's limit of 2147483648 bytes",
    ),
    (
        "data_uri_not_base64.gltf",
        "buffer 0 (data URI): bad data URI: only base64 data URIs are supported",
    ),
    (
        "data_uri_bad_digit.gltf",
        "buffer 0 (data URI): bad data URI: \"*\" at character 4 is not a base64 digit",
    ),
    ("long_string_in_error.gltf", "mmmm…\""),
    (
        "indices_not_triangles.gltf",
        "primitive 0: 5 indices do not make whole triangles (TRIANGLES needs a multiple of 3)",
    ),
    (
        "zero_matrix.gltf",
        "every triangle has zero area after the node transforms",
    ),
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
        && v.iter()
            .all(|v| v.color.iter().chain(&v.material_uv).all(|x| x.is_finite()))
        && model
            .bounds
            .0
            .iter()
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
        assert!(
            error.len() < 1000,
            "{name}: a {} byte message repeats too much input",
            error.len()
        );
        if error.contains("resolves to ") {
            assert!(error.contains("outside the model's folder"), "{error}");
        }
    }
}

/// The long string is quoted with its first 200 characters.
#[test]
fn long_strings_are_cut_in_errors() {
    let error = load(&corpus("long_string_in_error.gltf"), &STRICT)
        .unwrap_err()
        .to_string();
    let kept = format!("\"{}…\"", "m".repeat(200));
    assert!(error.contains(&kept), "{error}");
}

/// `extras` may hold any JSON (a string, an array, a number).
#[test]
fn extras_of_any_json_type_load() {
    let model = load(&corpus("good_extras.gltf"), &STRICT).unwrap();
    assert_eq!(model, load(&corpus("good_triangle.gltf"), &STRICT).unwrap());
}

/// A buffer file longer than its byteLength: only byteLength bytes are read.
#[test]
fn a_long_buffer_file_reads_its_byte_length() {
    let model = load(&corpus("good_long_buffer.gltf"), &STRICT).unwrap();
    assert_eq!(model, load(&corpus("good_triangle.gltf"), &STRICT).unwrap());

    // A sparse 3 GiB file behind a 140-byte buffer: read in no time.
    let dir = std::env::temp_dir().join(format!("rptam-long-buffer-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let data = std::fs::read(corpus("good_long_buffer.bin")).unwrap();
    let big = dir.join("good_long_buffer.bin");
    std::fs::write(&big, &data[..140]).unwrap();
    std::fs::OpenOptions::new()
        .write(true)
        .open(&big)
        .unwrap()
        .set_len(3 << 30)
        .unwrap();
    let gltf = dir.join("model.gltf");
    std::fs::copy(corpus("good_long_buffer.gltf"), &gltf).unwrap();
    let start = std::time::Instant::now();
    let model = load(&gltf, &STRICT);
    let _ = std::fs::remove_dir_all(&dir);
    assert_eq!(
        model.unwrap(),
        load(&corpus("good_triangle.gltf"), &STRICT).unwrap()
    );
    assert!(start.elapsed().as_secs_f64() < 2.0, "{:?}", start.elapsed());
}

/// With `allow_outside_folder`, URIs outside the folder are read, but a device still
/// is not, and nothing reads more than the byteLength.
#[test]
fn allow_outside_folder_still_refuses_devices() {
    let allow = LoadOptions {
        charts: Charts::Auto,
        allow_outside_folder: true,
    };
    let error = load(&corpus("buffer_dev_zero.gltf"), &allow)
        .unwrap_err()
        .to_string();
    assert!(
        error.contains("buffer 0 (\"/dev/zero\"): cannot read \"/dev/zero\": not a regular file (a character device)"),
        "{error}"
    );
    // ../scenes.rs is read (140 bytes of Rust source as vertex data); whatever the
    // loader makes of them, it is not a URI error.
    for name in ["buffer_outside_folder.gltf", "buffer_symlink_outside.gltf"] {
        if let Err(e) = load(&corpus(name), &allow) {
            assert!(!e.to_string().contains("buffer 0"), "{name}: {e}");
        }
    }
    // The model file itself must be a regular file too.
    let error = load(Path::new("/dev/zero"), &STRICT)
        .unwrap_err()
        .to_string();
    assert!(
        error.contains("/dev/zero: cannot read: not a regular file (a character device)"),
        "{error}"
    );
}

#[test]
fn base64_decoding() {
    use super::gltf_load::decode_base64;
    assert_eq!(decode_base64(b"", 10).unwrap(), b"");
    assert_eq!(decode_base64(b"TWFu", 10).unwrap(), b"Man");
    assert_eq!(decode_base64(b"TWE=", 10).unwrap(), b"Ma");
    assert_eq!(decode_base64(b"TWE", 10).unwrap(), b"Ma");
    assert_eq!(decode_base64(b"TQ==", 10).unwrap(), b"M");
    assert_eq!(decode_base64(b"TWFuTWFu", 4).unwrap(), b"ManM");
    assert_eq!(decode_base64(b"+/+/", 10).unwrap(), [0xfb, 0xff, 0xbf]);
    assert!(decode_base64(b"TWFuT", 10)
        .unwrap_err()
        .contains("not a valid length"));
    assert!(decode_base64(b"TW=u", 10)
        .unwrap_err()
        .contains("not a base64 digit"));
}

/// Without TEXCOORD_0 the quad (z = 0, facing +z) gets the +z box chart: u = x,
/// v = y in model units, and the unit tangent frame; `Charts::Always` replaces the
/// file's UVs the same way.
#[test]
fn missing_texcoord_gets_box_charts() {
    let model = load(&corpus("missing_texcoord.gltf"), &STRICT).unwrap();
    assert!(finite(&model));
    assert_eq!(
        (model.charted_primitives, model.triangle_primitives),
        (1, 1)
    );
    for v in &model.mesh.vertices {
        assert_eq!(v.uv, [v.position[0], v.position[1]]);
        assert_eq!(v.tangent_u, [1.0, 0.0, 0.0]);
        assert_eq!(v.tangent_v, [0.0, 1.0, 0.0]);
    }
    let with_uvs = load(&corpus("good_triangle.gltf"), &STRICT).unwrap();
    assert_eq!(with_uvs.charted_primitives, 0);
    let always = LoadOptions {
        charts: Charts::Always,
        ..STRICT
    };
    let forced = load(&corpus("good_triangle.gltf"), &always).unwrap();
    assert_eq!(forced.charted_primitives, 1);
    assert_eq!(forced.mesh, model.mesh);
}

#[test]
fn good_triangle() {
    let model = load(&corpus("good_triangle.gltf"), &STRICT).unwrap();
    assert!(finite(&model));
    assert_eq!(model.mesh.vertices.len(), 4);
    assert_eq!(model.mesh.indices, vec![0, 1, 2, 2, 1, 3]);
    assert_eq!(model.bounds, ([0.0, 0.0, 0.0], [1.0, 1.0, 0.0]));
    for v in &model.mesh.vertices {
        // The material's base colour factor, no texture.
        assert_eq!(v.color, [0.8, 0.6, 0.4, 1.0]);
        assert_eq!(v.material_uv, [0.0, 0.0, -1.0]);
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
    // translation (1, 2, 3) after scale 2 of x in [0, 2], y in [0, 1], z = 0: the
    // translation is the model frame's origin, the bounds relative to it.
    assert_eq!(model.origin, [1.0, 2.0, 3.0]);
    assert_eq!(model.bounds, ([0.0, 0.0, 0.0], [4.0, 2.0, 0.0]));
    for (v, p) in model.mesh.vertices.iter().zip(&model.positions) {
        assert_eq!(v.position, p.as_vec3().to_array());
    }
    assert!(model.mesh.vertices.iter().all(|v| v.color == [1.0; 4]));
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
                if let Ok(model) = load_bytes(name, &copy, glb, &dir, &STRICT) {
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
    // Model-frame y in [0, 2], z = 0 becomes z in [0, 2], y = 0; the origin
    // (1, 2, 3) becomes (1, -3, 2).
    assert_eq!(model.bounds, ([0.0, 0.0, 0.0], [4.0, 0.0, 2.0]));
    assert_eq!(model.origin, [1.0, -3.0, 2.0]);
    for (a, b) in before.positions.iter().zip(&model.positions) {
        assert_eq!(*b, glam::DVec3::new(a.x, -a.z, a.y));
    }
    for (a, b) in before.mesh.vertices.iter().zip(&model.mesh.vertices) {
        assert_eq!(b.position, [a.position[0], -a.position[2], a.position[1]]);
        assert_eq!(
            b.tangent_v,
            [a.tangent_v[0], -a.tangent_v[2], a.tangent_v[1]]
        );
    }
}
