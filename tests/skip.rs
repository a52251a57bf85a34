//! Skipping what a frame does not need (issue 11, item 5): the layers that no
//! pixel's tone can reach, by the hatcher's conservative bound, are neither shaded
//! nor have their coverage built; a frame that nothing reaches is drawn paper white
//! by the plain pass. None of it may change a pixel: every image equals the one
//! drawn without the bound (a draw without `VertexBounds`, where every layer is
//! listed and built), within 1/255.

mod common;

use rptam::calibration::Calibration;
use rptam::camera::Camera;
use rptam::gpu::Context;
use rptam::hatch::{Frame, HatchSettings, Renderer, ShadingPath};
use rptam::mesh::GpuMesh;
use rptam::plane::PlaneView;
use rptam::reference::max_difference;
use rptam::scene::{Scene, SceneSource};
use rptam::stroke::StrokeTexture;
use rptam::style::Style;
use rptam::view_mesh::WorldMesh;

const W: u32 = 160;
const H: u32 = 120;

/// A mesh on the GPU with the camera and UV origin it is seen with.
struct Shot {
    mesh: GpuMesh,
    camera: Camera,
    uv_origin: [f64; 2],
}

impl Shot {
    fn plane(ctx: &Context) -> Self {
        let view = PlaneView {
            tilt_deg: 50.0,
            ..PlaneView::default()
        };
        Self {
            mesh: GpuMesh::new(ctx, &view.mesh(), "plane").unwrap(),
            camera: view.camera(W, H),
            uv_origin: view.uv_origin(),
        }
    }

    fn teapot(ctx: &Context) -> Self {
        let scene = Scene::load(&SceneSource::Teapot { level: 6 }).unwrap();
        Self {
            mesh: GpuMesh::new(ctx, &scene.mesh, "teapot").unwrap(),
            camera: scene.camera(W, H, 0.0, 0.0, 0.0),
            uv_origin: [0.0; 2],
        }
    }

    /// Renders with the bound (`bounded`) or without it (every layer drawn).
    fn render(
        &self,
        ctx: &Context,
        renderer: &mut Renderer,
        bounded: bool,
        style: &Style,
        settings: &HatchSettings,
    ) -> Frame {
        let io = self.mesh.io();
        let draw = common::draw(
            if bounded { io } else { io.with_bounds(None) },
            self.uv_origin,
        );
        renderer
            .render(ctx, &draw, style, &self.camera, settings)
            .unwrap()
    }

    fn destroy(self, ctx: &Context) {
        // SAFETY: every submission that used it was waited for.
        unsafe { self.mesh.destroy(ctx) };
    }
}

fn lit(ambient: f64, base: f64, path: ShadingPath) -> HatchSettings {
    HatchSettings {
        ambient,
        base_color: [base; 3],
        light_dir: [0.2, -1.0, 1.2],
        path,
        ..HatchSettings::default()
    }
}

/// On the teapot and the plane, under lights where the bound cuts layers (and
/// where it cuts none), on both shading paths: the image with layer skipping equals
/// the image without it, and the frame counts the layers it skipped.
#[test]
fn skipping_layers_changes_no_pixel() {
    let ctx = common::validated_context();
    let mut renderer = Renderer::new(&ctx, W, H).unwrap();
    let style = Style::cross_hatch(64, 4, 3).unwrap();
    let mut cut = 0;
    for shot in [Shot::teapot(&ctx), Shot::plane(&ctx)] {
        for (ambient, base) in [(0.25, 0.9), (0.7, 0.9), (0.85, 1.0), (0.0, 0.5)] {
            for path in [ShadingPath::Coverage, ShadingPath::BruteForce] {
                let settings = lit(ambient, base, path);
                let label = format!("ambient {ambient}, base {base}, {path:?}");
                let skipped = shot.render(&ctx, &mut renderer, true, &style, &settings);
                let all = shot.render(&ctx, &mut renderer, false, &style, &settings);
                assert_eq!(all.skips.layers_skipped, 0, "{label}");
                assert_eq!(all.skips.layers_shaded, 4, "{label}");
                let s = skipped.skips;
                assert_eq!(s.layers_shaded + s.layers_skipped, 4, "{label}");
                assert!(!s.paper, "{label}");
                let diff = max_difference(&skipped.image, &all.image);
                assert!(diff <= 1, "{label}: max difference {diff}/255");
                let ink = all.image.pixels().filter(|p| p.0[0] < 230).count();
                assert!(ink > 100, "{label}: the view must show strokes ({ink})");
                if s.layers_skipped > 0 {
                    cut += 1;
                }
            }
        }
        shot.destroy(&ctx);
    }
    assert!(cut >= 6, "the bound cut layers in only {cut} cases");
    common::assert_validation_clean(&ctx);
    renderer.destroy(&ctx);
}

/// Coverage is built only for the layers a frame reaches, each once: a brighter
/// frame builds fewer layers, a darker one later builds only the layers it adds,
/// and frames that reach nothing new (or an unchanged style) build nothing.
#[test]
fn coverage_is_built_only_for_reached_layers() {
    let ctx = common::validated_context();
    let mut renderer = Renderer::new(&ctx, W, H).unwrap();
    let style = Style::cross_hatch(64, 4, 5).unwrap();
    let shot = Shot::teapot(&ctx);
    let bright = lit(0.85, 1.0, ShadingPath::Coverage);
    let dark = lit(0.0, 0.6, ShadingPath::Coverage);

    let first = shot.render(&ctx, &mut renderer, true, &style, &bright);
    let shaded = first.skips.layers_shaded;
    assert!(
        (1..4).contains(&shaded),
        "the bright light reaches some layers, not all ({shaded})"
    );
    assert!(first.coverage_rebuilt);
    assert_eq!(first.skips.coverage_layers_built, shaded);
    assert_eq!(renderer.coverage_layers(), (1 << shaded) - 1);
    assert_eq!(renderer.coverage_builds(), 1);
    let again = shot.render(&ctx, &mut renderer, true, &style, &bright);
    assert!(!again.coverage_rebuilt && again.timings.coverage_build_ms.is_none());
    assert_eq!(again.skips.coverage_layers_built, 0);

    let darker = shot.render(&ctx, &mut renderer, true, &style, &dark);
    assert_eq!(
        darker.skips.layers_shaded, 4,
        "the dark light reaches every layer"
    );
    assert!(darker.coverage_rebuilt);
    assert_eq!(darker.skips.coverage_layers_built, 4 - shaded);
    assert_eq!(renderer.coverage_layers(), 0b1111);
    // The layers built in two steps shade as brute force does.
    let brute = HatchSettings {
        path: ShadingPath::BruteForce,
        ..dark
    };
    let reference = shot.render(&ctx, &mut renderer, true, &style, &brute);
    let diff = max_difference(&darker.image, &reference.image);
    assert!(diff <= 1, "max difference {diff}/255 from brute force");

    for settings in [&bright, &dark] {
        let f = shot.render(&ctx, &mut renderer, true, &style, settings);
        assert!(!f.coverage_rebuilt, "nothing new reached: no coverage pass");
    }
    assert_eq!(renderer.coverage_builds(), 2);
    shot.destroy(&ctx);
    common::assert_validation_clean(&ctx);
    renderer.destroy(&ctx);
}

/// A light that leaves tone 0 everywhere reaches no layer and no fill: the frame
/// is drawn by the plain paper-white pass, builds no coverage, and equals the
/// hatching shader's image.
#[test]
fn a_frame_nothing_reaches_is_paper_white() {
    let ctx = common::validated_context();
    let mut renderer = Renderer::new(&ctx, W, H).unwrap();
    let style = Style::cross_hatch(16, 4, 1).unwrap();
    let shot = Shot::teapot(&ctx);
    let white = lit(1.0, 1.2, ShadingPath::Coverage);
    let paper = shot.render(&ctx, &mut renderer, true, &style, &white);
    assert!(paper.skips.paper);
    assert_eq!(paper.skips.layers_shaded, 0);
    assert_eq!(paper.skips.layers_skipped, 4);
    assert!(!paper.coverage_rebuilt && paper.skips.coverage_layers_built == 0);
    assert_eq!(renderer.coverage_builds(), 0);
    let shaded = shot.render(&ctx, &mut renderer, false, &style, &white);
    assert!(!shaded.skips.paper);
    assert_eq!(max_difference(&paper.image, &shaded.image), 0);
    assert!(paper.image.pixels().all(|p| p.0 == [255; 4]));
    shot.destroy(&ctx);
    common::assert_validation_clean(&ctx);
    renderer.destroy(&ctx);
}

/// The bound is tight where the tone is known exactly: on the plane (one normal)
/// without a highlight every pixel has the same tone, and a light that warps it
/// just past the start of the second layer's tone range must keep that layer
/// and skip the two above, with the image unchanged.
#[test]
fn the_bound_keeps_a_layer_the_tone_just_reaches() {
    let ctx = common::validated_context();
    let mut renderer = Renderer::new(&ctx, W, H).unwrap();
    let style = Style::cross_hatch(64, 4, 7).unwrap();
    let shot = Shot::plane(&ctx);
    let settings = |ambient: f64| HatchSettings {
        ambient,
        base_color: [1.0; 3],
        light_dir: [0.0, 0.0, 1.0],
        specular: [0.0, 24.0],
        path: ShadingPath::Coverage,
        ..HatchSettings::default()
    };
    let textures: Vec<StrokeTexture> = style
        .layers
        .iter()
        .map(|l| StrokeTexture::load(&l.stroke).unwrap())
        .collect();
    let calibration = Calibration::of(&style, &textures, &settings(0.0));
    // The light faces the plane: tone = 1 - ambient - (1 - ambient) = 0 would be
    // white; tilt it so that tone = (1 - ambient) (1 - n.l).
    let tilted = |ambient: f64| HatchSettings {
        light_dir: [0.0, 0.8, 0.6],
        ..settings(ambient)
    };
    let tone = |ambient: f64| (1.0 - ambient) * (1.0 - 0.6);
    // The ambient term whose tone warps to the second layer's start + 0.002.
    let target = style.layers[1].tone_range[0] + 0.002;
    let (mut lo, mut hi) = (0.0f64, 1.0);
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if calibration.warp(tone(mid)) > target {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let s = tilted(lo);
    let skipped = shot.render(&ctx, &mut renderer, true, &style, &s);
    let all = shot.render(&ctx, &mut renderer, false, &style, &s);
    assert_eq!(skipped.skips.layers_shaded, 2, "layers 0 and 1 are reached");
    let diff = max_difference(&skipped.image, &all.image);
    assert!(diff <= 1, "max difference {diff}/255");
    shot.destroy(&ctx);
    common::assert_validation_clean(&ctx);
    renderer.destroy(&ctx);
}

/// The depth pre-pass lays down depth so that the hatching shades each visible
/// pixel once; it may not change a pixel: the teapot (whose hidden back faces and
/// overlapping parts the hatching would otherwise shade), on both paths and from
/// two sides, is the same image with and without it, bit for bit.
#[test]
fn depth_prepass_changes_no_pixel() {
    let ctx = common::validated_context();
    let mut renderer = Renderer::new(&ctx, W, H).unwrap();
    let style = Style::cross_hatch(16, 4, 5).unwrap();
    let scene = Scene::load(&SceneSource::Teapot { level: 6 }).unwrap();
    let mesh = GpuMesh::new(&ctx, &scene.mesh, "teapot").unwrap();
    for azimuth in [0.0, 150.0] {
        let camera = scene.camera(W, H, 0.0, azimuth, 20.0);
        for path in [ShadingPath::Coverage, ShadingPath::BruteForce] {
            let draw = common::draw(mesh.io(), [0.0; 2]);
            let [with, without] = [true, false].map(|depth_prepass| {
                let settings = HatchSettings {
                    depth_prepass,
                    ..lit(0.25, 0.9, path)
                };
                renderer
                    .render(&ctx, &draw, &style, &camera, &settings)
                    .unwrap()
                    .image
            });
            let diff = max_difference(&with, &without);
            assert_eq!(
                diff, 0,
                "azimuth {azimuth}, {path:?}: max difference {diff}/255"
            );
            let ink = with.pixels().filter(|p| p.0[0] < 230).count();
            assert!(ink > 100, "the view must show strokes ({ink})");
        }
    }
    common::assert_validation_clean(&ctx);
    renderer.destroy(&ctx);
    // SAFETY: every submission that used it was waited for.
    unsafe { mesh.destroy(&ctx) };
}

/// The teapot's world mesh, its scene and the framing camera (the lit side faces
/// it, so its clusters reach fewer layers than the dark side's).
fn teapot_world(level: u32) -> (Scene, WorldMesh, Camera) {
    let scene = Scene::load(&SceneSource::Teapot { level }).unwrap();
    let world = WorldMesh::of_scene(&scene).unwrap();
    let camera = scene.camera(W, H, 0.0, 0.0, 0.0);
    (scene, world, camera)
}

/// Renders `world` through `camera` with the per-cluster layer limits on or off.
fn render_clusters(
    ctx: &Context,
    renderer: &mut Renderer,
    world: &WorldMesh,
    camera: &Camera,
    skip: bool,
    style: &Style,
    settings: &HatchSettings,
) -> Frame {
    renderer.set_cluster_skip(skip);
    let (frame, _) = renderer
        .render_world(ctx, world, None, style, camera, settings)
        .unwrap();
    frame
}

/// Per-cluster layer limits (the hatching drawn in runs of clusters, each draw's
/// fragments stopping at the layers its clusters' tone bound reaches) change no
/// pixel: on the teapot, on both shading paths, with and without the depth
/// pre-pass, the image equals the one drawn whole, bit for bit, and the same
/// fragments are shaded; the draws cut layer evaluations (some triangles drawn
/// with fewer layers than the frame lists: the lit side).
fn cluster_limits_change_no_pixel(path: ShadingPath) {
    let ctx = common::validated_context();
    let mut renderer = Renderer::new(&ctx, W, H).unwrap();
    let style = Style::cross_hatch(64, 4, 1).unwrap();
    let (_scene, world, camera) = teapot_world(12);
    for depth_prepass in [true, false] {
        let settings = HatchSettings {
            path,
            depth_prepass,
            ..HatchSettings::default()
        };
        let label = format!("{path:?}, pre-pass {depth_prepass}");
        let on = render_clusters(
            &ctx,
            &mut renderer,
            &world,
            &camera,
            true,
            &style,
            &settings,
        );
        let off = render_clusters(
            &ctx,
            &mut renderer,
            &world,
            &camera,
            false,
            &style,
            &settings,
        );
        assert!(off.layer_draws.is_none(), "{label}: off draws whole");
        let draws = on.layer_draws.as_ref().expect("limits on");
        assert!(draws.draw_count > 1, "{label}: {draws:?}");
        let fewer: usize = draws.triangles_by_limit[..draws.frame_layers as usize]
            .iter()
            .sum();
        assert!(
            fewer > 0 && draws.triangle_layers_skipped >= fewer,
            "{label}: no triangle drawn with fewer layers: {draws:?}"
        );
        let shaded = |f: &Frame| (f.skips.layers_shaded, f.skips.paper);
        assert_eq!(shaded(&on), shaded(&off), "{label}");
        assert_eq!(on.fragments_shaded, off.fragments_shaded, "{label}");
        let diff = max_difference(&on.image, &off.image);
        assert!(on.image == off.image, "{label}: max difference {diff}/255");
        let ink = on.image.pixels().filter(|p| p.0[0] < 230).count();
        assert!(ink > 100, "{label}: the view must show strokes ({ink})");
    }
    common::assert_validation_clean(&ctx);
    renderer.destroy(&ctx);
}

#[test]
fn cluster_limits_change_no_pixel_coverage() {
    cluster_limits_change_no_pixel(ShadingPath::Coverage);
}

#[test]
fn cluster_limits_change_no_pixel_brute_force() {
    cluster_limits_change_no_pixel(ShadingPath::BruteForce);
}

/// The negative control of the test above: every cluster's limit one too low
/// changes the image (the layer it cuts had ink there), on both paths, and
/// every limit one too high changes none (the loop stops by itself), so the
/// comparison would catch a limit that cuts a reached layer.
#[test]
fn a_limit_one_too_low_changes_the_image() {
    let ctx = common::validated_context();
    let mut renderer = Renderer::new(&ctx, W, H).unwrap();
    let style = Style::cross_hatch(64, 4, 1).unwrap();
    let (_scene, world, camera) = teapot_world(8);
    for path in [ShadingPath::Coverage, ShadingPath::BruteForce] {
        let settings = HatchSettings {
            path,
            ..HatchSettings::default()
        };
        let exact = render_clusters(
            &ctx,
            &mut renderer,
            &world,
            &camera,
            true,
            &style,
            &settings,
        );
        let mut image = |offset: i32| {
            renderer.set_layer_limit_offset(offset);
            let f = render_clusters(
                &ctx,
                &mut renderer,
                &world,
                &camera,
                true,
                &style,
                &settings,
            );
            renderer.set_layer_limit_offset(0);
            f.image
        };
        let (low, high) = (image(-1), image(1));
        let changed = exact
            .image
            .pixels()
            .zip(low.pixels())
            .filter(|(a, b)| a != b)
            .count();
        assert!(
            changed > 50,
            "{path:?}: one layer short changed {changed} pixels"
        );
        assert!(
            high == exact.image,
            "{path:?}: one layer more changed the image"
        );
    }
    common::assert_validation_clean(&ctx);
    renderer.destroy(&ctx);
}

/// The limits on a textured model (the Duck with its base colour texture): the
/// bound takes the texture's luminance as 0 at vertices that sample it, so every
/// cluster keeps every layer (one draw), and the image equals the one drawn
/// whole; drawn without its texture, the vertex colours alone bound the tone and
/// the lit side is cut.
#[test]
fn cluster_limits_change_no_pixel_on_a_textured_model() {
    use rptam::material::GpuBaseColor;
    let ctx = common::validated_context();
    let mut renderer = Renderer::new(&ctx, W, H).unwrap();
    let style = Style::cross_hatch(64, 4, 1).unwrap();
    let path = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/data/Duck.gltf");
    let scene = Scene::load(&SceneSource::Gltf {
        path,
        options: Default::default(),
    })
    .unwrap();
    let textures = scene.textures.as_ref().expect("the Duck has a texture");
    let material = GpuBaseColor::new(&ctx, textures, "duck").unwrap();
    let world = WorldMesh::of_scene(&scene).unwrap();
    let camera = scene.camera(W, H, 0.0, 0.0, 0.0);
    for path in [ShadingPath::Coverage, ShadingPath::BruteForce] {
        let settings = HatchSettings {
            path,
            ..HatchSettings::default()
        };
        let [on, off] = [true, false].map(|skip| {
            renderer.set_cluster_skip(skip);
            renderer
                .render_world(
                    &ctx,
                    &world,
                    Some(material.io()),
                    &style,
                    &camera,
                    &settings,
                )
                .unwrap()
                .0
        });
        let draws = on.layer_draws.as_ref().expect("limits on");
        // The texture may be black at any textured vertex: no cluster is cut.
        assert_eq!(draws.draws.len(), 1, "{path:?}: {draws:?}");
        assert_eq!(draws.draws[0].layer_limit, draws.frame_layers);
        let diff = max_difference(&on.image, &off.image);
        assert!(on.image == off.image, "{path:?}: max difference {diff}/255");
        let ink = on.image.pixels().filter(|p| p.0[0] < 230).count();
        assert!(ink > 100, "{path:?}: the view must show strokes ({ink})");
        // Without its texture the vertex colours alone bound the tone: the lit
        // side is cut, so the single draw above is the texture's doing.
        renderer.set_cluster_skip(true);
        let plain = renderer
            .render_world(&ctx, &world, None, &style, &camera, &settings)
            .unwrap()
            .0;
        let cut = plain
            .layer_draws
            .expect("limits on")
            .triangle_layers_skipped;
        assert!(cut > 0, "{path:?}: the untextured Duck cuts no layer");
    }
    common::assert_validation_clean(&ctx);
    renderer.destroy(&ctx);
    // SAFETY: every submission that used it was waited for.
    unsafe { material.destroy(&ctx) };
}
