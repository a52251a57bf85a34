//! The depth pre-pass when it pays (issue 24, item 5): a camera-relative frame
//! carries an estimate of its overdraw, and the hatcher runs the pre-pass only
//! where the hidden fragments it saves cost more than drawing the geometry again.
//! The image is the same either way, bit for bit: a coarse torus (few triangles,
//! its far half hidden) takes the pre-pass and equals the frame drawn without it;
//! a dense one (many triangles over the same pixels) skips it and equals the frame
//! drawn with it.
//!
//! The view mesh at scale (issue 24, item 3): a renderer draws the view mesh it
//! has again while its key (world mesh, camera, style, level limit) is the same,
//! with the same image as a view mesh built for every frame.

mod common;

use glam::DMat4;
use rptam::hatch::{HatchSettings, Renderer};
use rptam::reference::max_difference;
use rptam::scene::mesh::GpuMesh;
use rptam::scene::Scene;
use rptam::style::Style;
use rptam::view_mesh::WorldMesh;

const W: u32 = 160;
const H: u32 = 120;

fn torus_scene(level: u32) -> Scene {
    Scene::from_mesh(rptam::model::torus::torus(level).unwrap(), [0.9; 3])
}

/// The torus scenes' light: a key light from above and ambient 0.25.
fn lit() -> HatchSettings {
    HatchSettings {
        light_dir: [0.2, -1.0, 1.2],
        ambient: 0.25,
        ..HatchSettings::default()
    }
}

/// Two renderers at W x H: one that reuses or rewrites the view mesh it holds,
/// and one that builds and uploads it in every frame (`set_view_reuse(false)`).
fn reusing_and_rebuilding(ctx: &rptam::gpu::Context) -> (Renderer, Renderer) {
    let reusing = Renderer::new(ctx, W, H).unwrap();
    let mut rebuilding = Renderer::new(ctx, W, H).unwrap();
    rebuilding.set_view_reuse(false);
    (reusing, rebuilding)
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
    let settings = lit();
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

/// `copies` copies of a square of side 2 in the plane z = 0 (two triangles, drawn
/// in index order), copy `k` lifted by `k * step` towards the viewer of the
/// framing view (which looks down on z = 0 from above).
fn stacked_squares(copies: u32, step: f32) -> Scene {
    let mut mesh = rptam::scene::mesh::Mesh {
        vertices: Vec::new(),
        indices: Vec::new(),
    };
    for k in 0..copies {
        let z = k as f32 * step;
        let base = mesh.vertices.len() as u32;
        for (x, y) in [(-1.0f32, -1.0f32), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)] {
            mesh.vertices.push(rptam::scene::mesh::Vertex {
                position: [x, y, z],
                normal: [0.0, 0.0, 1.0],
                uv: [x, y],
                tangent_u: [1.0, 0.0, 0.0],
                tangent_v: [0.0, 1.0, 0.0],
                ..Default::default()
            });
        }
        mesh.indices.extend([0, 1, 2, 0, 2, 3].map(|i| base + i));
    }
    Scene::from_mesh(mesh, [0.9; 3])
}

/// Renders `scene` with the pre-pass forced on or off, through the
/// camera-relative path (`view_mesh`, which draws the triangles in the order of
/// its BVH) or as the scene's own mesh (in index order); returns the image and
/// the fragments the hatching shaded (counted by a precise occlusion query: those
/// passing the depth test, which runs before the hatching shader).
fn shaded(scene: &Scene, prepass: bool, view_mesh: bool) -> (image::RgbaImage, u64) {
    let ctx = common::validated_context();
    assert!(
        ctx.info().precise_occlusion,
        "the test device must count fragments (occlusionQueryPrecise)"
    );
    let mut renderer = Renderer::new(&ctx, W, H).unwrap();
    let style = Style::cross_hatch(16, 4, 1).unwrap();
    let camera = scene.camera(W, H, 0.0, 0.0, 0.0);
    let settings = HatchSettings {
        depth_prepass: prepass,
        ..HatchSettings::default()
    };
    // SAFETY: every submission that uses it is waited for (the renderer waits).
    let own = unsafe {
        rptam::gpu::Scoped::new(&ctx, GpuMesh::new(&ctx, &scene.mesh, "squares").unwrap())
    };
    let frame = if view_mesh {
        let world = WorldMesh::new(&scene.mesh, DMat4::IDENTITY).unwrap();
        let view = world.view_mesh(&camera, &style, settings.level_limit);
        let mut draw = renderer.upload_view(&ctx, &view, None).unwrap();
        // Without an overdraw estimate the settings decide.
        draw.mesh.overdraw = None;
        renderer.render(&ctx, &draw, &style, &view.camera, &settings)
    } else {
        let draw = common::draw(own.io(), [0.0, 0.0]);
        renderer.render(&ctx, &draw, &style, &camera, &settings)
    }
    .unwrap();
    assert_eq!(frame.depth_prepass, prepass);
    common::assert_validation_clean(&ctx);
    drop(own);
    renderer.destroy(&ctx);
    (frame.image, frame.fragments_shaded.unwrap())
}

/// Coincident triangles (issue 27, item 7): the pre-pass writes depth two steps
/// behind the surface and the hatching tests LESS, so at each pixel the first of
/// any number of coincident copies is shaded and the others fail the depth test
/// before shading. Counted, not timed: 200 coincident copies of a square shade
/// exactly as many fragments as one copy (with a pre-pass writing the surface's
/// own depth and an EQUAL test, as before the fix, they shaded 200 times as many),
/// and the image is the same. Both draw paths.
#[test]
fn coincident_copies_shade_each_pixel_once() {
    for view_mesh in [true, false] {
        let (one_image, one) = shaded(&stacked_squares(1, 0.0), true, view_mesh);
        assert!(
            one > 1000 && one <= u64::from(W * H),
            "one square covers part of the view: {one} fragments"
        );
        let (many_image, many) = shaded(&stacked_squares(200, 0.0), true, view_mesh);
        assert_eq!(many, one, "200 coincident copies shade what one does");
        assert_eq!(max_difference(&many_image, &one_image), 0);
    }
}

/// The negative control: the counter counts every fragment shaded, hidden ones
/// included. 50 copies stacked towards the viewer, drawn far to near (the
/// scene's own mesh, in index order), each pass the depth test over the last:
/// without the pre-pass they shade over 25 times (31 on lavapipe: the copies
/// shift on screen) what the pre-pass lets through
/// (the nearest copy alone), for the same image.
#[test]
fn stacked_copies_without_prepass_shade_every_copy() {
    let scene = stacked_squares(50, 0.01);
    let (with_image, with) = shaded(&scene, true, false);
    let (without_image, without) = shaded(&scene, false, false);
    assert!(
        with > 1000 && with <= u64::from(W * H),
        "the pre-pass shades each pixel once: {with}"
    );
    assert!(
        without > 25 * with,
        "without the pre-pass every copy is shaded: {without} vs {with}"
    );
    assert_eq!(max_difference(&with_image, &without_image), 0);
}

/// A still camera draws the view mesh the renderer has (counted: one build for
/// two frames) and gives the image of a rebuild forced for every frame, bit for
/// bit. The negative controls: a moved camera, another pose (a new world mesh,
/// here turned a little) and an upload of another view mesh each build again, and
/// their images differ from the still one's (so drawing the old mesh there would
/// show); each equals the forced rebuild's.
#[test]
fn still_camera_reuses_the_view_mesh_exactly() {
    let ctx = common::validated_context();
    let (mut reusing, mut rebuilding) = reusing_and_rebuilding(&ctx);
    let style = Style::cross_hatch(16, 4, 1).unwrap();
    let scene = torus_scene(8);
    let world = WorldMesh::new(&scene.mesh, DMat4::IDENTITY).unwrap();
    let posed = WorldMesh::new(&scene.mesh, DMat4::from_rotation_y(0.05)).unwrap();
    let camera = scene.camera(W, H, 0.0, 0.3, 0.5);
    let moved = scene.camera(W, H, 0.1, 0.32, 0.5);
    let settings = lit();
    let frame = |r: &mut Renderer, world: &WorldMesh, camera| {
        r.render_world(&ctx, world, None, &style, camera, &settings)
            .unwrap()
            .0
            .image
    };
    let first = frame(&mut reusing, &world, &camera);
    let again = frame(&mut reusing, &world, &camera);
    assert_eq!(
        reusing.view_builds(),
        1,
        "the still frame drew the mesh it had"
    );
    let forced = frame(&mut rebuilding, &world, &camera);
    let forced_again = frame(&mut rebuilding, &world, &camera);
    assert_eq!(
        rebuilding.view_builds(),
        2,
        "reuse off: built for each frame"
    );
    assert_eq!(max_difference(&first, &forced), 0);
    assert_eq!(max_difference(&again, &forced_again), 0);
    assert_eq!(max_difference(&again, &forced), 0);
    let ink = first.pixels().filter(|p| p.0[0] < 230).count();
    assert!(ink > 100, "the view must show strokes ({ink})");
    // A view mesh made again: built, or its positions rewritten (the model's
    // layout; `moving_camera_rewrites_positions_exactly`).
    let made = |r: &Renderer| r.view_builds() + r.view_moves();
    for (k, (other, view)) in [(&world, &moved), (&posed, &camera)]
        .into_iter()
        .enumerate()
    {
        let builds = made(&reusing);
        let image = frame(&mut reusing, other, view);
        assert_eq!(made(&reusing), builds + 1, "case {k}: made again");
        let rebuilt = frame(&mut rebuilding, other, view);
        assert_eq!(max_difference(&image, &rebuilt), 0, "case {k}");
        assert!(
            max_difference(&image, &first) > 0,
            "case {k}: another image"
        );
        // Back to the still view: built again, the still image.
        assert_eq!(
            max_difference(&frame(&mut reusing, &world, &camera), &first),
            0
        );
        assert_eq!(made(&reusing), builds + 2, "case {k}: back");
    }
    // Another view mesh uploaded into the renderer's buffers: made again.
    let builds = made(&reusing);
    let other = posed.view_mesh(&moved, &style, settings.level_limit);
    reusing.upload_view(&ctx, &other, None).unwrap();
    assert_eq!(
        max_difference(&frame(&mut reusing, &world, &camera), &first),
        0
    );
    assert_eq!(made(&reusing), builds + 1, "made after another upload");
    common::assert_validation_clean(&ctx);
    reusing.destroy(&ctx);
    rebuilding.destroy(&ctx);
}

/// A moving camera: the renderer writes only the positions, pieces and indices
/// of the view mesh it holds (the same layout, `WorldMesh::moved_view`), and
/// every frame equals a full rebuild byte for byte (`set_view_reuse(false)`),
/// with the same pre-pass decision and counts: an orbit with a zoom that sees
/// the whole torus unclipped, then a close orbit that clips and culls (some
/// clusters tested triangle by triangle, the others decided by their spheres).
/// The negative controls: another pose (a new world mesh: its layout is not
/// the one held) builds, and the frames differ (the camera moved).
#[test]
fn moving_camera_writes_its_changes_exactly() {
    let ctx = common::validated_context();
    let (mut moving, mut rebuilding) = reusing_and_rebuilding(&ctx);
    let style = Style::cross_hatch(16, 4, 1).unwrap();
    let scene = torus_scene(16);
    let world = WorldMesh::new(&scene.mesh, DMat4::IDENTITY).unwrap();
    let posed = WorldMesh::new(&scene.mesh, DMat4::from_rotation_y(0.05)).unwrap();
    let settings = lit();
    let frame = |r: &mut Renderer, world: &WorldMesh, camera: &rptam::camera::Camera| {
        let (frame, counts) = r
            .render_world(&ctx, world, None, &style, camera, &settings)
            .unwrap();
        (frame.image, frame.depth_prepass, counts)
    };
    // Four frames of an orbit with a zoom: 2 degrees and 1/8 octave a frame;
    // `whole`: frames whose clusters were all decided by their spheres (their
    // indices, the same in each, not written again).
    let (mut images, mut whole) = (Vec::new(), 0);
    for k in 0..4 {
        let step = f64::from(k);
        let camera = scene.camera(W, H, step / 8.0, 0.3 + (2.0 * step).to_radians(), 0.5);
        let got = frame(&mut moving, &world, &camera);
        let want = frame(&mut rebuilding, &world, &camera);
        assert_eq!(max_difference(&got.0, &want.0), 0, "frame {k}");
        assert_eq!(
            (got.1, got.2),
            (want.1, want.2),
            "frame {k}: pre-pass, counts"
        );
        assert_eq!(got.2.clipped, 0, "frame {k}: the whole torus in view");
        whole += usize::from(got.2.sphere_clusters == world.cluster_count());
        images.push(got.0);
    }
    assert_eq!(
        (moving.view_builds(), moving.view_moves()),
        (1, 3),
        "the first frame built, the others were written"
    );
    assert_eq!(rebuilding.view_moves(), 0, "reuse off: no rewrites");
    assert_eq!(whole, 4, "every orbit frame whole");
    assert!(
        max_difference(&images[0], &images[3]) > 0,
        "the camera moved the image"
    );
    let ink = images[3].pixels().filter(|p| p.0[0] < 230).count();
    assert!(ink > 100, "the view must show strokes ({ink})");
    // A close orbit (clipped, cut and culled): written into the same layout
    // (the first frame may build, to grow the buffers for its pieces).
    let mut close = Vec::new();
    for k in 0..3 {
        let step = f64::from(k);
        let camera = scene.camera(W, H, 2.0 + step / 8.0, 0.4 + (2.0 * step).to_radians(), 0.5);
        let moves = moving.view_moves();
        let got = frame(&mut moving, &world, &camera);
        let want = frame(&mut rebuilding, &world, &camera);
        assert_eq!(max_difference(&got.0, &want.0), 0, "close {k}");
        assert_eq!((got.1, got.2), (want.1, want.2), "close {k}");
        assert_eq!(
            moving.view_moves(),
            moves + u64::from(k > 0),
            "close {k}: written"
        );
        let c = got.2;
        assert!(
            c.clipped > 0 && c.visible < c.triangles + c.clipped,
            "close {k}: {c:?}"
        );
        assert!(
            c.tested_clusters > 0 && c.sphere_clusters > 0,
            "close {k}: {c:?}"
        );
        close.push(got.0);
    }
    assert!(
        max_difference(&close[0], &close[2]) > 0,
        "the close camera moved"
    );
    assert_eq!(
        moving.view_builds(),
        2,
        "the first frame and the first close one built"
    );
    // Another pose: another layout, built.
    let orbit = scene.camera(W, H, 0.5, 0.4, 0.5);
    let (builds, moves) = (moving.view_builds(), moving.view_moves());
    let got = frame(&mut moving, &posed, &orbit);
    let want = frame(&mut rebuilding, &posed, &orbit);
    assert_eq!(max_difference(&got.0, &want.0), 0, "posed");
    assert_eq!(
        (moving.view_builds(), moving.view_moves()),
        (builds + 1, moves),
        "posed: built"
    );
    common::assert_validation_clean(&ctx);
    moving.destroy(&ctx);
    rebuilding.destroy(&ctx);
}

/// An orbit, a close orbit and the orbit again (the indices written at the
/// close frames, then not written where both views are whole; the orbit
/// anchored, the closest frames relative to the eye, and a close frame
/// again): every frame
/// equals a full rebuild byte for byte, the first frame and the first close
/// one built (its pieces grow the buffers), the others written.
#[test]
fn orbit_close_orbit_writes_exactly() {
    let ctx = common::validated_context();
    let (mut moving, mut rebuilding) = reusing_and_rebuilding(&ctx);
    let style = Style::cross_hatch(16, 4, 1).unwrap();
    let scene = torus_scene(8);
    let world = WorldMesh::new(&scene.mesh, DMat4::IDENTITY).unwrap();
    let settings = lit();
    let (mut images, mut kinds) = (Vec::new(), Vec::new());
    for (k, zoom) in [0.0, 0.125, 2.0, 1.875, 0.25, 0.375, 2.0]
        .into_iter()
        .enumerate()
    {
        let a = 0.3 + (2.0 * k as f64).to_radians();
        let camera = scene.camera(W, H, zoom, a, 0.5);
        let (builds, moves) = (moving.view_builds(), moving.view_moves());
        let (got, counts) = moving
            .render_world(&ctx, &world, None, &style, &camera, &settings)
            .unwrap();
        let (want, want_counts) = rebuilding
            .render_world(&ctx, &world, None, &style, &camera, &settings)
            .unwrap();
        assert_eq!(max_difference(&got.image, &want.image), 0, "frame {k}");
        assert_eq!(counts, want_counts, "frame {k}");
        let whole = counts.sphere_clusters == world.cluster_count();
        assert_eq!(whole, zoom < 1.0, "frame {k}: {counts:?}");
        kinds.push((
            moving.view_builds() - builds,
            moving.view_moves() - moves,
            counts.clipped > 0,
            counts.anchored,
        ));
        images.push(got.image);
    }
    // The orbit is drawn relative to the model's anchor (its shared vertices'
    // positions not written again), the closest frames relative to the eye
    // (the bound of their f32 error there is too large), and back: the writes
    // switch between the two (frames 3 and 6) with the same bytes as a
    // rebuild.
    assert_eq!(
        kinds,
        [
            (1, 0, false, true),
            (0, 1, false, true),
            (1, 0, true, false),
            (0, 1, true, true),
            (0, 1, false, true),
            (0, 1, false, true),
            (0, 1, true, false),
        ],
        "(built, written, clipped, anchored) per frame"
    );
    assert!(
        max_difference(&images[4], &images[5]) > 0,
        "the camera moved"
    );
    common::assert_validation_clean(&ctx);
    moving.destroy(&ctx);
    rebuilding.destroy(&ctx);
}

/// What the camera-relative path holds between the frames of a close orbit
/// (clipped, cut and culled), counted: the world mesh and what the renderer
/// holds for the view mesh ([`Renderer::view_bytes`]: what it keeps of the
/// last moved view and its buffers as allocated, with their room), at most 210
/// bytes a triangle on a 65k-triangle torus 3 octaves in at the scaling
/// bench's 640x400 (197 now; 245 while triangles kept the model's vertices only
/// within 32 footprints `2^level`, with more pieces; the bound is 250).
/// The negative control: keeping the whole moved view between frames, as
/// before (its shared vertices' positions and pixel positions, 36 bytes a
/// vertex; its pieces, 100 bytes a piece vertex and 24 for its pixel position),
/// breaks it (about 226; 307 with the pieces of the smaller bound).
#[test]
fn close_orbit_bytes_are_bounded() {
    let ctx = common::validated_context();
    let (w, h) = (640, 400);
    let mut renderer = Renderer::new(&ctx, w, h).unwrap();
    let style = Style::cross_hatch(16, 4, 1).unwrap();
    let scene = torus_scene(32);
    let t = (scene.mesh.indices.len() / 3) as f64;
    let world = WorldMesh::new(&scene.mesh, DMat4::IDENTITY).unwrap();
    let (mut most, mut old): (f64, f64) = (0.0, 0.0);
    for k in 0..3 {
        let step = f64::from(k);
        let camera = scene.camera(w, h, 3.0 + step / 8.0, (2.0 * step).to_radians(), 0.0);
        let (_, _, counts) = renderer
            .prepare_world(&ctx, &world, None, &style, &camera, 12.0)
            .unwrap();
        assert!(counts.clipped > 0, "close {k}: {counts:?}");
        let held = (world.heap_bytes().total() as u64 + renderer.view_bytes()) as f64 / t;
        most = most.max(held);
        let shared = world.vertex_count();
        let pieces = world.view_mesh(&camera, &style, 12.0).mesh.vertices.len() - shared;
        old = old.max(held + (36 * shared + 124 * pieces) as f64 / t);
    }
    assert_eq!(
        renderer.view_moves(),
        2,
        "the close frames after the first written"
    );
    assert!(most <= 210.0, "{most} bytes a triangle");
    assert!(
        old > 210.0,
        "the whole moved view kept: {old} bytes a triangle"
    );
    renderer.destroy(&ctx);
}
