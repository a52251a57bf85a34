//! The shared vertices' f32 UVs (issue 24 item 3). The view mesh draws a triangle
//! with the model's own vertices (absolute f32 UVs) while its UVs are within
//! 2^13 of its pixels' footprint (`SHARED_UV_PIXELS` in
//! src/engine/view_mesh/mod.rs, whose doc gives the precision analysis), and
//! gives it a piece with its own UV origin beyond. A plane facing the camera (one
//! footprint everywhere) with its UVs offset by whole periods of the seed-space
//! tiling draws the image of the same plane with small UVs up to f32's rounding:
//! at the bound every pixel is within 2/255 of it in both level-of-detail modes,
//! and it matches the f64 reference. The negative control draws the small-UV
//! view mesh with its f32 UVs offset 16 times further (what the shared vertices
//! would hold under a 16 times larger bound): the image leaves the tolerance.

mod common;

use glam::DVec3;
use rptam::camera::{Camera, Lens};
use rptam::hatch::{HatchSettings, LodMode, Renderer};
use rptam::mesh::{Mesh, Vertex};
use rptam::reference::ReferenceMesh;
use rptam::scene::Scene;
use rptam::style::Style;
use rptam::view_mesh::{ViewMesh, WorldMesh};

const W: u32 = 160;
const H: u32 = 120;
/// The camera's distance from the plane and its vertical field of view.
const DEPTH: f64 = 0.8;
const FOV_DEG: f64 = 40.0;
/// `SHARED_UV_PIXELS`: the largest UV a shared vertex has, in pixel footprints.
const BOUND: f64 = 8192.0;
/// The offsets are whole multiples of this, a period of the seed-space tiling
/// at every level shaded here (`2^(n + 1)` at level `n <= 0`).
const PERIOD: f64 = 2.0;

/// The unit square in the plane z = 0 (facing +z) with UVs `offset + s (x, y)`.
fn plane(offset: f64, s: f64) -> Scene {
    let vertices = [(0.0, 0.0), (1.0, 0.0), (0.0, 1.0), (1.0, 1.0)]
        .map(|(x, y): (f64, f64)| Vertex {
            position: [x as f32, y as f32, 0.0],
            normal: [0.0, 0.0, 1.0],
            uv: [(offset + x * s) as f32, (offset + y * s) as f32],
            tangent_u: [(1.0 / s) as f32, 0.0, 0.0],
            tangent_v: [0.0, (1.0 / s) as f32, 0.0],
            color: [1.0; 4],
            material_uv: [0.0, 0.0, -1.0],
            uv_origin: [0.0; 4],
        })
        .to_vec();
    Scene::from_mesh(
        Mesh {
            vertices,
            indices: vec![0, 1, 2, 2, 1, 3],
        },
        [1.0; 3],
    )
}

/// The camera facing the plane's middle from `DEPTH` away: the plane fills the
/// view (and lies within the clipping band: no triangle is clipped).
fn camera() -> Camera {
    Camera::look_at(
        DVec3::new(0.5, 0.5, DEPTH),
        DVec3::new(0.5, 0.5, 0.0),
        DVec3::Y,
        &Lens {
            fov_y: FOV_DEG.to_radians(),
            near: 0.1,
            far: 3.0,
        },
        W,
        H,
    )
}

/// The plane's pixel footprint `density 2^level` and its UV scale giving it.
fn footprint_and_scale(style: &Style, level: f64) -> (f64, f64) {
    let pixel = 2.0 * DEPTH * (FOV_DEG.to_radians() / 2.0).tan() / f64::from(H);
    let f = style.density * level.exp2();
    (f, f / pixel)
}

/// The fraction of `a`'s pixels within 2/255 of `b`'s and the largest difference.
fn within_2(a: &image::RgbaImage, b: &image::RgbaImage) -> (f64, u8) {
    let (mut close, mut max) = (0usize, 0u8);
    for (p, q) in a.pixels().zip(b.pixels()) {
        let d = p.0[0].abs_diff(q.0[0]);
        close += usize::from(d <= 2);
        max = max.max(d);
    }
    (close as f64 / f64::from(W * H), max)
}

struct Views {
    ctx: rptam::gpu::Context,
    renderer: Renderer,
    style: Style,
}

impl Views {
    fn new() -> Self {
        let ctx = common::validated_context();
        let renderer = Renderer::new(&ctx, W, H).unwrap();
        Self {
            ctx,
            renderer,
            style: Style::cross_hatch(16, 4, 3).unwrap(),
        }
    }

    fn settings(lod: LodMode) -> HatchSettings {
        HatchSettings {
            lod,
            light_dir: [0.2, -1.0, 1.2],
            ambient: 0.25,
            ..HatchSettings::default()
        }
    }

    /// The view mesh of `scene` and its image through the renderer's path.
    fn render(&mut self, scene: &Scene, lod: LodMode) -> (ViewMesh, image::RgbaImage) {
        let settings = Self::settings(lod);
        let world = WorldMesh::of_scene(scene).unwrap();
        let view = world.view_mesh(&camera(), &self.style, settings.level_limit);
        let (frame, _) = self
            .renderer
            .render_world(&self.ctx, &world, None, &self.style, &camera(), &settings)
            .unwrap();
        (view, frame.image)
    }

    /// `view` drawn with its f32 UVs offset by `offset`, as shared vertices with
    /// those absolute UVs would hold them.
    fn render_offset(&mut self, view: &ViewMesh, offset: f64, lod: LodMode) -> image::RgbaImage {
        let mut moved = view.clone();
        for v in &mut moved.mesh.vertices {
            assert_eq!(v.uv_origin, [0.0; 4]);
            v.uv = v.uv.map(|u| (f64::from(u) + offset) as f32);
        }
        let draw = self.renderer.upload_view(&self.ctx, &moved, None).unwrap();
        self.renderer
            .render(
                &self.ctx,
                &draw,
                &self.style,
                &moved.camera,
                &Self::settings(lod),
            )
            .unwrap()
            .image
    }

    fn destroy(self) {
        common::assert_validation_clean(&self.ctx);
        self.renderer.destroy(&self.ctx);
    }
}

/// The styles and levels of detail the plane is drawn at: the cross hatching
/// at densities 1/96 (the default), 1/80 and 1/128, and pixel footprints 1%
/// over 2^-7, so that its UVs reach the bound (the footprint over the least
/// power of two it compares with), at level fractions 0.60, 0.34 and 0.01.
fn styles_and_levels() -> Vec<(Style, f64)> {
    [96.0, 80.0, 128.0]
        .map(|d: f64| {
            let style = Style {
                density: 1.0 / d,
                ..Style::cross_hatch(16, 4, 3).unwrap()
            };
            let level = (1.01 * d / 128.0).log2();
            (style, level)
        })
        .to_vec()
}

fn at_the_bound(lod: LodMode) {
    let mut views = Views::new();
    for (style, level) in styles_and_levels() {
        views.style = style;
        let (f, s) = footprint_and_scale(&views.style, level);
        let label = format!(
            "{lod:?} density {:.5} level {level:.3}",
            views.style.density
        );
        let (_, small) = views.render(&plane(0.0, s), lod);
        // The largest offset whose UVs are within the bound's power of two.
        let power = 2f64.powi(f.log2().floor() as i32);
        let offset = ((BOUND * power - s) / PERIOD).floor() * PERIOD;
        let reach = (offset + s) / f;
        assert!(reach > 0.95 * BOUND && reach <= BOUND, "{label}: {reach}");
        let scene = plane(offset, s);
        let (view, image) = views.render(&scene, lod);
        assert_eq!(view.clipped, 0, "{label}");
        assert!(
            view.mesh.vertices.iter().all(|v| v.uv_origin == [0.0; 4]),
            "{label}: the plane at {reach:.0} footprints keeps its shared vertices"
        );
        let (close, max) = within_2(&image, &small);
        println!("{label}: UVs {reach:.0} footprints: {close} within 2/255 of the small UVs', largest {max}");
        assert!(close == 1.0, "{label}: {close} within 2/255, largest {max}");
        let reference = ReferenceMesh::of_scene(&scene)
            .unwrap()
            .with_sub_pixel_bits(views.ctx.info().limits.sub_pixel_precision_bits)
            .render(
                &views.style,
                views.renderer.stroke_textures(),
                &Views::settings(lod),
                &camera(),
            );
        let cmp = common::compare_with_reference("shared_uvs", &label, &image, &reference);
        println!("{label}: reference {cmp:?}");
        assert!(common::within_tolerance(&cmp), "{label}: {cmp:?}");
        assert!(cmp.pixels > (W * H / 2) as usize, "{label}: {cmp:?}");
        // Twice as far out the plane gets pieces with their own origins, and
        // its image stays that of the small UVs.
        let (view, image) = views.render(&plane(offset * 2.0, s), lod);
        assert!(
            view.mesh.vertices.iter().any(|v| v.uv_origin != [0.0; 4]),
            "{label}: beyond the bound"
        );
        let (close, max) = within_2(&image, &small);
        assert!(close == 1.0, "{label}: pieces {close}, largest {max}");
    }
    views.destroy();
}

#[test]
fn a_plane_at_the_bound_keeps_its_vertices_and_its_image_analytic() {
    at_the_bound(LodMode::Analytic);
}

#[test]
fn a_plane_at_the_bound_keeps_its_vertices_and_its_image_derivatives() {
    at_the_bound(LodMode::Derivatives);
}

/// Negative control: the plane's small-UV view mesh drawn with its f32 UVs 16
/// times the bound away (what a 16 times larger bound would draw shared) is
/// off by more than 2/255 at more than 0.1% of the pixels in both modes
/// (89.8-97.5% within 2/255 measured, largest 8-16/255), while at the bound the
/// same construction keeps every pixel within 2/255.
#[test]
fn shared_uvs_16_times_beyond_the_bound_leave_the_tolerance() {
    let mut views = Views::new();
    for lod in [LodMode::Analytic, LodMode::Derivatives] {
        for (style, level) in styles_and_levels() {
            views.style = style;
            let (f, s) = footprint_and_scale(&views.style, level);
            let label = format!(
                "{lod:?} density {:.5} level {level:.3}",
                views.style.density
            );
            let (view, small) = views.render(&plane(0.0, s), lod);
            // 2, 4 and 8 times the bound are measured (printed: the figures in
            // `SHARED_UV_PIXELS`'s doc), not checked.
            for times in [1.0, 2.0, 4.0, 8.0, 16.0] {
                let offset = (times * BOUND * f / PERIOD).round() * PERIOD;
                let image = views.render_offset(&view, offset, lod);
                let (close, max) = within_2(&image, &small);
                println!(
                    "{label}: UVs {times} x the bound away: {close:.5} within 2/255, largest {max}"
                );
                if times == 1.0 {
                    assert!(close == 1.0, "{label}: {close}, largest {max}");
                } else if times == 16.0 {
                    assert!(close < 0.999, "{label}: {close}, largest {max}");
                }
            }
        }
    }
    views.destroy();
}
