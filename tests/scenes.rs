//! Real scenes: the teapot and a generated glTF model render as hatchings, and every
//! broken file of the corpus gets its specific error from the CLI.

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

use common::{base64, rptam};
use rptam::hatch::{HatchSettings, Renderer};
use rptam::scene::{Scene, SceneSource};
use rptam::style::Style;
use rptam::view_mesh::WorldMesh;

const W: u32 = 320;
const H: u32 = 240;

/// Mean ink (1 - intensity) over the pixels of `img` inside `rect` (x0, y0, x1, y1).
fn ink(img: &image::RgbaImage, rect: (u32, u32, u32, u32)) -> f64 {
    let (x0, y0, x1, y1) = rect;
    let mut sum = 0.0;
    for y in y0..y1 {
        for x in x0..x1 {
            sum += 1.0 - f64::from(img.get_pixel(x, y).0[0]) / 255.0;
        }
    }
    sum / f64::from((x1 - x0) * (y1 - y0))
}

/// Ink/paper transitions along the rows of `rect`: strokes make many, a flat grey
/// fill or an empty image none.
fn transitions(img: &image::RgbaImage, rect: (u32, u32, u32, u32)) -> usize {
    let (x0, y0, x1, y1) = rect;
    (y0..y1)
        .map(|y| {
            (x0 + 1..x1)
                .filter(|&x| {
                    (img.get_pixel(x, y).0[0] < 128) != (img.get_pixel(x - 1, y).0[0] < 128)
                })
                .count()
        })
        .sum()
}

/// Renders `scene` with the light from `light`; returns the image.
fn render(
    ctx: &rptam::gpu::Context,
    renderer: &mut Renderer,
    scene: &Scene,
    light: [f64; 3],
) -> image::RgbaImage {
    let world = WorldMesh::of_scene(scene).unwrap();
    let style = Style::cross_hatch(64, 4, 1).unwrap();
    let settings = HatchSettings {
        light_dir: light,
        ambient: 0.2,
        base_color: scene.base_color,
        ..HatchSettings::default()
    };
    let camera = scene.camera(W, H, 0.0, 0.0, 0.0);
    renderer
        .render_world(ctx, &world, None, &style, &camera, &settings)
        .unwrap()
        .0
        .image
}

/// The object's screen bounding box: rows/columns with any non-white pixel.
fn bbox(img: &image::RgbaImage) -> (u32, u32, u32, u32) {
    let dark = |x, y| img.get_pixel(x, y).0[0] < 250;
    let xs: Vec<u32> = (0..img.width())
        .filter(|&x| (0..img.height()).any(|y| dark(x, y)))
        .collect();
    let ys: Vec<u32> = (0..img.height())
        .filter(|&y| (0..img.width()).any(|x| dark(x, y)))
        .collect();
    (xs[0], ys[0], xs[xs.len() - 1] + 1, ys[ys.len() - 1] + 1)
}

/// Each half of the object carries less ink when the light comes from its side
/// than when it comes from the other (comparing the same pixels, so the shape of
/// the object does not matter); the background is paper; the object is hatched.
fn check_hatching(label: &str, lit_left: &image::RgbaImage, lit_right: &image::RgbaImage) {
    let (x0, y0, x1, y1) = bbox(lit_left);
    assert!(
        x1 - x0 > W / 5 && y1 - y0 > H / 5,
        "{label}: the object fills part of the image ({x0},{y0})-({x1},{y1})"
    );
    let mid = (x0 + x1) / 2;
    let (left, right) = ((x0, y0, mid, y1), (mid, y0, x1, y1));
    let (a, b) = (ink(lit_left, left), ink(lit_left, right));
    let (c, d) = (ink(lit_right, left), ink(lit_right, right));
    assert!(
        a < 0.9 * c && d < 0.9 * b,
        "{label}: the lit side is lighter (lit left: {a:.3} | {b:.3}, lit right: {c:.3} | {d:.3})"
    );
    let total = ink(lit_left, (x0, y0, x1, y1));
    assert!(
        (0.05..0.7).contains(&total),
        "{label}: ink coverage {total:.3} of the object's box is that of a hatching"
    );
    let t = transitions(lit_left, (x0, y0, x1, y1));
    let area = ((x1 - x0) * (y1 - y0)) as usize;
    assert!(
        t > area / 40,
        "{label}: {t} ink/paper transitions in {area} pixels: strokes, not a flat fill"
    );
    assert_eq!(
        ink(lit_left, (0, 0, 8, 8)),
        0.0,
        "{label}: the background is paper white"
    );
}

#[test]
fn teapot_renders_as_a_hatching() {
    let ctx = common::validated_context();
    let mut renderer = Renderer::new(&ctx, W, H).unwrap();
    let scene = Scene::load(&SceneSource::Teapot { level: 8 }).unwrap();
    // The framing view looks along -(1, -1.4, 0.9): "left" and "right" on screen.
    let left = render(&ctx, &mut renderer, &scene, [-1.0, -0.7, 0.6]);
    let right = render(&ctx, &mut renderer, &scene, [1.0, 0.7, 0.6]);
    check_hatching("teapot", &left, &right);
    common::assert_validation_clean(&ctx);
    renderer.destroy(&ctx);
}

/// A UV sphere written as a glTF file with an embedded base64 buffer.
fn write_sphere_gltf(path: &Path) {
    let (rings, segments) = (24u32, 48u32);
    let (mut pos, mut nrm, mut uv, mut idx) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    for r in 0..=rings {
        for s in 0..=segments {
            let (v, u) = (
                f64::from(r) / f64::from(rings),
                f64::from(s) / f64::from(segments),
            );
            let (theta, phi) = (v * std::f64::consts::PI, u * std::f64::consts::TAU);
            let n = [
                theta.sin() * phi.cos(),
                theta.cos(),
                theta.sin() * phi.sin(),
            ];
            pos.extend(n.map(|c| c as f32));
            nrm.extend(n.map(|c| c as f32));
            uv.extend([(u * 4.0) as f32, (v * 2.0) as f32]);
        }
    }
    for r in 0..rings {
        for s in 0..segments {
            let a = r * (segments + 1) + s;
            let (b, c, d) = (a + 1, a + segments + 2, a + segments + 1);
            idx.extend([a, b, c, a, c, d]);
        }
    }
    let mut bin: Vec<u8> = Vec::new();
    for f in pos.iter().chain(&nrm).chain(&uv) {
        bin.extend(f.to_le_bytes());
    }
    for i in &idx {
        bin.extend(i.to_le_bytes());
    }
    let n = pos.len() / 3;
    let (pb, nb, ub, ib) = (pos.len() * 4, nrm.len() * 4, uv.len() * 4, idx.len() * 4);
    let b64 = base64(&bin);
    let json = format!(
        r#"{{"asset":{{"version":"2.0"}},"scene":0,"scenes":[{{"nodes":[0]}}],"nodes":[{{"mesh":0}}],
"materials":[{{"pbrMetallicRoughness":{{"baseColorFactor":[0.9,0.9,0.9,1]}}}}],
"meshes":[{{"name":"sphere","primitives":[{{"attributes":{{"POSITION":0,"NORMAL":1,"TEXCOORD_0":2}},"indices":3,"material":0}}]}}],
"buffers":[{{"byteLength":{len},"uri":"data:application/octet-stream;base64,{b64}"}}],
"bufferViews":[{{"buffer":0,"byteOffset":0,"byteLength":{pb}}},{{"buffer":0,"byteOffset":{pb},"byteLength":{nb}}},{{"buffer":0,"byteOffset":{o2},"byteLength":{ub}}},{{"buffer":0,"byteOffset":{o3},"byteLength":{ib}}}],
"accessors":[{{"bufferView":0,"componentType":5126,"count":{n},"type":"VEC3","min":[-1,-1,-1],"max":[1,1,1]}},{{"bufferView":1,"componentType":5126,"count":{n},"type":"VEC3"}},{{"bufferView":2,"componentType":5126,"count":{n},"type":"VEC2"}},{{"bufferView":3,"componentType":5125,"count":{ni},"type":"SCALAR"}}]}}"#,
        len = bin.len(),
        o2 = pb + nb,
        o3 = pb + nb + ub,
        ni = idx.len(),
    );
    std::fs::write(path, json).unwrap();
}

#[test]
fn generated_gltf_model_renders_as_a_hatching() {
    let path = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("sphere.gltf");
    write_sphere_gltf(&path);
    let ctx = common::validated_context();
    let mut renderer = Renderer::new(&ctx, W, H).unwrap();
    let scene = Scene::load(&SceneSource::Gltf {
        path,
        options: Default::default(),
    })
    .unwrap();
    assert_eq!(scene.mesh.indices.len(), 24 * 48 * 6);
    let left = render(&ctx, &mut renderer, &scene, [-1.0, -0.7, 0.6]);
    let right = render(&ctx, &mut renderer, &scene, [1.0, 0.7, 0.6]);
    check_hatching("sphere", &left, &right);
    common::assert_validation_clean(&ctx);
    renderer.destroy(&ctx);
}

/// `rptam render --model MODEL --out OUT` at a small size.
fn render_model(model: &Path, out: &Path) -> Command {
    let mut cmd = rptam();
    cmd.args(["render", "--width", "64", "--height", "48", "--model"])
        .arg(model)
        .arg("--out")
        .arg(out);
    cmd
}

/// Every broken file of tests/corpus gets its own error from `rptam render`: a
/// non-zero exit, the expected message, no panic, and no output file.
#[test]
fn broken_model_files_get_specific_errors_from_the_cli() {
    let corpus = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/corpus");
    let table = std::fs::read_to_string(corpus.join("README.md")).unwrap();
    let out = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("corpus-out.png");
    let mut checked = 0;
    // Rows of the tables headed "| file | expected error substring |" only (the
    // tables of spec-valid and good files list what they hold instead).
    let mut in_error_table = false;
    let rows = table.lines().filter(|l| {
        if l.starts_with("| file |") {
            in_error_table = l.contains("expected error");
        }
        in_error_table
    });
    for line in rows.filter(|l| l.starts_with("| `") && l.contains(".gl")) {
        let cells: Vec<&str> = line.split('|').map(str::trim).collect();
        let file = cells[1].split('`').nth(1).unwrap();
        let Some(expected) = cells[2].split('`').nth(1) else {
            continue;
        };
        if file.starts_with("good_") {
            continue;
        }
        let _ = std::fs::remove_file(&out);
        let run = render_model(&corpus.join(file), &out).output().unwrap();
        let stderr = String::from_utf8_lossy(&run.stderr);
        assert!(!run.status.success(), "{file}: must fail");
        assert!(
            stderr.contains(expected),
            "{file}: expected {expected:?} in:\n{stderr}"
        );
        assert!(
            stderr.contains(file),
            "{file}: the message names the file:\n{stderr}"
        );
        assert!(!stderr.contains("panicked"), "{file}: panicked:\n{stderr}");
        assert!(!out.exists(), "{file}: no output file");
        checked += 1;
    }
    assert!(
        checked >= 15,
        "the corpus table lists the broken files ({checked} checked)"
    );
    // The good files render.
    for file in ["good_triangle.gltf", "good_strip.glb"] {
        common::succeeded(&mut render_model(&corpus.join(file), &out));
    }
}

#[test]
fn bad_style_files_and_options_get_clear_errors() {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("styles");
    std::fs::create_dir_all(&dir).unwrap();
    let cases = [
        (
            "seeds.json",
            r#"{"density":0.01,"layers":[{"seeds":60,"angle_deg":0,"stroke_px":[30,3],"tone_range":[0,1]}]}"#,
            "layers[0].seeds",
        ),
        (
            "tone.json",
            r#"{"density":0.01,"layers":[{"seeds":16,"angle_deg":0,"stroke_px":[30,3],"tone_range":[0.5,0.2]}]}"#,
            "tone range",
        ),
        (
            "unknown.json",
            r#"{"density":0.01,"layerz":[]}"#,
            "unknown field",
        ),
        ("syntax.json", r#"{"density":"#, "style file"),
    ];
    for (name, text, expected) in cases {
        let path = dir.join(name);
        std::fs::write(&path, text).unwrap();
        let run = rptam()
            .args(["render", "--style"])
            .arg(&path)
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&run.stderr);
        assert!(
            !run.status.success() && stderr.contains(expected) && stderr.contains(name),
            "{name}: {stderr}"
        );
    }
    let style = Path::new(env!("CARGO_MANIFEST_DIR")).join("styles/cross-hatch.json");
    let out = dir.join("ok.png");
    common::succeeded(
        rptam()
            .args(["--validation", "render", "--width", "96", "--height", "64"])
            .arg("--style")
            .arg(&style)
            .arg("--out")
            .arg(&out),
    );
    for bad in [
        &["--frames", "3", "--out", "x.png"][..],
        &["--zoom", "a:b"],
        &["--zoom", "41"],
        &["--zoom", "inf"],
        &["--zoom", "nan"],
        &["--zoom", "1e400"],
        &["--seeds", "60"],
        &["--coverage-resolution", "100"],
    ] {
        let run = rptam().arg("render").args(bad).output().unwrap();
        let stderr = String::from_utf8_lossy(&run.stderr);
        assert!(
            !run.status.success() && !stderr.contains("panicked") && stderr.len() > 10,
            "{bad:?}: {stderr}"
        );
    }
}

#[test]
fn zoom_animation_writes_frames_and_a_gif() {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("zoom");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let gif = dir.join("zoom.gif");
    common::succeeded(
        rptam()
            .args(["--validation", "render", "--width", "96", "--height", "72"])
            .args(["--zoom", "0:2", "--frames", "4", "--seeds", "16"])
            .args(["--tessellation", "6", "--out"])
            .arg(&gif),
    );
    let frames: Vec<_> = std::fs::read_dir(dir.join("zoom-frames"))
        .unwrap()
        .collect();
    assert_eq!(frames.len(), 4);
    let decoder = image::codecs::gif::GifDecoder::new(std::io::BufReader::new(
        std::fs::File::open(&gif).unwrap(),
    ))
    .unwrap();
    use image::AnimationDecoder;
    assert_eq!(decoder.into_frames().count(), 4);
}

/// A model without UVs renders by default, and the output says that automatic
/// charts were used (stderr note, JSON field); the retired `--fallback-uv` is still
/// accepted, with a note; `--charts always` charts a model that has UVs.
#[test]
fn models_without_uvs_render_with_automatic_charts_from_the_cli() {
    let data = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data");
    let out = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("charts-cli.png");
    let run = |model: &str, extra: &[&str]| {
        let run = common::succeeded(
            rptam()
                .args([
                    "render", "--width", "64", "--height", "48", "--json", "--model",
                ])
                .arg(data.join(model))
                .args(extra)
                .arg("--out")
                .arg(&out),
        );
        let stderr = String::from_utf8_lossy(&run.stderr).to_string();
        let json: serde_json::Value = serde_json::from_slice(&run.stdout).unwrap();
        (json["charted_primitives"].as_u64().unwrap(), stderr)
    };
    let (charted, stderr) = run("Box.gltf", &[]);
    assert_eq!(charted, 1);
    assert!(
        stderr.contains("note: automatic box charts for 1 of 1 primitives"),
        "{stderr}"
    );
    let (charted, stderr) = run("Box.gltf", &["--fallback-uv"]);
    assert_eq!(charted, 1);
    assert!(stderr.contains("--fallback-uv is retired"), "{stderr}");
    assert_eq!(run("BoxTextured.gltf", &[]).0, 0);
    assert_eq!(run("BoxTextured.gltf", &["--charts", "always"]).0, 1);
}
