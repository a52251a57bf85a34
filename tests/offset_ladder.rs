//! The offset ladder (issue 23 item 1): the Duck placed far from the origin by an
//! extra root node (a translation of 1e4 to 1e12, the x, y and z offsets
//! (o, o/2, -o/4) in the file's axes) renders as at the origin, seen from the same
//! view relative to the model: at the framing view and at zoom 2^32, at least
//! 99.9% of the pixels within 2/255 of the origin model's image, and the f64
//! reference agrees with the GPU there. Node transforms are read from the JSON's
//! doubles and composed with double-double translations; the model frame's origin
//! is the first mesh node's translation (`rptam::model::Model::origin`), so the
//! vertices stay near zero.
//!
//! The negative control applies the offset in f32 (positions rounded to f32 in the
//! file's world, as the loader did before): at 6.4e6 the spacing of f32 is 0.5
//! units, the Duck is 1.6 units across, and the check fails.

mod common;

use glam::DVec3;
use rptam::gpu::Context;
use rptam::hatch::{HatchSettings, Renderer};
use rptam::material::GpuBaseColor;
use rptam::reference::ReferenceMesh;
use rptam::scene::{Scene, SceneSource};
use rptam::style::Style;
use rptam::view_mesh::WorldMesh;

const W: u32 = 160;
const H: u32 = 120;
/// The zoom of the close view, in octaves.
const CLOSE: f64 = 32.0;

/// The Duck under an extra root node translated by `(o, o/2, -o/4)`
/// ([`common::duck_offset_gltf`]).
fn duck_at(offset: f64, spacing: Option<f64>) -> Scene {
    Scene::load(&SceneSource::Gltf {
        path: common::duck_offset_gltf("offset_ladder", offset, spacing),
        options: Default::default(),
    })
    .unwrap()
}

/// The scene with its positions rounded to f32 in the file's world (the offset
/// applied in f32), moved back to the scene frame in f64 (exactly: f32 values and
/// the offset are doubles, and near each other).
fn offset_in_f32(scene: &Scene) -> Scene {
    let origin = DVec3::from_array(scene.origin);
    let positions = scene
        .positions
        .iter()
        .map(|&p| (p + origin).as_vec3().as_dvec3() - origin)
        .collect();
    Scene {
        positions,
        ..scene.clone()
    }
}

struct Views {
    ctx: Context,
    renderer: Renderer,
    style: Style,
    settings: HatchSettings,
}

impl Views {
    fn new() -> Self {
        let ctx = common::validated_context();
        let renderer = Renderer::new(&ctx, W, H).unwrap();
        Self {
            ctx,
            renderer,
            style: Style::cross_hatch(16, 4, 3).unwrap(),
            // The tool's lighting of models.
            settings: HatchSettings {
                light_dir: [0.2, -1.0, 1.2],
                ambient: 0.25,
                base_color: [1.0; 3],
                ..HatchSettings::default()
            },
        }
    }

    /// The GPU image of `scene` at `zoom` octaves towards the framing view's
    /// target, and the f64 reference's comparison with it.
    fn render(
        &mut self,
        scene: &Scene,
        zoom: f64,
        label: &str,
    ) -> (image::RgbaImage, rptam::reference::Comparison) {
        let camera = scene
            .zoom_target(f64::from(W) / f64::from(H), 0.0, 0.0)
            .camera(W, H, zoom);
        let world = WorldMesh::of_scene(scene).unwrap();
        let material = scene
            .textures
            .as_ref()
            .map(|t| GpuBaseColor::new(&self.ctx, t, "base colour").unwrap());
        // SAFETY: the renderer waits for its frame, the last use.
        let material = unsafe { rptam::gpu::Scoped::new(&self.ctx, material) };
        let (frame, _) = self
            .renderer
            .render_world(
                &self.ctx,
                &world,
                material.as_ref().map(GpuBaseColor::io),
                &self.style,
                &camera,
                &self.settings,
            )
            .unwrap();
        let reference = ReferenceMesh::of_scene(scene)
            .unwrap()
            .with_sub_pixel_bits(self.ctx.info().limits.sub_pixel_precision_bits)
            .render(
                &self.style,
                self.renderer.stroke_textures(),
                &self.settings,
                &camera,
            );
        let cmp = common::compare_with_reference("offset_ladder", label, &frame.image, &reference);
        (frame.image, cmp)
    }
}

/// The fraction of pixels of `a` within 2/255 of `b`'s.
fn within_2(a: &image::RgbaImage, b: &image::RgbaImage) -> f64 {
    let close = a
        .pixels()
        .zip(b.pixels())
        .filter(|(p, q)| p.0[0].abs_diff(q.0[0]) <= 2)
        .count();
    close as f64 / f64::from(W * H)
}

/// Renders the Duck at `offset` and at the origin at the framing view and at zoom
/// 2^32, and checks the images against each other and the reference.
fn check_offset(offset: f64) {
    let mut views = Views::new();
    let (origin, far) = (duck_at(0.0, None), duck_at(offset, None));
    assert!(
        DVec3::from_array(far.origin).distance(DVec3::new(offset, 0.25 * offset, 0.5 * offset))
            <= offset * 1e-15,
        "{:?}",
        far.origin
    );
    for zoom in [0.0, CLOSE] {
        let label = format!("duck {offset:e} 2^{zoom}");
        let (expected, cmp0) = views.render(&origin, zoom, &format!("duck 0 2^{zoom}"));
        let (image, cmp) = views.render(&far, zoom, &label);
        let same = within_2(&image, &expected);
        println!("{label}: {same} within 2/255 of the origin's; reference {cmp:?}");
        assert!(same >= 0.999, "{label}: {same} within 2/255");
        assert!(common::within_tolerance(&cmp), "{label}: reference {cmp:?}");
        assert!(common::within_tolerance(&cmp0), "origin 2^{zoom}: {cmp0:?}");
        // The model is in view: the framing view shows the Duck, the close one
        // fills the image with its surface.
        let least = if zoom == 0.0 { W * H / 10 } else { W * H / 2 };
        assert!(
            cmp.pixels >= least as usize,
            "{label}: {} pixels",
            cmp.pixels
        );
    }
    common::assert_validation_clean(&views.ctx);
    views.renderer.destroy(&views.ctx);
}

#[test]
fn duck_at_1e4_renders_as_at_the_origin() {
    check_offset(1e4);
}

#[test]
fn duck_at_6_4e6_renders_as_at_the_origin() {
    check_offset(6.4e6);
}

#[test]
fn duck_at_1e8_renders_as_at_the_origin() {
    check_offset(1e8);
}

#[test]
fn duck_at_1e12_renders_as_at_the_origin() {
    check_offset(1e12);
}

/// Two Ducks 1.5 units apart under a root at 1e12 (f64 spacing there: 1.2e-4):
/// their relative placement is kept exactly (double-double translations), so the
/// pair renders as at the origin.
#[test]
fn two_ducks_at_1e12_keep_their_spacing() {
    let mut views = Views::new();
    let (origin, far) = (duck_at(0.0, Some(150.0)), duck_at(1e12, Some(150.0)));
    let (expected, _) = views.render(&origin, 0.0, "two ducks 0");
    let (image, cmp) = views.render(&far, 0.0, "two ducks 1e12");
    let same = within_2(&image, &expected);
    println!("two ducks at 1e12: {same} within 2/255; reference {cmp:?}");
    assert!(same >= 0.999, "{same}");
    assert!(common::within_tolerance(&cmp), "{cmp:?}");
    common::assert_validation_clean(&views.ctx);
    views.renderer.destroy(&views.ctx);
}

/// Negative control: with the offset applied in f32 the same check fails (the
/// Duck's shape is rounded to 0.5 units at 6.4e6 and 8 units at 1e8).
#[test]
fn offset_in_f32_fails_the_check() {
    let mut views = Views::new();
    let origin = duck_at(0.0, None);
    let (expected, _) = views.render(&origin, 0.0, "f32 control origin");
    for offset in [6.4e6, 1e8] {
        let broken = offset_in_f32(&duck_at(offset, None));
        let (image, _) = views.render(&broken, 0.0, &format!("f32 control {offset:e}"));
        let same = within_2(&image, &expected);
        println!("offset {offset:e} applied in f32: {same} within 2/255");
        assert!(same < 0.99, "{offset:e}: {same}");
    }
    common::assert_validation_clean(&views.ctx);
    views.renderer.destroy(&views.ctx);
}
