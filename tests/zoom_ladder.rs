//! Zoom ladders on real meshes (the teapot and the Duck, issue 12): from 2^0 to 2^40
//! in steps of 2^4 towards a surface point, and outwards to 2^-20, every rung drawn
//! through the camera-relative path (`rptam::view_mesh`) is compared with the f64
//! mesh reference, in both level-of-detail modes, at the framing view and at a
//! grazing view 80 degrees from the surface normal.
//!
//! Every rung of every ladder meets the tolerance (99.9% within 2/255, mean
//! 0.5/255), with the calibrated tone curve (measured in BENCHMARKS.md, "Zoom on
//! meshes"). The last rung below it was the teapot's grazing view at 2^0 with
//! derivative LOD: 3 of 1614 pixels (99.81%) off by up to 9/255, each with its
//! centre within 0.0014 px of an edge between two triangles, where the rasterizer
//! gave it to the triangle across the edge (whose derivatives, so level of detail,
//! differ) and the f64 ray to the other. The reference now leaves such ties out
//! (`TIE_MARGIN` in src/reference/mesh.rs, counted with the other exclusions):
//! 100% of 1593 pixels, 21 more left out.

mod common;

use std::path::PathBuf;

use glam::{DMat4, DVec2, DVec3};
use rptam::bvh::Triangle;
use rptam::gpu::Context;
use rptam::hatch::{HatchSettings, LodMode, Renderer};
use rptam::reference::{ReferenceMesh, SurfacePoint};
use rptam::scene::{Scene, SceneSource, ZoomTarget};
use rptam::style::Style;
use rptam::view_mesh::WorldMesh;

const W: u32 = 96;
const H: u32 = 64;

/// The rungs: 2^-20 to 2^-4 outwards, then 2^0 to 2^40 inwards, steps of 2^4.
fn rungs() -> impl Iterator<Item = f64> {
    (-5..=10).map(|k| f64::from(4 * k))
}

fn duck() -> Scene {
    Scene::load(&SceneSource::Gltf {
        path: PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/data/Duck.gltf"),
        options: Default::default(),
    })
    .unwrap()
}

/// The Duck moved 6.4e6 units away (Earth-centred coordinates) by an extra root
/// node: drawn in the scene frame, relative to its first mesh node's translation.
fn far_duck() -> Scene {
    Scene::load(&SceneSource::Gltf {
        path: common::duck_offset_gltf("zoom_ladder", 6.4e6, None),
        options: Default::default(),
    })
    .unwrap()
}

fn teapot() -> Scene {
    Scene::load(&SceneSource::Teapot { level: 12 }).unwrap()
}

/// The least fraction of the compared pixels within 2/255 on every rung.
const WITHIN_2: f64 = 0.999;

/// Renders every rung of the ladder towards `target` on the GPU and in f64, in the
/// level-of-detail mode `lod`, and checks each against the tolerance. (Each model,
/// view and mode is its own test, so that their f64 references run in parallel.)
fn ladder(ctx: &Context, scene: &Scene, target: &ZoomTarget, label: &str, lod: LodMode) {
    let mut renderer = Renderer::new(ctx, W, H).unwrap();
    let world = WorldMesh::of_scene(scene).unwrap();
    let reference = ReferenceMesh::with_positions(&scene.mesh, &scene.positions, DMat4::IDENTITY)
        .unwrap()
        .with_sub_pixel_bits(ctx.info().limits.sub_pixel_precision_bits);
    let style = Style::cross_hatch(16, 4, 3).unwrap();
    let mut failures = Vec::new();
    {
        let settings = HatchSettings {
            lod,
            light_dir: [0.2, -1.0, 1.2],
            ambient: 0.25,
            base_color: scene.base_color,
            ..HatchSettings::default()
        };
        for zoom in rungs() {
            let camera = target.camera(W, H, zoom);
            let (frame, counts) = renderer
                .render_world(ctx, &world, None, &style, &camera, &settings)
                .unwrap();
            let expected = reference.render(&style, renderer.stroke_textures(), &settings, &camera);
            let rung = format!("{label} {lod:?} 2^{zoom}");
            assert!(
                expected.value.iter().all(|v| v.is_finite()),
                "{rung}: the reference is finite"
            );
            let cmp = common::compare_with_reference("zoom_ladder", &rung, &frame.image, &expected);
            println!("{rung}: {cmp:?}, view mesh {counts:?}");
            // Far out, the model may cover no pixel centre at all: then only the
            // background check below applies.
            if !(cmp.pixels == 0 || (cmp.within_2 >= WITHIN_2 && cmp.mean_abs <= 0.5)) {
                failures.push(format!("{rung}: {cmp:?}"));
            }
            // Every pixel, background included: those that differ by more than
            // 2/255 are at most the ones left out plus 0.1%.
            let differing = frame
                .image
                .pixels()
                .zip(&expected.value)
                .filter(|(p, v)| (f64::from(p.0[0]) - *v * 255.0).abs() > 2.0)
                .count();
            let allowed = cmp.excluded + ((1.0 - WITHIN_2) * f64::from(W * H)).ceil() as usize;
            if differing > allowed {
                failures.push(format!(
                    "{rung}: {differing} pixels differ, at most {allowed} may"
                ));
            }
            // Zoomed in, the surface fills the view (beyond the horizon at the
            // grazing view), so the rung compares most of the image.
            if zoom >= 8.0 {
                assert!(
                    cmp.pixels >= (W * H / 3) as usize,
                    "{rung}: only {} pixels compared",
                    cmp.pixels
                );
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
    common::assert_validation_clean(ctx);
    renderer.destroy(ctx);
}

fn teapot_ladder(lod: LodMode) {
    let ctx = common::validated_context();
    let scene = teapot();
    let target = scene.zoom_target(f64::from(W) / f64::from(H), 0.0, 0.0);
    ladder(&ctx, &scene, &target, "teapot", lod);
}

fn teapot_grazing_ladder(lod: LodMode) {
    let ctx = common::validated_context();
    let scene = teapot();
    let target = scene
        .zoom_target(f64::from(W) / f64::from(H), 0.0, 0.0)
        .tilted(80.0);
    ladder(&ctx, &scene, &target, "teapot grazing", lod);
}

fn duck_ladder(lod: LodMode) {
    let ctx = common::validated_context();
    let scene = duck();
    let target = scene.zoom_target(f64::from(W) / f64::from(H), 0.0, 0.0);
    ladder(&ctx, &scene, &target, "duck", lod);
}

fn duck_grazing_ladder(lod: LodMode) {
    let ctx = common::validated_context();
    let scene = duck();
    let target = scene
        .zoom_target(f64::from(W) / f64::from(H), 0.0, 0.0)
        .tilted(80.0);
    ladder(&ctx, &scene, &target, "duck grazing", lod);
}

#[test]
fn teapot_ladder_holds_to_2_40_analytic() {
    teapot_ladder(LodMode::Analytic);
}

#[test]
fn teapot_ladder_holds_to_2_40_derivatives() {
    teapot_ladder(LodMode::Derivatives);
}

#[test]
fn teapot_grazing_ladder_holds_to_2_40_analytic() {
    teapot_grazing_ladder(LodMode::Analytic);
}

#[test]
fn teapot_grazing_ladder_holds_to_2_40_derivatives() {
    teapot_grazing_ladder(LodMode::Derivatives);
}

#[test]
fn duck_ladder_holds_to_2_40_analytic() {
    duck_ladder(LodMode::Analytic);
}

#[test]
fn duck_ladder_holds_to_2_40_derivatives() {
    duck_ladder(LodMode::Derivatives);
}

#[test]
fn duck_grazing_ladder_holds_to_2_40_analytic() {
    duck_grazing_ladder(LodMode::Analytic);
}

#[test]
fn duck_grazing_ladder_holds_to_2_40_derivatives() {
    duck_grazing_ladder(LodMode::Derivatives);
}

fn far_duck_ladder(lod: LodMode) {
    let ctx = common::validated_context();
    let scene = far_duck();
    assert!(scene.origin[0] == 6.4e6, "{:?}", scene.origin);
    let target = scene.zoom_target(f64::from(W) / f64::from(H), 0.0, 0.0);
    ladder(&ctx, &scene, &target, "duck at 6.4e6", lod);
}

#[test]
fn duck_ladder_at_6_4e6_holds_to_2_40_analytic() {
    far_duck_ladder(LodMode::Analytic);
}

#[test]
fn duck_ladder_at_6_4e6_holds_to_2_40_derivatives() {
    far_duck_ladder(LodMode::Derivatives);
}

/// Strokes do not slide: over a zoom sequence on the teapot from 2^0 to 2^32 (steps
/// of 2^(1/4)), at fixed surface points next to the zoom target, the seed-space
/// position the camera-relative mesh gives the point (its f32 UVs, relative to
/// their piece's origin, interpolated at the point, plus that origin, scaled to
/// the point's level as the shader does) equals the point's own, modulo the
/// tiling, to a tiny
/// fraction of a stroke; and a stroke that covers the point in two consecutive
/// frames has the same centre in both (as `tests/hatching.rs` checks on the plane).
#[test]
fn strokes_do_not_slide_while_zooming_into_the_teapot() {
    strokes_do_not_slide(&teapot(), "teapot");
}

/// The same on the Duck 6.4e6 units from the origin.
#[test]
fn strokes_do_not_slide_while_zooming_into_the_duck_at_6_4e6() {
    strokes_do_not_slide(&far_duck(), "duck at 6.4e6");
}

fn strokes_do_not_slide(scene: &Scene, label: &str) {
    let world = WorldMesh::of_scene(scene).unwrap();
    let style = Style::cross_hatch(64, 4, 5).unwrap();
    let strokes = vec![rptam::stroke::StrokeTexture::pencil(); style.layers.len()];
    // No highlight: the fixed points are under it, where the tone leaves too few
    // strokes to follow.
    let settings = HatchSettings {
        lod: LodMode::Analytic,
        specular: [0.0, 0.0],
        ..HatchSettings::default()
    };
    let target = scene.zoom_target(f64::from(W) / f64::from(H), 0.0, 0.0);
    let camera0 = target.camera(W, H, 0.0);
    let (eye0, dir0) = (camera0.eye(), (target.focus - camera0.eye()).normalize());
    let hit = world.nearest(eye0, dir0, f64::INFINITY).unwrap();
    let tri = world.triangle(hit.triangle);
    let w0 = DVec3::new(1.0 - hit.at.u - hit.at.v, hit.at.u, hit.at.v);
    let (mut max_xs_error, mut matched, mut total, mut sliding) = (0.0f64, 0usize, 0usize, 0usize);
    struct Fixed {
        position: DVec3,
        point: SurfacePoint,
        uv: DVec2,
        tone: f64,
        previous: Option<Vec<rptam::reference::StrokeHit>>,
    }
    let [a, b, c] = world.triangles[hit.triangle as usize].map(|i| world.vertex_point(i).uv);
    let mut fixed: Vec<Fixed> = (0..12)
        .map(|p| {
            // Points within 2^-34 triangle edges of the target: in view at 2^32.
            let (s, t) = (f64::from(p % 4) - 1.5, f64::from(p / 4) - 1.0);
            let bary = w0 + DVec3::new(-(s + t), s, t) * (-34f64).exp2();
            let point = world.point(hit.triangle, bary);
            Fixed {
                position: target.focus + (tri.e1 * s + tri.e2 * t) * (-34f64).exp2(),
                point,
                uv: a + (b - a) * bary.y + (c - a) * bary.z,
                tone: rptam::reference::tone(
                    point.normal,
                    point.color,
                    eye0 - point.world,
                    &settings,
                ),
                previous: None,
            }
        })
        .collect();
    for step in 0..=128 {
        let zoom = f64::from(step) * 0.25;
        let camera = target.camera(W, H, zoom);
        let (eye, relative) = (camera.eye(), camera.relative());
        let view = world.view_mesh(&camera, &style, settings.level_limit);
        for f in &mut fixed {
            let rel = f.position - eye;
            let levels: Vec<f64> = style
                .layers
                .iter()
                .map(|l| {
                    let (sn, cs) = l.angle_deg.to_radians().sin_cos();
                    let at = SurfacePoint {
                        world: rel,
                        ..f.point
                    };
                    rptam::reference::level_analytic(
                        &relative,
                        &at,
                        DVec2::new(-sn, cs),
                        style.density,
                        60.0,
                    )
                })
                .collect();
            // The view-mesh triangle the point lies in, and its f32 UVs there
            // (its positions relative to the eye, or to the model's anchor:
            // the drawn camera's eye).
            let dir = rel.normalize();
            let drawn_eye = view.camera.eye();
            let seen = view
                .mesh
                .indices
                .chunks_exact(3)
                .filter_map(|t| {
                    let v = [t[0], t[1], t[2]].map(|i| view.mesh.vertices[i as usize]);
                    let p3 = |k: usize| DVec3::from_array(v[k].position.map(f64::from));
                    let h = Triangle::new(p3(0), p3(1), p3(2)).ray_hit(
                        drawn_eye,
                        dir,
                        f64::INFINITY,
                    )?;
                    let uv2 = |k: usize| DVec2::new(f64::from(v[k].uv[0]), f64::from(v[k].uv[1]));
                    // Plus the triangle's origin (its first vertex's, as the
                    // shader takes it), a double-float.
                    let o = v[0].uv_origin.map(f64::from);
                    Some((
                        h.t,
                        DVec2::new(o[0] + o[2], o[1] + o[3])
                            + uv2(0) * (1.0 - h.u - h.v)
                            + uv2(1) * h.u
                            + uv2(2) * h.v,
                    ))
                })
                .min_by(|x, y| x.0.total_cmp(&y.0))
                .map(|(_, uv)| uv)
                .expect("the point is in view");
            let reduce = |x: DVec2| x - 2.0 * (x * 0.5).floor();
            for (l, level) in levels.iter().enumerate() {
                let scale = (-level.floor()).exp2();
                let d = reduce(f.uv * scale) - reduce(seen * scale);
                let d = (d - 2.0 * (d * 0.5).round()).abs().max_element();
                // In stroke widths at the dense level.
                let width = style.layers[l].stroke_px[1] * style.density;
                max_xs_error = max_xs_error.max(d / width);
            }
            let hits: Vec<_> =
                rptam::reference::strokes_at(&style, &strokes, &settings, f.uv, &levels, f.tone)
                    .into_iter()
                    .filter(|h| h.ink > 0.2)
                    .collect();
            if let Some(prev) = &f.previous {
                for h in &hits {
                    total += 1;
                    let length_uv = style.layers[h.layer].stroke_px[0]
                        * style.density
                        * levels[h.layer].floor().exp2();
                    let nearest = prev
                        .iter()
                        .filter(|q| q.layer == h.layer)
                        .map(|q| (q.centre_uv - h.centre_uv).length() / length_uv)
                        .fold(f64::INFINITY, f64::min);
                    if nearest < 1e-6 {
                        matched += 1;
                    } else if nearest < 0.1 {
                        sliding += 1;
                    }
                }
            }
            f.previous = Some(hits);
        }
    }
    println!("{label} zoom 2^0..2^32: seed-space position within {max_xs_error:e} stroke widths; {matched} of {total} stroke hits persist, {sliding} slid");
    assert!(
        max_xs_error < 1e-3,
        "{label}: the view mesh moves the point by {max_xs_error} stroke widths in seed space"
    );
    assert!(
        total > 200 && matched as f64 > 0.6 * total as f64,
        "{label}: most strokes persist between frames: {matched}/{total}"
    );
    assert_eq!(
        sliding, 0,
        "{label}: strokes moved by less than a tenth of their length"
    );
}
