//! Strokes stick to the surface (the paper's claim, measured on the GPU's
//! images through the exact f64 correspondence, `rptam::reference::coherence`):
//! a pan of the facing plane by whole pixels at a constant tone changes no
//! point's level of detail and no tone, so frame `t` warped to frame `t + 1`
//! must be frame `t + 1`. Where the level does change (the same pan of a tilted
//! plane: every point's depth changes; a zoom) strokes fade and keep their size
//! on screen while the surface grows, and the residual is no longer 0: the
//! negative controls.

mod common;

use glam::DVec2;
use rptam::gpu::Context;
use rptam::hatch::{HatchSettings, Renderer};
use rptam::plane::PlaneView;
use rptam::reference::coherence::{warp, Shot, Warp};
use rptam::style::Preset;

const W: u32 = 160;
const H: u32 = 120;

/// Frame `view` drawn by rptam (pencil preset, 64 seeds) at constant tone 0.4,
/// with its exact correspondence.
fn shot(ctx: &Context, renderer: &mut Renderer, view: &PlaneView) -> Shot {
    let (style, look) = Preset::Pencil.style(64, 1).unwrap();
    let mut settings = HatchSettings::default();
    settings.apply_look(&look);
    let settings = rptam::tone_ramp::constant_tone(&settings, 0.4);
    let mesh = common::Uploaded::plane(ctx, view);
    let camera = view.camera(W, H);
    let image = renderer
        .render(ctx, &mesh.draw(), &style, &camera, &settings)
        .unwrap()
        .image;
    let rays = camera.rays();
    let offset = view.target.extend(0.0);
    let mut points = Vec::new();
    for y in 0..H {
        for x in 0..W {
            let hit = view.hit(&rays, f64::from(x), f64::from(y));
            points.push(hit.map(|p| (p + offset, 0.4)));
        }
    }
    Shot {
        ink: image
            .pixels()
            .map(|p| 1.0 - f64::from(p.0[0]) / 255.0)
            .collect(),
        camera,
        offset,
        points,
    }
}

/// The warped residual from `view` to `next`.
fn step(ctx: &Context, renderer: &mut Renderer, view: PlaneView, next: PlaneView) -> Warp {
    let (a, b) = (shot(ctx, renderer, &view), shot(ctx, renderer, &next));
    warp(&a, &b).unwrap()
}

/// `view` panned sideways by `px` pixels at its looked-at point.
fn panned(view: PlaneView, px: f64) -> PlaneView {
    let per_px = 2.0 * view.distance * (view.fov_y_deg.to_radians() * 0.5).tan() / f64::from(H);
    PlaneView {
        target: view.target + DVec2::new(px * per_px, 0.0),
        ..view
    }
}

#[test]
fn strokes_stick_to_the_surface_where_the_level_stays() {
    let ctx = common::validated_context();
    let mut renderer = Renderer::new(&ctx, W, H).unwrap();
    let facing = PlaneView::default();
    let pan = step(&ctx, &mut renderer, facing, panned(facing, 2.0));
    // Measured 4e-7 of ink (lavapipe, Mesa 22.3.6): the same strokes, moved.
    assert!(pan.pixels > (W * H / 2) as usize, "{pan:?}");
    assert!(pan.unrelated > 0.2, "{pan:?}");
    assert!(pan.coherence() < 1e-3, "{pan:?}");
    let tilted = PlaneView {
        tilt_deg: 50.0,
        ..facing
    };
    let tilted_pan = step(&ctx, &mut renderer, tilted, panned(tilted, 2.0));
    // Measured 0.044 and (below) 0.092: the levels change, strokes fade.
    assert!(tilted_pan.coherence() > 0.01, "{tilted_pan:?}");
    let zoom = step(
        &ctx,
        &mut renderer,
        facing,
        PlaneView {
            distance: facing.distance * (-1.0f64 / 32.0).exp2(),
            ..facing
        },
    );
    assert!(zoom.coherence() > 0.02, "{zoom:?}");
    renderer.destroy(&ctx);
    common::assert_validation_clean(&ctx);
}
