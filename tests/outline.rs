//! Outlines drawn with the hatching (src/outline): the GPU's lines against the f64
//! reference of the same rule, their stability over an orbit and a zoom, and how
//! they combine with the hatching.
//!
//! The outline alone is measured on a paper-white scene (ambient light 1 and a
//! white material: tone 0 everywhere, so the hatching draws nothing), where each
//! pixel is 1 - ink.

mod common;

use glam::{DMat4, DVec3};
use rptam::camera::{Camera, Lens};
use rptam::gpu::Context;
use rptam::hatch::{Draw, HatchSettings, Renderer, ShadingPath};
use rptam::mesh::{GpuMesh, Mesh, Vertex};
use rptam::outline::{reference, Outline};
use rptam::reference::ReferenceMesh;
use rptam::scene::{Scene, SceneSource};
use rptam::style::Style;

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
    // SAFETY: every submission that uses it is waited for (the renderer waits).
    let gpu = unsafe { rptam::gpu::Scoped::new(ctx, GpuMesh::new(ctx, mesh, "mesh").unwrap()) };
    let draw = Draw {
        mesh: gpu.io(),
        model: DMat4::IDENTITY,
        uv_origin: [0.0, 0.0],
    };
    let style = Style::cross_hatch(16, 2, 3).unwrap();
    renderer
        .render(ctx, &draw, &style, camera, settings)
        .unwrap()
        .image
}

/// Ink per pixel of a paper-white render.
fn ink_of(img: &image::RgbaImage) -> Vec<f64> {
    img.pixels()
        .map(|p| 1.0 - f64::from(p.0[0]) / 255.0)
        .collect()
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
        if off > 0 || std::env::var_os("KEEP").is_some() {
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
