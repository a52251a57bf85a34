//! The hatching pass on triangle meshes (the teapot, a generated glTF model and the
//! textured Duck) against the CPU f64 mesh reference, in both level-of-detail
//! modes.

mod common;

use std::path::{Path, PathBuf};

use glam::{DMat4, DVec3};
use rptam::camera::Camera;
use rptam::gpu::Context;
use rptam::hatch::{HatchSettings, LodMode, Renderer};
use rptam::reference::{Comparison, ReferenceMesh};
use rptam::scene::{Scene, SceneSource};
use rptam::style::{Preset, Style};

const W: u32 = 160;
const H: u32 = 120;

/// Renders `scene` with `model` on the GPU and in f64 (with its base colour
/// textures); compares them. Writes the images under target/ when the comparison
/// fails `ok`.
fn compare(
    ctx: &Context,
    renderer: &mut Renderer,
    scene: &Scene,
    model: DMat4,
    camera: &Camera,
    lod: LodMode,
    label: &str,
) -> Comparison {
    let style = Style::cross_hatch(64, 4, 3).unwrap();
    let settings = HatchSettings {
        lod,
        light_dir: [0.2, -1.0, 1.2],
        ambient: 0.25,
        base_color: scene.base_color,
        ..HatchSettings::default()
    };
    compare_styled(
        ctx, renderer, scene, model, camera, &style, &settings, label,
    )
}

/// [`compare`] with a given style and settings.
#[allow(clippy::too_many_arguments)]
fn compare_styled(
    ctx: &Context,
    renderer: &mut Renderer,
    scene: &Scene,
    model: DMat4,
    camera: &Camera,
    style: &Style,
    settings: &HatchSettings,
    label: &str,
) -> Comparison {
    let mesh = common::Uploaded::new(ctx, &scene.mesh, scene.textures.as_ref(), label);
    let draw = mesh.draw_with_model(model);
    let gpu = renderer
        .render(ctx, &draw, style, camera, settings)
        .unwrap()
        .image;
    let started = std::time::Instant::now();
    let reference = ReferenceMesh::new(&scene.mesh, model)
        .unwrap()
        .with_textures(scene.textures.clone())
        .render(style, renderer.stroke_textures(), settings, camera);
    let ms = started.elapsed().as_secs_f64() * 1e3;
    assert!(
        reference.value.iter().all(|v| v.is_finite()),
        "{label}: reference is finite"
    );
    let cmp = common::compare_with_reference("mesh_reference", label, &gpu, &reference);
    println!("{label}: {cmp:?}, reference {ms:.0} ms");
    assert!(
        cmp.pixels > cmp.covered / 2,
        "{label}: most covered pixels are compared: {cmp:?}"
    );
    cmp
}

#[test]
fn teapot_matches_the_f64_reference() {
    let ctx = common::validated_context();
    let mut renderer = Renderer::new(&ctx, W, H).unwrap();
    let scene = Scene::load(&SceneSource::Teapot { level: 16 }).unwrap();
    let camera = scene.camera(W, H, 0.0, 0.0, 0.0);
    for lod in [LodMode::Analytic, LodMode::Derivatives] {
        let label = format!("teapot {lod:?}");
        let cmp = compare(
            &ctx,
            &mut renderer,
            &scene,
            DMat4::IDENTITY,
            &camera,
            lod,
            &label,
        );
        assert!(common::within_tolerance(&cmp), "{label}: {cmp:?}");
    }
    common::assert_validation_clean(&ctx);
    renderer.destroy(&ctx);
}

/// The Duck sample with its base colour texture (and automatic box charts for its
/// stretched UVs), pencil preset as `rptam render` draws it. The shader decodes
/// and filters the sRGB texels itself: with the driver's own sRGB sampling
/// (lavapipe, Mesa 22.3.6) the tone was about 1e-3 darker, which this preset's
/// fading strokes show: this view measured 99.67% (derivatives) and 99.73%
/// (analytic) within 2/255, below the tolerance.
#[test]
fn textured_duck_matches_the_f64_reference() {
    let ctx = common::validated_context();
    let mut renderer = Renderer::new(&ctx, W, H).unwrap();
    let scene = Scene::load(&SceneSource::Gltf {
        path: PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/data/Duck.gltf"),
        options: Default::default(),
    })
    .unwrap();
    assert!(scene.textures.is_some(), "the Duck has its texture");
    let camera = scene.camera(W, H, 0.0, 0.0, 0.0);
    let (style, look) = Preset::Pencil.style(64, 1).unwrap();
    for lod in [LodMode::Analytic, LodMode::Derivatives] {
        let mut settings = HatchSettings {
            lod,
            light_dir: [0.2, -1.0, 1.2],
            ambient: 0.25,
            base_color: scene.base_color,
            ..HatchSettings::default()
        };
        settings.apply_look(&look);
        let label = format!("textured duck {lod:?}");
        let cmp = compare_styled(
            &ctx,
            &mut renderer,
            &scene,
            DMat4::IDENTITY,
            &camera,
            &style,
            &settings,
            &label,
        );
        assert!(common::within_tolerance(&cmp), "{label}: {cmp:?}");
    }
    common::assert_validation_clean(&ctx);
    renderer.destroy(&ctx);
}

/// A torus (UV seams where u and v wrap, self-occlusion at the hole) written as a
/// GLB file.
fn write_torus_glb(path: &Path) {
    let (segments, rings) = (48u32, 24u32);
    let (big, small) = (1.0f64, 0.4f64);
    let (mut pos, mut uv, mut idx) = (Vec::new(), Vec::new(), Vec::new());
    for r in 0..=rings {
        for s in 0..=segments {
            let (u, v) = (
                f64::from(s) / f64::from(segments),
                f64::from(r) / f64::from(rings),
            );
            let (phi, theta) = (u * std::f64::consts::TAU, v * std::f64::consts::TAU);
            let rho = big + small * theta.cos();
            pos.extend([rho * phi.cos(), small * theta.sin(), rho * phi.sin()].map(|c| c as f32));
            uv.extend([(u * 6.0) as f32, (v * 2.0) as f32]);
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
    for f in pos.iter().chain(&uv) {
        bin.extend(f.to_le_bytes());
    }
    for i in &idx {
        bin.extend(i.to_le_bytes());
    }
    let n = pos.len() / 3;
    let (pb, ub, ib) = (pos.len() * 4, uv.len() * 4, idx.len() * 4);
    let lim = big + small;
    let mut json = format!(
        r#"{{"asset":{{"version":"2.0"}},"scene":0,"scenes":[{{"nodes":[0]}}],"nodes":[{{"mesh":0}}],
"meshes":[{{"name":"torus","primitives":[{{"attributes":{{"POSITION":0,"TEXCOORD_0":1}},"indices":2}}]}}],
"buffers":[{{"byteLength":{len}}}],
"bufferViews":[{{"buffer":0,"byteOffset":0,"byteLength":{pb}}},{{"buffer":0,"byteOffset":{pb},"byteLength":{ub}}},{{"buffer":0,"byteOffset":{o2},"byteLength":{ib}}}],
"accessors":[{{"bufferView":0,"componentType":5126,"count":{n},"type":"VEC3","min":[-{lim},-{small},-{lim}],"max":[{lim},{small},{lim}]}},{{"bufferView":1,"componentType":5126,"count":{n},"type":"VEC2"}},{{"bufferView":2,"componentType":5125,"count":{ni},"type":"SCALAR"}}]}}"#,
        len = bin.len(),
        o2 = pb + ub,
        ni = idx.len(),
    )
    .into_bytes();
    json.resize(json.len().next_multiple_of(4), b' ');
    let mut glb = Vec::new();
    let total = 12 + 8 + json.len() + 8 + bin.len();
    for word in [0x4654_6c67, 2, total as u32, json.len() as u32, 0x4e4f_534a] {
        glb.extend(u32::to_le_bytes(word));
    }
    glb.extend(&json);
    glb.extend(u32::to_le_bytes(bin.len() as u32));
    glb.extend(u32::to_le_bytes(0x004e_4942));
    glb.extend(&bin);
    std::fs::write(path, glb).unwrap();
}

/// A glTF model under a rotating, non-uniformly scaling model matrix (normals by
/// the cofactor, tangents by the linear part, as the vertex shader does).
#[test]
fn gltf_torus_matches_the_f64_reference() {
    let path = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("torus.glb");
    write_torus_glb(&path);
    let scene = Scene::load(&SceneSource::Gltf {
        path,
        options: Default::default(),
    })
    .unwrap();
    let ctx = common::validated_context();
    let mut renderer = Renderer::new(&ctx, W, H).unwrap();
    let model = DMat4::from_axis_angle(DVec3::new(1.0, 2.0, 0.5).normalize(), 0.7)
        * DMat4::from_scale(DVec3::new(1.3, 0.8, 1.0));
    let camera = Camera::look_at(
        DVec3::new(2.2, -3.0, 2.4),
        DVec3::ZERO,
        DVec3::Z,
        &rptam::camera::Lens {
            fov_y: 40f64.to_radians(),
            near: 0.1,
            far: 20.0,
        },
        W,
        H,
    );
    for lod in [LodMode::Analytic, LodMode::Derivatives] {
        let label = format!("torus {lod:?}");
        let cmp = compare(&ctx, &mut renderer, &scene, model, &camera, lod, &label);
        assert!(common::within_tolerance(&cmp), "{label}: {cmp:?}");
    }
    common::assert_validation_clean(&ctx);
    renderer.destroy(&ctx);
}

/// At the default view (`rptam render`: the teapot, 800 x 600) the pixels left out
/// near silhouettes and seams are few: measured 3.70% of the covered pixels (those
/// whose centre lies within a quarter pixel of the borders of the teapot's 32
/// patches, each with its own UV square, or within half a pixel of a contour, the
/// outline included). With analytic LOD the mask does not depend on the style, so
/// a cheap one keeps this fast; no GPU needed. The next test checks the tool's own
/// default render (derivative LOD). Since the default view frames the whole
/// bounding sphere (issue 23 item 4) the teapot covers 72,608 pixels instead of
/// over 100,000, so the bands along its edges weigh more: 2.80% and 2.95% before,
/// now 3.70% and 3.91%; the bound is 4.5%.
#[test]
fn few_pixels_are_left_out_at_the_default_view() {
    let (w, h) = (800, 600);
    let scene = Scene::load(&SceneSource::Teapot { level: 16 }).unwrap();
    let camera = scene.camera(w, h, 0.0, 0.0, 0.0);
    let style = Style::cross_hatch(4, 1, 1).unwrap();
    let strokes = vec![rptam::stroke::StrokeTexture::pencil()];
    let settings = HatchSettings {
        lod: LodMode::Analytic,
        ..HatchSettings::default()
    };
    let started = std::time::Instant::now();
    let reference = ReferenceMesh::new(&scene.mesh, DMat4::IDENTITY)
        .unwrap()
        .render(&style, &strokes, &settings, &camera);
    let covered = reference.covered.iter().filter(|&&c| c).count();
    let excluded = reference
        .covered
        .iter()
        .zip(&reference.decidable)
        .filter(|&(&c, &d)| c && !d)
        .count();
    let fraction = excluded as f64 / covered as f64;
    println!(
        "default view: {excluded} of {covered} covered pixels left out ({:.2}%), {:.0} ms",
        100.0 * fraction,
        started.elapsed().as_secs_f64() * 1e3
    );
    assert!(
        covered > 60_000,
        "the teapot fills the view ({covered} pixels)"
    );
    assert!(fraction <= 0.045, "{excluded} of {covered} left out");
}

/// The same bound at the tool's own default view (the teapot at 800x600, the pencil
/// preset, derivative LOD): its reference also leaves out the pixels the rasterizer
/// may give to either of two triangles whose values differ there. Also checks the
/// default render against it (the comparison's tolerance).
#[test]
fn the_default_render_leaves_out_at_most_4_5_percent() {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("mesh_reference_default");
    std::fs::create_dir_all(&dir).unwrap();
    let run = common::succeeded(
        std::process::Command::new(env!("CARGO_BIN_EXE_rptam"))
            .args(["--validation", "render", "--json", "--out"])
            .arg(dir.join("gpu.png"))
            .arg("--reference")
            .arg(dir.join("reference.png")),
    );
    let report: serde_json::Value = serde_json::from_slice(&run.stdout).unwrap();
    assert_eq!(report["lod"], "derivatives");
    assert_eq!(
        (report["width"].as_u64(), report["height"].as_u64()),
        (Some(800), Some(600))
    );
    let cmp = &report["reference"];
    println!("default render: {cmp}");
    assert!(cmp["excluded_fraction"].as_f64().unwrap() <= 0.045, "{cmp}");
    assert!(cmp["within_2"].as_f64().unwrap() >= 0.999, "{cmp}");
    assert!(cmp["mean_abs"].as_f64().unwrap() <= 0.5, "{cmp}");
}

/// `rptam render --model FILE --reference REF --diff DIFF --json` writes both images
/// and reports the comparison, as it does for the plane.
#[test]
fn cli_reports_the_model_comparison_in_json() {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("mesh_reference_cli");
    std::fs::create_dir_all(&dir).unwrap();
    let model = dir.join("torus.glb");
    write_torus_glb(&model);
    let (reference, diff) = (dir.join("reference.png"), dir.join("diff.png"));
    let run = common::succeeded(
        std::process::Command::new(env!("CARGO_BIN_EXE_rptam"))
            .args(["--validation", "render", "--width", "96", "--height", "72"])
            .args(["--seeds", "16", "--lod", "analytic", "--json", "--model"])
            .arg(&model)
            .arg("--out")
            .arg(dir.join("gpu.png"))
            .arg("--reference")
            .arg(&reference)
            .arg("--diff")
            .arg(&diff),
    );
    let stdout = String::from_utf8_lossy(&run.stdout);
    let report: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    let cmp = &report["reference"];
    let (pixels, covered, excluded) = (
        cmp["pixels"].as_u64().unwrap(),
        cmp["covered"].as_u64().unwrap(),
        cmp["excluded"].as_u64().unwrap(),
    );
    assert!(pixels > 500 && pixels + excluded == covered, "{cmp}");
    assert!(cmp["within_2"].as_f64().unwrap() >= 0.999, "{cmp}");
    assert!(cmp["excluded_fraction"].as_f64().unwrap() < 0.5, "{cmp}");
    assert!(report["reference_ms"].as_f64().unwrap() > 0.0);
    for image in [&reference, &diff] {
        assert_eq!(image::image_dimensions(image).unwrap(), (96, 72));
    }
}

/// The tie margin follows the rasterizer's sub-pixel precision: lavapipe reports 8
/// bits (the default margin, 1/256 px); a device with Vulkan's least, 4 bits, snaps
/// corners 16 times further, and its reference leaves out more pixels near edges
/// with derivative LOD (the teapot at 96 x 64, the grazing view of the zoom
/// ladder's first rung, where ties were found). The GPU only reports its bits.
#[test]
fn the_tie_margin_follows_the_sub_pixel_bits() {
    let ctx = common::validated_context();
    assert_eq!(ctx.info().limits.sub_pixel_precision_bits, 8, "lavapipe");
    let scene = Scene::load(&SceneSource::Teapot { level: 12 }).unwrap();
    let camera = scene
        .zoom_target(96.0 / 64.0, 0.0, 0.0)
        .tilted(80.0)
        .camera(96, 64, 0.0);
    let style = Style::cross_hatch(16, 4, 3).unwrap();
    let strokes = vec![rptam::stroke::StrokeTexture::pencil(); 4];
    let settings = HatchSettings {
        lod: LodMode::Derivatives,
        ..HatchSettings::default()
    };
    let mesh = ReferenceMesh::new(&scene.mesh, DMat4::IDENTITY).unwrap();
    let excluded = |m: ReferenceMesh| {
        let r = m.render(&style, &strokes, &settings, &camera);
        r.covered
            .iter()
            .zip(&r.decidable)
            .filter(|&(&c, &d)| c && !d)
            .count()
    };
    let (default, eight, four) = (
        excluded(mesh.clone()),
        excluded(mesh.clone().with_sub_pixel_bits(8)),
        excluded(mesh.with_sub_pixel_bits(4)),
    );
    println!("left out: default {default}, 8 bits {eight}, 4 bits {four}");
    assert_eq!(default, eight);
    assert!(four > eight, "4 bits: {four}, 8 bits: {eight}");
}
