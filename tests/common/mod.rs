//! Shared test helpers: every GPU test runs under the Khronos validation layer with
//! synchronization validation, and fails on any message.

#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

pub mod cameras;
pub mod rig;

use rptam::gpu::{Context, ContextDesc};
use rptam::reference::{self, Comparison, ReferenceImage};

/// A context with validation and synchronization validation on. Fails the test if
/// the layer is missing: a GPU test without validation is not a valid run.
pub fn validated_context() -> Context {
    match Context::new(&ContextDesc::validated()) {
        Ok(ctx) => ctx,
        Err(e) => panic!("cannot create a validated Vulkan context: {e}"),
    }
}

/// Asserts that the validation layer reported nothing (and clears the log).
pub fn assert_validation_clean(ctx: &Context) {
    let messages = ctx.messages().take();
    assert!(
        messages.is_empty(),
        "{} validation message(s):\n{}",
        messages.len(),
        messages.join("\n")
    );
}

/// The `rptam` tool with the validation layer on (`RPTAM_VALIDATION=1`: any message
/// fails the command).
pub fn rptam() -> Command {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_rptam"));
    cmd.env("RPTAM_VALIDATION", "1");
    cmd
}

/// Runs `cmd` and asserts that it succeeded; on failure the message names the
/// command, its exit status and its stderr. Returns its output.
#[track_caller]
pub fn succeeded(cmd: &mut Command) -> Output {
    let out = cmd
        .output()
        .unwrap_or_else(|e| panic!("cannot run {cmd:?}: {e}"));
    assert!(
        out.status.success(),
        "{cmd:?} failed ({}):\n{}",
        out.status,
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

/// A folder under target/ for images that tests write on failure.
pub fn artifact_dir(test: &str) -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join(test);
    std::fs::create_dir_all(&dir).expect("create the test artifact folder");
    dir
}

/// The tolerance against the f64 reference: at least 99.9% of the compared pixels
/// within 2/255 and a mean absolute error of at most 0.5/255.
pub fn within_tolerance(cmp: &Comparison) -> bool {
    cmp.within_2 >= 0.999 && cmp.mean_abs <= 0.5
}

/// Compares `gpu` with `reference`; outside [`within_tolerance`], writes the GPU
/// image, the reference and their difference to `artifact_dir(test)`, named after
/// `label`.
pub fn compare_with_reference(
    test: &str,
    label: &str,
    gpu: &image::RgbaImage,
    reference: &ReferenceImage,
) -> Comparison {
    let cmp = reference::compare(gpu, reference);
    if !within_tolerance(&cmp) {
        let dir = artifact_dir(test);
        let name = label.replace(|c: char| !c.is_alphanumeric(), "_");
        gpu.save(dir.join(format!("{name}-gpu.png"))).unwrap();
        reference::to_image(reference)
            .save(dir.join(format!("{name}-reference.png")))
            .unwrap();
        reference::diff_image(gpu, reference)
            .save(dir.join(format!("{name}-diff.png")))
            .unwrap();
    }
    cmp
}

/// Writes `tests/data/<model>.gltf` with its scene's nodes put under one extra root
/// node `root` (a glTF node's JSON without `children`, e.g. a translation or a
/// scale) to `artifact_dir(test)/<name>.gltf`, and returns the path.
pub fn wrapped_gltf(test: &str, model: &str, root: serde_json::Value, name: &str) -> PathBuf {
    let source = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(format!("tests/data/{model}.gltf"));
    let mut json: serde_json::Value =
        serde_json::from_slice(&std::fs::read(source).unwrap()).unwrap();
    let scene = json.get("scene").and_then(|s| s.as_u64()).unwrap_or(0) as usize;
    let children = json["scenes"][scene]["nodes"].clone();
    let nodes = json["nodes"].as_array_mut().unwrap();
    let mut root = root;
    root["children"] = children;
    nodes.push(root);
    let index = nodes.len() - 1;
    json["scenes"] = serde_json::json!([{ "nodes": [index] }]);
    json["scene"] = serde_json::json!(0);
    let path = artifact_dir(test).join(format!("{name}.gltf"));
    write_whole(&path, &serde_json::to_vec(&json).unwrap());
    path
}

/// Writes a glTF file of one primitive (`mode` 4: triangles, 5: a strip) with the
/// f32 `positions` and u32 `indices` in an embedded buffer, no normals or UVs
/// (the loader computes both), under one node `node` (its JSON, `mesh` added) to
/// `artifact_dir(test)/<name>.gltf`, and returns the path.
pub fn mesh_gltf(
    test: &str,
    name: &str,
    positions: &[[f32; 3]],
    indices: &[u32],
    mode: u32,
    node: serde_json::Value,
) -> PathBuf {
    let mut bin: Vec<u8> = Vec::new();
    for f in positions.iter().flatten() {
        bin.extend(f.to_le_bytes());
    }
    for i in indices {
        bin.extend(i.to_le_bytes());
    }
    let (lo, hi) = positions.iter().fold(
        ([f32::INFINITY; 3], [f32::NEG_INFINITY; 3]),
        |(lo, hi), p| {
            (
                [0, 1, 2].map(|k| lo[k].min(p[k])),
                [0, 1, 2].map(|k| hi[k].max(p[k])),
            )
        },
    );
    let vb = positions.len() * 12;
    let mut node = node;
    node["mesh"] = serde_json::json!(0);
    let json = serde_json::json!({
        "asset": {"version": "2.0"},
        "scene": 0,
        "scenes": [{"nodes": [0]}],
        "nodes": [node],
        "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1, "mode": mode}]}],
        "buffers": [{"byteLength": bin.len(), "uri": format!("data:application/octet-stream;base64,{}", base64(&bin))}],
        "bufferViews": [
            {"buffer": 0, "byteOffset": 0, "byteLength": vb},
            {"buffer": 0, "byteOffset": vb, "byteLength": indices.len() * 4}
        ],
        "accessors": [
            {"bufferView": 0, "componentType": 5126, "count": positions.len(), "type": "VEC3", "min": lo, "max": hi},
            {"bufferView": 1, "componentType": 5125, "count": indices.len(), "type": "SCALAR"}
        ]
    });
    let path = artifact_dir(test).join(format!("{name}.gltf"));
    write_whole(&path, &serde_json::to_vec(&json).unwrap());
    path
}

/// Writes `bytes` to `path` so that a reader sees the old file or the whole new
/// one, never a part: tests of one binary run in parallel and several may write
/// the same file (the origin model), so each writes its own temporary (named by
/// process and thread) and renames it into place.
pub fn write_whole(path: &Path, bytes: &[u8]) {
    let thread = format!("{:?}", std::thread::current().id());
    let digits: String = thread.chars().filter(char::is_ascii_digit).collect();
    let partial = path.with_extension(format!("{}-{digits}.partial", std::process::id()));
    std::fs::write(&partial, bytes).unwrap();
    std::fs::rename(&partial, path).unwrap();
}

/// Standard base64 with padding.
pub fn base64(data: &[u8]) -> String {
    const T: &[u8] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut out = String::new();
    for chunk in data.chunks(3) {
        let b = [0, 1, 2].map(|k| *chunk.get(k).unwrap_or(&0));
        let n = (u32::from(b[0]) << 16) | (u32::from(b[1]) << 8) | u32::from(b[2]);
        for k in 0..4 {
            if k <= chunk.len() {
                out.push(T[(n >> (18 - 6 * k) & 63) as usize] as char);
            } else {
                out.push('=');
            }
        }
    }
    out
}

/// Writes the Duck (tests/data/Duck.gltf) under an extra root node translated by
/// `(o, o/2, -o/4)` (the file's axes, y up) to `artifact_dir(test)`, with a second
/// instance of its node tree `spacing` further along x (Duck node units, before its
/// 0.01 scale) where given, and returns the file's path.
pub fn duck_offset_gltf(test: &str, offset: f64, spacing: Option<f64>) -> PathBuf {
    let source = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/data/Duck.gltf");
    let mut json: serde_json::Value =
        serde_json::from_slice(&std::fs::read(source).unwrap()).unwrap();
    let nodes = json["nodes"].as_array_mut().unwrap();
    let duck_root = nodes[0].clone();
    let mut children = vec![serde_json::json!(0)];
    if let Some(dx) = spacing {
        // A second copy of the Duck's node tree (nodes may not share parents).
        nodes.push(serde_json::json!({"mesh": 0, "translation": [dx, 0.0, 0.0]}));
        let mut copy = duck_root;
        copy["children"] = serde_json::json!([nodes.len() - 1]);
        nodes.push(copy);
        children.push(serde_json::json!(nodes.len() - 1));
    }
    nodes.push(serde_json::json!({
        "children": children,
        "translation": [offset, offset * 0.5, -offset * 0.25],
    }));
    let root = nodes.len() - 1;
    json["scenes"] = serde_json::json!([{ "nodes": [root] }]);
    let path = artifact_dir(test).join(format!("duck-{offset:e}-{spacing:?}.gltf"));
    write_whole(&path, &serde_json::to_vec(&json).unwrap());
    path
}

/// Starts an animation, waits until some frames are on disk, sends `signal`.
pub fn interrupt_animation(dir: &Path, signal: &str) -> Output {
    let child = rptam()
        .args([
            "render", "--width", "48", "--height", "32", "--frames", "2000",
        ])
        .args(["--zoom", "0:4", "--out"])
        .arg(dir.join("anim.gif"))
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let started = Instant::now();
    let frames_on_disk = || {
        std::fs::read_dir(dir)
            .unwrap()
            .filter_map(|e| e.ok())
            .filter(|e| e.path().is_dir())
            .map(|e| std::fs::read_dir(e.path()).map_or(0, |d| d.count()))
            .sum::<usize>()
    };
    while frames_on_disk() < 5 {
        assert!(
            started.elapsed() < Duration::from_secs(120),
            "no frames appeared"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    let sent = Command::new("kill")
        .args([signal, &child.id().to_string()])
        .status()
        .unwrap();
    assert!(sent.success());
    child.wait_with_output().unwrap()
}

/// The draw of `mesh` where it is (identity model) with seed-space UV origin
/// `uv_origin` and no base colour texture (the hatcher's white).
pub fn draw(mesh: rptam::mesh::MeshIo, uv_origin: [f64; 2]) -> rptam::hatch::Draw {
    rptam::hatch::Draw {
        mesh,
        model: glam::DMat4::IDENTITY,
        uv_origin,
        material: None,
    }
}

/// A mesh and its base colour textures (if it has any) on the GPU for a test's
/// draws; both are destroyed when it is dropped.
pub struct Uploaded<'a> {
    /// The mesh.
    pub mesh: rptam::gpu::Scoped<'a, rptam::mesh::GpuMesh>,
    material: rptam::gpu::Scoped<'a, Option<rptam::material::GpuBaseColor>>,
    uv_origin: [f64; 2],
}

impl<'a> Uploaded<'a> {
    /// Uploads `mesh` and `textures` (names `label`), drawn at UV origin zero.
    pub fn new(
        ctx: &'a Context,
        mesh: &rptam::mesh::Mesh,
        textures: Option<&rptam::material::BaseColorTextures>,
        label: &str,
    ) -> Self {
        use rptam::material::GpuBaseColor;
        use rptam::mesh::GpuMesh;
        // SAFETY (both): every submission that uses them is waited for (the
        // renderers wait) before the test drops them.
        let mesh = unsafe { rptam::gpu::Scoped::new(ctx, GpuMesh::new(ctx, mesh, label).unwrap()) };
        let material = textures.map(|t| GpuBaseColor::new(ctx, t, label).unwrap());
        // SAFETY: as above.
        let material = unsafe { rptam::gpu::Scoped::new(ctx, material) };
        Self {
            mesh,
            material,
            uv_origin: [0.0, 0.0],
        }
    }

    /// Uploads the plane of `view` (named "plane"), drawn at the view's UV origin.
    pub fn plane(ctx: &'a Context, view: &rptam::plane::PlaneView) -> Self {
        Self {
            uv_origin: view.uv_origin(),
            ..Self::new(ctx, &view.mesh(), None, "plane")
        }
    }

    /// Its draw where it is (identity model).
    pub fn draw(&self) -> rptam::hatch::Draw {
        self.draw_with_model(glam::DMat4::IDENTITY)
    }

    /// Its draw placed by `model` (object to world).
    pub fn draw_with_model(&self, model: glam::DMat4) -> rptam::hatch::Draw {
        rptam::hatch::Draw {
            mesh: self.mesh.io(),
            model,
            uv_origin: self.uv_origin,
            material: self
                .material
                .as_ref()
                .map(rptam::material::GpuBaseColor::io),
        }
    }
}
