//! Strokes stick to the surface (the paper's claim, measured on the GPU's
//! images through the exact f64 correspondence, `rptam::reference::coherence`):
//! a pan of the facing plane by whole pixels at a constant tone changes no
//! point's level of detail and no tone, so frame `t` warped to frame `t + 1`
//! must be frame `t + 1`. Where the level does change (the same pan of a tilted
//! plane: every point's depth changes; a zoom) strokes fade and keep their size
//! on screen while the surface grows, and the residual is no longer 0: the
//! negative controls.
//!
//! The same on a curved mesh drawn through the view mesh (the teapot, rebuilt
//! for every camera: positions relative to the eye, UVs to per-piece origins):
//! under an orthographic pan by whole pixels no point's level or tone changes,
//! so its strokes must move with the surface too.
//!
//! And under a zoom only the level fade changes strokes: no step's residual
//! stands out from the strokes the level fade must remove (the tone fade
//! switched batches of strokes while only the level changed before the level
//! fade took its own order, `lod_order` in src/method/shading.rs).

mod common;

use glam::{DMat4, DVec2, DVec3};
use rptam::camera::Camera;
use rptam::gpu::Context;
use rptam::hatch::{Fade, HatchSettings, LodMode, Renderer};
use rptam::mesh::{Mesh, Vertex};
use rptam::plane::PlaneView;
use rptam::reference::coherence::{ink, warp, Shot, Warp};
use rptam::reference::ReferenceMesh;
use rptam::scene::{Scene, SceneSource};
use rptam::style::Preset;
use rptam::view_mesh::WorldMesh;

const W: u32 = 160;
const H: u32 = 120;

/// Frame `view` drawn by rptam (pencil preset, 64 seeds) at constant tone 0.4,
/// with its exact correspondence.
fn shot(ctx: &Context, renderer: &mut Renderer, view: &PlaneView) -> Shot {
    shot_at(ctx, renderer, view, 0.4)
}

/// [`shot`] at constant tone `tone`.
fn shot_at(ctx: &Context, renderer: &mut Renderer, view: &PlaneView, tone: f64) -> Shot {
    let (style, look) = Preset::Pencil.style(64, 1).unwrap();
    let mut settings = HatchSettings::default();
    settings.apply_look(&look);
    let settings = rptam::tone_ramp::constant_tone(&settings, tone);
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
            points.push(hit.map(|p| (p + offset, tone)));
        }
    }
    Shot {
        ink: ink(&image),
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

/// The teapot (tessellation 8, as `bench --coherence` draws it) with its world
/// mesh and f64 reference.
fn teapot() -> (Scene, WorldMesh, ReferenceMesh) {
    let scene = Scene::load(&SceneSource::Teapot { level: 8 }).unwrap();
    let world = WorldMesh::new(&scene.mesh, DMat4::IDENTITY).unwrap();
    let reference = ReferenceMesh::new(&scene.mesh, DMat4::IDENTITY).unwrap();
    (scene, world, reference)
}

/// Frame `camera` of `world` drawn by rptam through the view mesh (pencil
/// preset, 64 seeds, `lod`), lit as `bench --coherence` lights it, with its exact
/// correspondence from `reference`.
fn mesh_shot(
    ctx: &Context,
    renderer: &mut Renderer,
    (world, reference): (&WorldMesh, &ReferenceMesh),
    camera: &Camera,
    lod: LodMode,
) -> Shot {
    let (style, look) = Preset::Pencil.style(64, 1).unwrap();
    let mut settings = HatchSettings {
        light_dir: [0.2, -1.0, 1.2],
        ambient: 0.25,
        ..HatchSettings::default()
    };
    settings.apply_look(&look);
    settings.lod = lod;
    let (frame, _) = renderer
        .render_world(ctx, world, None, &style, camera, &settings)
        .unwrap();
    Shot {
        ink: ink(&frame.image),
        camera: *camera,
        offset: DVec3::ZERO,
        points: reference.surface_points(camera, &settings),
    }
}

/// An orthographic view of the teapot from its framing direction, the view
/// `2 half` units high, its eye moved `px` pixels to the right.
fn orthographic(scene: &Scene, half: f64, px: f64) -> Camera {
    let target = scene.zoom_target(f64::from(W) / f64::from(H), 0.0, 0.0);
    let (centre, radius) = scene.bounding_sphere();
    let eye = centre + target.dir * 3.0 * radius;
    let still = Camera::orthographic(eye, -target.dir, DVec3::Z, half, 0.0, 6.0 * radius, W, H);
    let right = DVec3::from_array(still.view_to_world([1.0, 0.0, 0.0]));
    let shift = right * px * 2.0 * half / f64::from(H);
    Camera::orthographic(
        eye + shift,
        -target.dir,
        DVec3::Z,
        half,
        0.0,
        6.0 * radius,
        W,
        H,
    )
}

/// The warped residual of the teapot from `a` to `b`.
fn mesh_step(
    ctx: &Context,
    renderer: &mut Renderer,
    meshes: (&WorldMesh, &ReferenceMesh),
    (a, b): (&Camera, &Camera),
    lod: LodMode,
) -> Warp {
    let from = mesh_shot(ctx, renderer, meshes, a, lod);
    let to = mesh_shot(ctx, renderer, meshes, b, lod);
    warp(&from, &to).unwrap()
}

/// A curved mesh drawn through the view mesh (rebuilt for every camera: its
/// positions are relative to the eye, its UVs to per-piece origins), panned
/// under an orthographic camera by whole pixels: no point's level of detail or
/// tone changes (the pixel footprint and the direction to the eye are the
/// same), so the strokes must move with the surface exactly, as on the plane.
/// Negative controls: the first frame's image left in place slides; an
/// orthographic zoom by 1/32 octave changes every level.
#[test]
fn mesh_strokes_stick_under_an_orthographic_pan() {
    let ctx = common::validated_context();
    let mut renderer = Renderer::new(&ctx, W, H).unwrap();
    let (scene, world, reference) = teapot();
    let meshes = (&world, &reference);
    let half = 0.55 * scene.bounding_sphere().1;
    let still = orthographic(&scene, half, 0.0);
    // Measured 1e-6 to 3e-6 of ink against 0.39 unrelated (lavapipe, Mesa
    // 22.3.6): a few pixels one 8-bit step apart. By 1 pixel the derivatives'
    // 2x2 quads fall on other surface points, by 2 on the same: the same result,
    // as an orthographic camera maps each triangle's UVs affinely.
    for lod in [LodMode::Analytic, LodMode::Derivatives] {
        for px in [1.0, 2.0] {
            let pan = mesh_step(
                &ctx,
                &mut renderer,
                meshes,
                (&still, &orthographic(&scene, half, px)),
                lod,
            );
            assert!(pan.pixels > 3000, "{lod:?} {px} px: {pan:?}");
            assert!(pan.unrelated > 0.1, "{lod:?} {px} px: {pan:?}");
            assert!(pan.coherence() < 1e-4, "{lod:?} {px} px: {pan:?}");
        }
    }
    // Negative control: strokes that stayed where they were on screen (the
    // first frame's image with the panned frame's correspondence) slide:
    // measured 0.49.
    let panned = orthographic(&scene, half, 2.0);
    let from = mesh_shot(&ctx, &mut renderer, meshes, &still, LodMode::Analytic);
    let to = mesh_shot(&ctx, &mut renderer, meshes, &panned, LodMode::Analytic);
    let stuck = warp(
        &from,
        &Shot {
            ink: from.ink.clone(),
            ..to
        },
    )
    .unwrap();
    assert!(stuck.coherence() > 0.3, "{stuck:?}");
    // Measured 0.17: the levels change, strokes fade.
    let zoom = mesh_step(
        &ctx,
        &mut renderer,
        meshes,
        (
            &still,
            &orthographic(&scene, half * (-1.0f64 / 32.0).exp2(), 0.0),
        ),
        LodMode::Analytic,
    );
    assert!(zoom.coherence() > 0.02, "{zoom:?}");
    renderer.destroy(&ctx);
    common::assert_validation_clean(&ctx);
}

/// A square of side 512 in z = 0 facing +z, its UVs its x and y.
fn square() -> Mesh {
    let corner = |x: f32, y: f32| Vertex {
        position: [x, y, 0.0],
        normal: [0.0, 0.0, 1.0],
        uv: [x, y],
        tangent_u: [1.0, 0.0, 0.0],
        tangent_v: [0.0, 1.0, 0.0],
        ..Default::default()
    };
    Mesh {
        vertices: vec![
            corner(-256.0, -256.0),
            corner(256.0, -256.0),
            corner(256.0, 256.0),
            corner(-256.0, 256.0),
        ],
        indices: vec![0, 1, 2, 0, 2, 3],
    }
}

/// The square seen head-on by an orthographic camera at nesting level `level`
/// everywhere (the pencil preset's F: `2 half / H = F 2^level` UV per pixel).
fn square_camera(style: &rptam::style::Style, level: f64) -> Camera {
    let half = style.density * f64::from(H) * level.exp2() / 2.0;
    Camera::orthographic(
        DVec3::new(0.37, 0.21, 2.0),
        DVec3::NEG_Z,
        DVec3::Y,
        half,
        0.0,
        4.0,
        W,
        H,
    )
}

/// Strokes neither pop nor jump where the level crosses an integer: at nesting
/// level `n` the surviving strokes are the next level's seeds with their IDs one
/// lower (docs/method.md section 4, step 5), and a fade ordered by the ID alone moved
/// each one to the next tone window there. Under an orthographic camera every
/// pixel has the same level, so the whole image crosses at once: the step across
/// a whole level must change the image as little as the same step within the
/// octave. Measured (lavapipe, Mesa 22.3.6), a 2e-4-octave step: across levels
/// 0, 1 and 5 0.0007 to 0.0014 of ink, within the octave 0.0007 to 0.0016; with
/// the fade ordered by the ID alone (before `tone_rank`) 0.012 to 0.021 across.
/// Negative control: the same step with the tone one seed's fade window higher
/// (one more stroke per seed tile) reads as a pop, 0.016 to 0.020.
#[test]
fn whole_levels_do_not_pop() {
    let ctx = common::validated_context();
    let mut renderer = Renderer::new(&ctx, W, H).unwrap();
    let (style, look) = Preset::Pencil.style(64, 1).unwrap();
    let mesh = square();
    let world = WorldMesh::new(&mesh, DMat4::IDENTITY).unwrap();
    let reference = ReferenceMesh::new(&mesh, DMat4::IDENTITY).unwrap();
    let eps = 1e-4;
    for fade in [Fade::Sequential, Fade::Interleaved] {
        for tone in [0.2, 0.45] {
            let mut base = HatchSettings::default();
            base.apply_look(&look);
            let settings = |tone: f64| HatchSettings {
                tone_fade: fade,
                lod_fade: fade,
                ..rptam::tone_ramp::constant_tone(&base, tone)
            };
            let shot = |renderer: &mut Renderer, tone: f64, level: f64| {
                let camera = square_camera(&style, level);
                let settings = settings(tone);
                let (frame, _) = renderer
                    .render_world(&ctx, &world, None, &style, &camera, &settings)
                    .unwrap();
                Shot {
                    ink: ink(&frame.image),
                    camera,
                    offset: DVec3::ZERO,
                    points: reference.surface_points(&camera, &settings),
                }
            };
            let step = |renderer: &mut Renderer, level: f64, tones: (f64, f64)| {
                let a = shot(renderer, tones.0, level - eps);
                let b = shot(renderer, tones.1, level + eps);
                warp(&a, &b).unwrap()
            };
            let within = step(&mut renderer, 0.5, (tone, tone));
            assert!(within.pixels > (W * H / 2) as usize, "{within:?}");
            for level in [0.0, 1.0, 5.0] {
                let across = step(&mut renderer, level, (tone, tone));
                assert!(
                    across.residual < 2.0 * within.residual + 5e-4,
                    "{fade:?} tone {tone} level {level}: {across:?} against {within:?}"
                );
            }
            let popped = step(&mut renderer, 0.5, (tone, tone + 1.0 / 65.0));
            assert!(
                popped.residual > 5.0 * within.residual,
                "{fade:?} tone {tone}: {popped:?} against {within:?}"
            );
        }
    }
    renderer.destroy(&ctx);
    common::assert_validation_clean(&ctx);
}

/// Under a zoom the level fade removes strokes, and the tone fade switches none
/// while only the level changes: the facing plane at constant tones 0.15 and
/// 0.25, zoomed by 1/32 octave from 8 level fractions over an octave, each
/// step's motion coherence (both frames low-passed, as `bench --coherence`
/// does) stays at most 0.12 (measured 0.044 to 0.086, lavapipe, Mesa 22.3.6).
/// With the level fade ordered by the tone rank itself (before `lod_order`) the
/// calibration swung the drive over the octave and the tone fade switched whole
/// batches of strokes at some level fractions: 0.216, 0.179 and 0.125 at three
/// of these steps (the rest 0.040 to 0.097). Control: every step changes the
/// image (at least 0.02; the strokes the level fade must remove).
#[test]
fn zoom_changes_only_what_the_level_fade_removes() {
    let ctx = common::validated_context();
    let mut renderer = Renderer::new(&ctx, W, H).unwrap();
    let facing = PlaneView::default();
    for tone in [0.15, 0.25] {
        for k in 0..8 {
            let view = PlaneView {
                distance: facing.distance * (f64::from(k) / 8.0).exp2(),
                ..facing
            };
            let next = PlaneView {
                distance: view.distance * (-1.0f64 / 32.0).exp2(),
                ..view
            };
            let a = shot_at(&ctx, &mut renderer, &view, tone).smoothed();
            let b = shot_at(&ctx, &mut renderer, &next, tone).smoothed();
            let w = warp(&a, &b).unwrap();
            assert!(
                w.pixels > (W * H / 2) as usize,
                "tone {tone}, step {k}: {w:?}"
            );
            assert!(
                (0.02..=0.12).contains(&w.coherence()),
                "tone {tone}, step {k}: coherence {:.4} ({w:?})",
                w.coherence()
            );
        }
    }
    renderer.destroy(&ctx);
    common::assert_validation_clean(&ctx);
}
