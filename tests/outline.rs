//! Outlines drawn with the hatching (src/outline): the GPU's lines against the f64
//! reference of the same rule, their stability over an orbit and a zoom, and how
//! they combine with the hatching.
//!
//! The outline alone is measured on a paper-white scene (ambient light 1 and a
//! white material: tone 0 everywhere, so the hatching draws nothing), where each
//! pixel is 1 - ink.

mod common;

use common::rptam;
use glam::{DMat4, DVec3};
use rptam::camera::{Camera, Lens};
use rptam::gpu::Context;
use rptam::hatch::{HatchSettings, Renderer, ShadingPath};
use rptam::mesh::{Mesh, Vertex};
use rptam::outline::{reference, Outline};
use rptam::reference::coherence::ink as ink_of;
use rptam::reference::ReferenceMesh;
use rptam::scene::{Scene, SceneSource};
use rptam::style::{Style, StyleFile};

const W: u32 = 96;
const H: u32 = 72;

fn white(outline: Outline) -> HatchSettings {
    HatchSettings {
        path: ShadingPath::BruteForce,
        ambient: 1.0,
        base_color: [1.0; 3],
        outline: Some(outline),
        ..HatchSettings::default()
    }
}

fn render(
    ctx: &Context,
    renderer: &mut Renderer,
    mesh: &Mesh,
    camera: &Camera,
    settings: &HatchSettings,
) -> image::RgbaImage {
    let frame = render_frame(ctx, renderer, mesh, camera, settings);
    assert_eq!(
        frame.timings.outline_ms.is_some(),
        settings.outline.is_some()
    );
    frame.image
}

fn render_frame(
    ctx: &Context,
    renderer: &mut Renderer,
    mesh: &Mesh,
    camera: &Camera,
    settings: &HatchSettings,
) -> rptam::hatch::Frame {
    let gpu = common::Uploaded::new(ctx, mesh, None, "mesh");
    let draw = gpu.draw();
    let style = Style::cross_hatch(16, 2, 3).unwrap();
    renderer
        .render(ctx, &draw, &style, camera, settings)
        .unwrap()
}

/// A unit cube, flat shaded (each face its own vertices): every edge a crease.
fn cube() -> Mesh {
    let mut mesh = Mesh::default();
    for axis in 0..3 {
        for sign in [-1.0f32, 1.0] {
            let mut n = [0.0f32; 3];
            n[axis] = sign;
            let (u, v) = ((axis + 1) % 3, (axis + 2) % 3);
            let base = mesh.vertices.len() as u32;
            for (a, b) in [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)] {
                let mut p = [0.0f32; 3];
                p[axis] = sign;
                p[u] = a;
                p[v] = b;
                let (mut tu, mut tv) = ([0.0f32; 3], [0.0f32; 3]);
                tu[u] = 1.0;
                tv[v] = 1.0;
                mesh.vertices.push(Vertex {
                    position: p,
                    normal: n,
                    uv: [(a + 1.0) * 0.5, (b + 1.0) * 0.5],
                    tangent_u: tu,
                    tangent_v: tv,
                    ..Vertex::default()
                });
            }
            mesh.indices.extend([0, 1, 2, 0, 2, 3].map(|i| base + i));
        }
    }
    mesh
}

fn cube_camera() -> Camera {
    let lens = Lens {
        fov_y: 40f64.to_radians(),
        near: 0.5,
        far: 20.0,
    };
    Camera::look_at(
        DVec3::new(3.5, -4.5, 3.0),
        DVec3::ZERO,
        DVec3::Z,
        &lens,
        W,
        H,
    )
}

/// Compares a paper-white GPU render with the reference ink on the decidable
/// pixels; returns (pixels compared, pixels off by more than 1/255, decidable
/// fraction, reference ink sum).
fn compare(gpu: &image::RgbaImage, reference: &reference::OutlineInk) -> (usize, usize, f64, f64) {
    let ink = ink_of(gpu);
    let mut compared = 0;
    let mut off = 0;
    for (i, (&g, &r)) in ink.iter().zip(&reference.ink).enumerate() {
        if !reference.decidable[i] {
            continue;
        }
        compared += 1;
        if (g - r).abs() > 1.01 / 255.0 {
            off += 1;
        }
    }
    (
        compared,
        off,
        compared as f64 / ink.len() as f64,
        reference.ink.iter().sum(),
    )
}

#[test]
fn outlines_match_the_f64_reference() {
    let ctx = common::validated_context();
    let mut renderer = Renderer::new(&ctx, W, H).unwrap();
    let teapot = Scene::load(&SceneSource::Teapot { level: 6 }).unwrap();
    let cases = [
        ("cube", cube(), cube_camera(), Outline::default()),
        (
            "teapot",
            teapot.mesh.clone(),
            teapot.camera(W, H, 0.0, 0.0, 0.0),
            Outline::default(),
        ),
        (
            "teapot zoomed 3 octaves",
            teapot.mesh.clone(),
            teapot.camera(W, H, 3.0, -0.5, 0.2),
            Outline::default(),
        ),
        (
            "teapot, 6 px (the wide lines' module)",
            teapot.mesh.clone(),
            teapot.camera(W, H, 0.0, 0.4, 0.0),
            Outline {
                width_px: 6.0,
                crease_deg: 40.0,
            },
        ),
        (
            "teapot orbited, 2.5 px",
            teapot.mesh.clone(),
            teapot.camera(W, H, 0.5, 1.0, 0.3),
            Outline {
                width_px: 2.5,
                crease_deg: 30.0,
            },
        ),
    ];
    for (label, mesh, camera, outline) in cases {
        let gpu = render(&ctx, &mut renderer, &mesh, &camera, &white(outline));
        let reference = ReferenceMesh::new(&mesh, DMat4::IDENTITY).unwrap();
        let expected = reference::ink(&reference.surface(&camera), &outline);
        let (compared, off, decidable, ink) = compare(&gpu, &expected);
        let gpu_ink: f64 = ink_of(&gpu).iter().sum();
        println!(
            "{label}: {compared} pixels compared ({:.2}% decidable), {off} off by more than 1/255, ink {ink:.1} (GPU {gpu_ink:.1})",
            100.0 * decidable
        );
        if off * 1000 > compared {
            let dir = common::artifact_dir("outline_reference");
            gpu.save(dir.join(format!("{}-gpu.png", label.replace(' ', "_"))))
                .unwrap();
        }
        assert!(ink > 50.0, "{label}: the reference has outlines ({ink:.1})");
        assert!(
            decidable > 0.99,
            "{label}: {:.2}% decidable",
            100.0 * decidable
        );
        assert!(
            off * 1000 <= compared,
            "{label}: {off} of {compared} pixels differ from the reference"
        );
    }
    common::assert_validation_clean(&ctx);
    renderer.destroy(&ctx);
}

/// Pixels with at least half ink.
fn mask(img: &image::RgbaImage) -> Vec<bool> {
    ink_of(img).iter().map(|&i| i >= 0.5).collect()
}

/// The fraction of `a`'s line pixels with a line pixel of `b` at most one pixel
/// away (8-neighbourhood).
fn matched(a: &[bool], b: &[bool], w: u32, h: u32) -> f64 {
    let (w, h) = (w as i64, h as i64);
    let mut total = 0;
    let mut hit = 0;
    for y in 0..h {
        for x in 0..w {
            if !a[(y * w + x) as usize] {
                continue;
            }
            total += 1;
            let near = (-1..=1).any(|dy| {
                (-1..=1).any(|dx| {
                    let (u, v) = (x + dx, y + dy);
                    u >= 0 && v >= 0 && u < w && v < h && b[(v * w + u) as usize]
                })
            });
            hit += usize::from(near);
        }
    }
    hit as f64 / total.max(1) as f64
}

/// Frame-to-frame figures of a sequence of paper-white renders: per step, the
/// relative change of the total ink and the smaller of the two matched fractions.
fn steps(frames: &[image::RgbaImage]) -> Vec<(f64, f64)> {
    frames
        .windows(2)
        .map(|p| {
            let ink = |img: &image::RgbaImage| ink_of(img).iter().sum::<f64>();
            let (a, b) = (mask(&p[0]), mask(&p[1]));
            let (w, h) = p[0].dimensions();
            (
                (ink(&p[1]) - ink(&p[0])).abs() / ink(&p[0]),
                matched(&a, &b, w, h).min(matched(&b, &a, w, h)),
            )
        })
        .collect()
}

#[test]
fn outlines_are_stable_over_an_orbit_and_a_zoom() {
    let ctx = common::validated_context();
    let (w, h) = (128, 96);
    let mut renderer = Renderer::new(&ctx, w, h).unwrap();
    let teapot = Scene::load(&SceneSource::Teapot { level: 6 }).unwrap();
    let settings = white(Outline::default());
    // (label, views (zoom, yaw), largest relative change of the total ink a frame:
    // under the zoom the teapot grows by 1.4% a frame, and its smallest features,
    // the spout's rim, a few pixels across, gain lines as they grow).
    let orbit = (0..8).map(|i| (0.0, f64::from(i) * 0.5f64.to_radians()));
    let zoom = (0..8).map(|i| (f64::from(i) * 0.02, 0.0));
    let sequences = [
        (
            "orbit, 0.5 degrees a frame",
            orbit.collect::<Vec<_>>(),
            0.03,
        ),
        ("zoom, 1/50 octave a frame", zoom.collect(), 0.06),
    ];
    for (label, views, ink_change) in sequences {
        let frames: Vec<_> = views
            .iter()
            .map(|&(zoom, yaw)| {
                let camera = teapot.camera(w, h, zoom, yaw, 0.0);
                render(&ctx, &mut renderer, &teapot.mesh, &camera, &settings)
            })
            .collect();
        let steps = steps(&frames);
        let worst_ink = steps.iter().map(|s| s.0).fold(0.0, f64::max);
        let worst_match = steps.iter().map(|s| s.1).fold(1.0, f64::min);
        println!(
            "{label}: ink changes by at most {:.2}% a frame; at least {:.2}% of line pixels \
             have a line pixel within 1 px in the next frame and back",
            100.0 * worst_ink,
            100.0 * worst_match
        );
        // Popping, a line appearing or vanishing from one frame to the next, leaves
        // line pixels without a counterpart.
        assert!(worst_match >= 0.99, "{label}: {steps:?}");
        assert!(worst_ink <= ink_change, "{label}: {steps:?}");
    }
    // The metric sees popping: creases switched on and off between two frames of
    // the same view (crease_deg 20 and 180) fail it.
    let camera = teapot.camera(w, h, 0.0, 0.0, 0.0);
    let popping: Vec<_> = [20.0, 180.0]
        .iter()
        .map(|&crease_deg| {
            let outline = Outline {
                crease_deg,
                ..Outline::default()
            };
            render(&ctx, &mut renderer, &teapot.mesh, &camera, &white(outline))
        })
        .collect();
    let popped = steps(&popping)[0];
    println!("creases on and off: {popped:?}");
    assert!(popped.1 < 0.99, "popping detected: {popped:?}");
    common::assert_validation_clean(&ctx);
    renderer.destroy(&ctx);
}

#[test]
fn outlines_multiply_onto_the_hatching_and_cost_nothing_when_off() {
    let ctx = common::validated_context();
    let mut renderer = Renderer::new(&ctx, W, H).unwrap();
    let teapot = Scene::load(&SceneSource::Teapot { level: 6 }).unwrap();
    let camera = teapot.camera(W, H, 0.0, 0.2, 0.0);
    let lit = HatchSettings {
        path: ShadingPath::Coverage,
        ..HatchSettings::default()
    };
    let plain = render(&ctx, &mut renderer, &teapot.mesh, &camera, &lit);
    let outlined = render(
        &ctx,
        &mut renderer,
        &teapot.mesh,
        &camera,
        &HatchSettings {
            outline: Some(Outline::default()),
            ..lit
        },
    );
    let line = render(
        &ctx,
        &mut renderer,
        &teapot.mesh,
        &camera,
        &white(Outline::default()),
    );
    let mut worst = 0;
    for ((o, p), l) in outlined.pixels().zip(plain.pixels()).zip(line.pixels()) {
        let expected = (f64::from(p.0[0]) * f64::from(l.0[0]) / 255.0).round() as i32;
        worst = worst.max((i32::from(o.0[0]) - expected).abs());
    }
    assert!(
        worst <= 1,
        "outlined = hatching x (1 - ink) within 1/255, worst {worst}"
    );
    assert!(line.pixels().filter(|p| p.0[0] < 128).count() > 200);
    // A frame without outline records no outline pass and equals the plain image.
    let again = render_frame(&ctx, &mut renderer, &teapot.mesh, &camera, &lit);
    assert!(again.timings.outline_ms.is_none());
    assert_eq!(again.image, plain);
    common::assert_validation_clean(&ctx);
    renderer.destroy(&ctx);
}

#[test]
fn style_files_set_outlines_and_bad_values_are_named() {
    let layer =
        r#""layers": [{"seeds": 16, "angle_deg": 0, "stroke_px": [30, 3], "tone_range": [0, 1]}]"#;
    let text =
        format!(r#"{{"density": 0.01, "outline": {{"width_px": 2, "crease_deg": 30}}, {layer}}}"#);
    let file = StyleFile::parse(&text, "s.json").unwrap();
    let (_, look) = file.build(std::path::Path::new(".")).unwrap();
    assert_eq!(
        look.outline,
        Some(Outline {
            width_px: 2.0,
            crease_deg: 30.0
        })
    );
    let text = format!(r#"{{"density": 0.01, "outline": {{}}, {layer}}}"#);
    let (_, look) = StyleFile::parse(&text, "s.json")
        .unwrap()
        .build(std::path::Path::new("."))
        .unwrap();
    assert_eq!(look.outline, Some(Outline::default()));
    for (outline, expected) in [
        (
            r#"{"width_px": 20}"#,
            "invalid style file s.json: outline.width_px: 20 is outside 0.25..=8",
        ),
        (
            r#"{"crease_deg": 0}"#,
            "invalid style file s.json: outline.crease_deg: 0 is outside (0, 180]",
        ),
        (r#"{"colour": 1}"#, "unknown field `colour`"),
    ] {
        let text = format!(r#"{{"density": 0.01, "outline": {outline}, {layer}}}"#);
        let error = StyleFile::parse(&text, "s.json").unwrap_err().to_string();
        assert!(error.contains(expected), "{error}");
    }
}

#[test]
fn render_draws_outlines_on_the_gpu_and_the_reference_and_refuses_bad_values() {
    let dir = common::artifact_dir("outline_cli");
    let out = dir.join("outlined.png");
    let small = ["--width", "96", "--height", "72", "--tessellation", "6"];
    let run = common::succeeded(
        rptam()
            .args(["render", "--outline", "--crease-deg", "35", "--json"])
            .args(small)
            .arg("--reference")
            .arg(dir.join("reference.png"))
            .arg("--out")
            .arg(&out),
    );
    let doc: serde_json::Value = serde_json::from_slice(&run.stdout).expect("JSON on stdout");
    assert!(doc["first_frame"]["outline_ms"].is_number(), "{doc}");
    let within = doc["reference"]["within_2"].as_f64().unwrap();
    assert!(
        within >= 0.999,
        "outlined GPU vs outlined reference: {within}"
    );
    // The same through a style file's "outline".
    let style = dir.join("outlined.json");
    std::fs::write(
        &style,
        r#"{"density": 0.0104167, "outline": {"width_px": 2},
            "layers": [{"seeds": 16, "angle_deg": 45, "stroke_px": [30, 3], "tone_range": [0, 1]}]}"#,
    )
    .unwrap();
    common::succeeded(
        rptam()
            .args(["render"])
            .args(small)
            .arg("--style")
            .arg(&style)
            .arg("--out")
            .arg(dir.join("style.png")),
    );

    let refused = dir.join("refused.png");
    for (args, expected) in [
        (
            &["--outline-width", "20"][..],
            "--outline.width_px: 20 is outside 0.25..=8",
        ),
        (
            &["--crease-deg", "200"],
            "--outline.crease_deg: 200 is outside (0, 180]",
        ),
        (
            &["--outline", "--method", "tam"],
            "outlines are drawn with the RPTAM hatching",
        ),
    ] {
        let run = rptam()
            .arg("render")
            .args(small)
            .args(args)
            .arg("--out")
            .arg(&refused)
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&run.stderr);
        assert!(
            !run.status.success() && stderr.contains(expected) && !stderr.contains("panicked"),
            "{args:?}: {stderr}"
        );
        assert!(!refused.exists(), "{args:?} wrote an image");
    }
}
