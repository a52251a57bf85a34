//! The depth pre-pass when it pays (issue 24, item 5): a camera-relative frame
//! carries an estimate of its overdraw, and the hatcher runs the pre-pass only
//! where the hidden fragments it saves cost more than drawing the geometry again.
//! The image is the same either way, bit for bit: a coarse torus (few triangles,
//! its far half hidden) takes the pre-pass and equals the frame drawn without it;
//! a dense one (many triangles over the same pixels) skips it and equals the frame
//! drawn with it.

mod common;

use glam::DMat4;
use rptam::hatch::{HatchSettings, Renderer};
use rptam::reference::max_difference;
use rptam::scene::Scene;
use rptam::style::Style;
use rptam::view_mesh::WorldMesh;

const W: u32 = 160;
const H: u32 = 120;

fn torus_scene(level: u32) -> Scene {
    Scene::from_mesh(rptam::model::torus::torus(level).unwrap(), [0.9; 3])
}

/// Renders the torus at `level` through the camera-relative path as the hatcher
/// decides, and with the decision forced the other way; returns whether the
/// pre-pass ran in the decided frame, after checking both images are identical.
fn decided_and_forced(level: u32) -> bool {
    let ctx = common::validated_context();
    let mut renderer = Renderer::new(&ctx, W, H).unwrap();
    let style = Style::cross_hatch(16, 4, 1).unwrap();
    let scene = torus_scene(level);
    let world = WorldMesh::new(&scene.mesh, DMat4::IDENTITY).unwrap();
    let camera = scene.camera(W, H, 0.0, 0.3, 0.5);
    let settings = HatchSettings {
        light_dir: [0.2, -1.0, 1.2],
        ambient: 0.25,
        ..HatchSettings::default()
    };
    let view = world.view_mesh(&camera, &style, settings.level_limit);
    let o = view.overdraw;
    assert!(
        o.triangles > 0 && o.fragments > o.covered && o.covered > 0.1 * f64::from(W * H),
        "the torus covers part of the view, some of it twice: {o:?}"
    );
    let draw = renderer.upload_view(&ctx, &view, None).unwrap();
    let decided = renderer
        .render(&ctx, &draw, &style, &view.camera, &settings)
        .unwrap();
    // Forced: without an estimate the settings decide (on), and off is off.
    let forced = if decided.depth_prepass {
        let off = HatchSettings {
            depth_prepass: false,
            ..settings
        };
        renderer.render(&ctx, &draw, &style, &view.camera, &off)
    } else {
        let mut on = draw;
        on.mesh.overdraw = None;
        renderer.render(&ctx, &on, &style, &view.camera, &settings)
    }
    .unwrap();
    assert_ne!(forced.depth_prepass, decided.depth_prepass);
    let diff = max_difference(&decided.image, &forced.image);
    assert_eq!(diff, 0, "level {level}: max difference {diff}/255");
    let ink = decided.image.pixels().filter(|p| p.0[0] < 230).count();
    assert!(ink > 100, "the view must show strokes ({ink})");
    common::assert_validation_clean(&ctx);
    renderer.destroy(&ctx);
    decided.depth_prepass
}

#[test]
fn coarse_torus_takes_the_prepass() {
    assert!(decided_and_forced(2), "256 triangles: the pre-pass pays");
}

#[test]
fn dense_torus_skips_the_prepass() {
    assert!(
        !decided_and_forced(32),
        "65k triangles: the pre-pass does not pay"
    );
}
