//! The hatching pass on the analytic plane against the CPU f64 reference, the
//! coverage path against brute force, zoom behaviour and numerical stability.

mod common;

use glam::{DVec2, DVec3};
use rptam::coverage::CoverageDesc;
use rptam::gpu::Context;
use rptam::hatch::{Fade, HatchSettings, LodMode, Modulate, Renderer, ShadingPath};
use rptam::mesh::GpuMesh;
use rptam::plane::PlaneView;
use rptam::reference::{self, Comparison};
use rptam::style::Style;

const W: u32 = 160;
const H: u32 = 120;

fn render(
    ctx: &Context,
    renderer: &mut Renderer,
    view: &PlaneView,
    style: &Style,
    settings: &HatchSettings,
) -> image::RgbaImage {
    let mesh = common::Uploaded::plane(ctx, view);
    let camera = view.camera(W, H);
    renderer
        .render(ctx, &mesh.draw(), style, &camera, settings)
        .unwrap()
        .image
}

fn compare(
    ctx: &Context,
    renderer: &mut Renderer,
    view: &PlaneView,
    style: &Style,
    settings: &HatchSettings,
    label: &str,
) -> Comparison {
    let gpu = render(ctx, renderer, view, style, settings);
    let reference =
        reference::render_plane(view, style, renderer.stroke_textures(), settings, W, H);
    assert!(
        reference.value.iter().all(|v| v.is_finite()),
        "{label}: reference is finite"
    );
    common::compare_with_reference("hatching", label, &gpu, &reference)
}

fn analytic(tone_fade: Fade, lod_fade: Fade, modulate: Modulate) -> HatchSettings {
    HatchSettings {
        lod: LodMode::Analytic,
        tone_fade,
        lod_fade,
        modulate,
        ..HatchSettings::default()
    }
}

/// Tolerance with the analytic level of detail: at least 99.9% of pixels within
/// 2/255 and a mean absolute error of at most 0.5/255, for each of `cases` (a label,
/// the view, the settings). The cases are split over several tests so that their
/// f64 references run in parallel.
fn gpu_matches_f64_reference(cases: &[(String, PlaneView, HatchSettings)]) {
    let ctx = common::validated_context();
    let mut renderer = Renderer::new(&ctx, W, H).unwrap();
    let style = Style::cross_hatch(64, 4, 3).unwrap();
    for (label, view, settings) in cases {
        let cmp = compare(&ctx, &mut renderer, view, &style, settings, label);
        assert!(common::within_tolerance(&cmp), "{label}: {cmp:?}");
    }
    common::assert_validation_clean(&ctx);
    renderer.destroy(&ctx);
}

/// Facing, tilted and rolled views, simultaneous fading.
#[test]
fn gpu_matches_f64_reference_over_views() {
    let base = PlaneView::default();
    let simultaneous = analytic(Fade::Simultaneous, Fade::Simultaneous, Modulate::Opacity);
    gpu_matches_f64_reference(&[
        ("facing".to_string(), base, simultaneous),
        (
            "tilt 80".into(),
            PlaneView {
                tilt_deg: 80.0,
                ..base
            },
            simultaneous,
        ),
        (
            "tilt 45 roll 30".into(),
            PlaneView {
                tilt_deg: 45.0,
                roll_deg: 30.0,
                ..base
            },
            simultaneous,
        ),
    ]);
}

/// Zoomed out and in by 2^4 to 2^12 on a plane tilted by 30 degrees.
#[test]
fn gpu_matches_f64_reference_over_zooms() {
    let base = PlaneView::default();
    let simultaneous = analytic(Fade::Simultaneous, Fade::Simultaneous, Modulate::Opacity);
    let cases: Vec<_> = [-12, -8, -4, 4, 8, 12]
        .into_iter()
        .map(|k| {
            let view = PlaneView {
                tilt_deg: 30.0,
                distance: base.distance * (-f64::from(k)).exp2(),
                ..base
            };
            (format!("zoom 2^{k}"), view, simultaneous)
        })
        .collect();
    gpu_matches_f64_reference(&cases);
}

/// Every combination of level-of-detail fading and modulation with tone fading
/// `tone_fade` on a tilted, rolled plane (one test per tone fading).
fn gpu_matches_f64_reference_over_fading_modes(tone_fade: Fade) {
    let tilted = PlaneView {
        tilt_deg: 55.0,
        roll_deg: 10.0,
        ..PlaneView::default()
    };
    let mut cases = Vec::new();
    for lod_fade in [Fade::Simultaneous, Fade::Sequential] {
        for modulate in [Modulate::Opacity, Modulate::Size] {
            let label = format!("{tone_fade:?} tone, {lod_fade:?} lod, {modulate:?}");
            cases.push((label, tilted, analytic(tone_fade, lod_fade, modulate)));
        }
    }
    gpu_matches_f64_reference(&cases);
}

#[test]
fn gpu_matches_f64_reference_over_fading_modes_simultaneous_tone() {
    gpu_matches_f64_reference_over_fading_modes(Fade::Simultaneous);
}

#[test]
fn gpu_matches_f64_reference_over_fading_modes_sequential_tone() {
    gpu_matches_f64_reference_over_fading_modes(Fade::Sequential);
}

/// The derivative level of detail differentiates UV over a 2x2 pixel quad, and so
/// does the reference (the quad's rays meet the plane in f64): the standard
/// tolerance at every tilt, strong perspective included (before, the reference
/// took the exact Jacobian at the pixel centre, and the bound was 97% within
/// 2/255, mean at most 1/255).
#[test]
fn derivative_lod_is_close_to_the_reference() {
    let ctx = common::validated_context();
    let mut renderer = Renderer::new(&ctx, W, H).unwrap();
    let style = Style::cross_hatch(64, 4, 3).unwrap();
    let settings = HatchSettings {
        lod: LodMode::Derivatives,
        ..HatchSettings::default()
    };
    for tilt in [0.0, 60.0, 80.0] {
        let view = PlaneView {
            tilt_deg: tilt,
            ..PlaneView::default()
        };
        let cmp = compare(
            &ctx,
            &mut renderer,
            &view,
            &style,
            &settings,
            &format!("derivatives tilt {tilt}"),
        );
        assert!(common::within_tolerance(&cmp), "tilt {tilt}: {cmp:?}");
    }
    common::assert_validation_clean(&ctx);
    renderer.destroy(&ctx);
}

/// Coverage-accelerated shading equals brute force: every pixel within 1/255.
#[test]
fn coverage_equals_brute_force() {
    let ctx = common::validated_context();
    let mut renderer = Renderer::new(&ctx, W, H).unwrap();
    let cases = [
        (16u64, CoverageDesc::default(), Fade::Simultaneous),
        (64, CoverageDesc::default(), Fade::Sequential),
        (
            64,
            CoverageDesc {
                resolution: 16,
                list_words: 2,
            },
            Fade::Simultaneous,
        ), // many overflows
        (
            256,
            CoverageDesc {
                resolution: 128,
                list_words: 8,
            },
            Fade::Sequential,
        ),
    ];
    for (n, coverage, fade) in cases {
        let style = Style::cross_hatch(n, 4, 9).unwrap();
        for view in [
            PlaneView {
                tilt_deg: 65.0,
                roll_deg: 20.0,
                ..PlaneView::default()
            },
            PlaneView {
                distance: 0.2,
                ..PlaneView::default()
            },
        ] {
            let mut settings = HatchSettings {
                coverage,
                tone_fade: fade,
                lod_fade: fade,
                ..HatchSettings::default()
            };
            settings.path = ShadingPath::BruteForce;
            let brute = render(&ctx, &mut renderer, &view, &style, &settings);
            settings.path = ShadingPath::Coverage;
            let covered = render(&ctx, &mut renderer, &view, &style, &settings);
            let diff = reference::max_difference(&brute, &covered);
            assert!(diff <= 1, "N={n} {coverage:?}: max difference {diff}/255");
            let ink = brute.pixels().filter(|p| p.0[0] < 128).count();
            assert!(ink > 500, "the view must show strokes ({ink} dark pixels)");
        }
    }
    common::assert_validation_clean(&ctx);
    renderer.destroy(&ctx);
}

/// The coverage passes are recorded only when the style (or the coverage
/// parameters) change, and never on the brute-force path.
#[test]
fn coverage_is_rebuilt_only_when_the_style_changes() {
    let ctx = common::validated_context();
    let mut renderer = Renderer::new(&ctx, W, H).unwrap();
    let view = PlaneView::default();
    let mesh = GpuMesh::new(&ctx, &view.mesh(), "plane").unwrap();
    let camera = view.camera(W, H);
    let mut style = Style::cross_hatch(16, 2, 1).unwrap();
    let mut settings = HatchSettings {
        path: ShadingPath::BruteForce,
        ..HatchSettings::default()
    };
    let frame = |renderer: &mut Renderer, style: &Style, settings: &HatchSettings| {
        renderer
            .render(
                &ctx,
                &common::draw(mesh.io(), view.uv_origin()),
                style,
                &camera,
                settings,
            )
            .unwrap()
    };
    let f = frame(&mut renderer, &style, &settings);
    assert!(
        !f.coverage_rebuilt && f.timings.coverage_build_ms.is_none(),
        "brute force records no coverage pass"
    );
    settings.path = ShadingPath::Coverage;
    assert!(
        frame(&mut renderer, &style, &settings).coverage_rebuilt,
        "first coverage frame builds"
    );
    let second = frame(&mut renderer, &style, &settings);
    assert!(
        !second.coverage_rebuilt && second.timings.coverage_build_ms.is_none(),
        "same style: no coverage pass"
    );
    assert_eq!(renderer.coverage_builds(), 1);
    style.layers[1].angle_deg += 10.0;
    assert!(
        frame(&mut renderer, &style, &settings).coverage_rebuilt,
        "changed style rebuilds"
    );
    settings.coverage.resolution = 32;
    assert!(
        frame(&mut renderer, &style, &settings).coverage_rebuilt,
        "changed coverage parameters rebuild"
    );
    assert!(!frame(&mut renderer, &style, &settings).coverage_rebuilt);
    assert_eq!(renderer.coverage_builds(), 3);
    common::assert_validation_clean(&ctx);
    // SAFETY: every submission that used it was waited for.
    unsafe { mesh.destroy(&ctx) };
    renderer.destroy(&ctx);
}

/// Zooming: strokes stay glued to the surface (their UV centres do not move while
/// they are visible) and the mean ink per frame changes smoothly.
#[test]
fn zoom_keeps_strokes_fixed_and_ink_smooth() {
    let ctx = common::validated_context();
    let mut renderer = Renderer::new(&ctx, W, H).unwrap();
    let style = Style::cross_hatch(64, 4, 5).unwrap();
    let settings = HatchSettings {
        lod: LodMode::Analytic,
        ..HatchSettings::default()
    };
    let base = PlaneView {
        tilt_deg: 40.0,
        ..PlaneView::default()
    };
    let steps = 24; // three octaves in steps of 2^(1/8)
    let mut inks = Vec::new();
    for t in 0..=steps {
        let view = PlaneView {
            distance: base.distance * (-f64::from(t) / 8.0).exp2(),
            ..base
        };
        let img = render(&ctx, &mut renderer, &view, &style, &settings);
        inks.push(
            img.pixels()
                .map(|p| 1.0 - f64::from(p.0[0]) / 255.0)
                .sum::<f64>()
                / f64::from(W * H),
        );
    }
    let mean = inks.iter().sum::<f64>() / inks.len() as f64;
    let max_step = inks
        .windows(2)
        .map(|w| (w[1] - w[0]).abs())
        .fold(0.0, f64::max);
    // Measured on lavapipe: the largest step is about 1% of the mean ink.
    assert!(
        max_step <= 0.03 * mean,
        "mean ink per frame {inks:?}: largest step {max_step} vs mean {mean}"
    );

    // Drift: at fixed surface points, a stroke that covers the point in two
    // consecutive frames has the same UV centre in both (to rounding). A sliding
    // stroke would show up as a centre a little away from its previous one; other
    // strokes (appearing, fading) are at least a stroke spacing away.
    let strokes = renderer.stroke_textures().to_vec();
    let tone = reference::tone(DVec3::Z, DVec3::ONE, DVec3::Z, &settings);
    let (mut matched, mut total, mut sliding, mut worst) = (0usize, 0usize, 0usize, 0.0f64);
    for p in 0..40 {
        let uv = base.uv_at(DVec2::new(
            f64::from(p % 7) * 0.013 - 0.04,
            f64::from(p / 7) * 0.011 - 0.03,
        ));
        let mut previous: Option<Vec<reference::StrokeHit>> = None;
        for t in 0..=steps {
            let view = PlaneView {
                distance: base.distance * (-f64::from(t) / 8.0).exp2(),
                ..base
            };
            let camera = view.camera(W, H);
            let world = (uv / view.uv_scale - view.target).extend(0.0);
            let levels: Vec<f64> = style
                .layers
                .iter()
                .map(|l| {
                    let (s, c) = l.angle_deg.to_radians().sin_cos();
                    let t = 1.0 / view.uv_scale;
                    let point = reference::SurfacePoint {
                        world,
                        normal: DVec3::Z,
                        uv,
                        tangent_u: DVec3::X * t,
                        tangent_v: DVec3::Y * t,
                        color: DVec3::ONE,
                    };
                    reference::level_analytic(
                        &camera,
                        &point,
                        DVec2::new(-s, c),
                        style.density,
                        60.0,
                    )
                })
                .collect();
            let hits: Vec<_> =
                reference::strokes_at(&style, &strokes, &settings, uv, &levels, tone)
                    .into_iter()
                    .filter(|h| h.ink > 0.2)
                    .collect();
            if let Some(prev) = &previous {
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
                    if nearest < 1e-9 {
                        matched += 1;
                        worst = worst.max(nearest);
                    } else if nearest < 0.1 {
                        sliding += 1;
                    }
                }
            }
            previous = Some(hits);
        }
    }
    eprintln!("zoom: {matched} of {total} stroke hits persist exactly (worst {worst:e} stroke lengths), {sliding} slid; ink steps <= {:.4} of the mean", max_step / mean);
    assert!(
        total > 200 && matched as f64 > 0.6 * total as f64,
        "most strokes persist between frames: {matched}/{total}"
    );
    assert_eq!(
        sliding, 0,
        "strokes moved by less than a tenth of their length between frames"
    );
    common::assert_validation_clean(&ctx);
    renderer.destroy(&ctx);
}

/// Numerical stability: zoom 2^-30 .. 2^30 and grazing angles to 89.9 degrees stay
/// within tolerance of the reference (which is finite everywhere); a mesh with
/// collapsed UVs and zero-area triangles renders a uniform, finite image.
#[test]
fn extreme_views_and_degenerate_uvs_stay_finite() {
    let ctx = common::validated_context();
    let mut renderer = Renderer::new(&ctx, W, H).unwrap();
    let style = Style::cross_hatch(16, 4, 2).unwrap();
    let settings = HatchSettings {
        lod: LodMode::Analytic,
        ..HatchSettings::default()
    };
    let base = PlaneView {
        tilt_deg: 20.0,
        ..PlaneView::default()
    };
    for k in [-30, -20, 20, 30] {
        let view = PlaneView {
            distance: base.distance * (-f64::from(k)).exp2(),
            ..base
        };
        let cmp = compare(
            &ctx,
            &mut renderer,
            &view,
            &style,
            &settings,
            &format!("zoom 2^{k}"),
        );
        assert!(common::within_tolerance(&cmp), "zoom 2^{k}: {cmp:?}");
    }
    for tilt in [85.0, 89.0, 89.9] {
        let view = PlaneView {
            tilt_deg: tilt,
            ..base
        };
        let cmp = compare(
            &ctx,
            &mut renderer,
            &view,
            &style,
            &settings,
            &format!("tilt {tilt}"),
        );
        assert!(common::within_tolerance(&cmp), "tilt {tilt}: {cmp:?}");
    }
    // Collapsed UVs (all vertices share one UV) and zero-area triangles, with the
    // derivative level of detail: the level is clamped, never NaN.
    let mut mesh = base.mesh();
    for v in &mut mesh.vertices {
        v.uv = [0.25, 0.75];
        v.tangent_u = [0.0; 3];
        v.tangent_v = [0.0; 3];
    }
    mesh.indices.extend_from_slice(&[0, 0, 0, 1, 1, 2]);
    let gpu_mesh = GpuMesh::new(&ctx, &mesh, "degenerate").unwrap();
    let camera = base.camera(W, H);
    for lod in [LodMode::Derivatives, LodMode::Analytic] {
        let s = HatchSettings { lod, ..settings };
        let img = renderer
            .render(
                &ctx,
                &common::draw(gpu_mesh.io(), [0.0, 0.0]),
                &style,
                &camera,
                &s,
            )
            .unwrap()
            .image;
        let first = img.get_pixel(W / 2, H / 2).0[0];
        assert!(
            img.pixels().all(|p| p.0[0] == first),
            "{lod:?}: one UV gives one shade"
        );
    }
    common::assert_validation_clean(&ctx);
    // SAFETY: every submission that used it was waited for.
    unsafe { gpu_mesh.destroy(&ctx) };
    renderer.destroy(&ctx);
}
