//! Tone reproduction: with the calibration the mean ink equals the target tone
//! (the plane at constant tone, every preset and fading mode, several level
//! fractions and tilts), the GPU matches the f64 reference with it, and on the lit
//! teapot the ink follows the lighting, with white highlights.

mod common;

use glam::DMat4;
use rptam::calibration::{Calibration, ToneCurve};
use rptam::gpu::Context;
use rptam::hatch::{Fade, HatchSettings, LodMode, Renderer};
use rptam::names::Named;
use rptam::plane::PlaneView;
use rptam::reference::{self, ReferenceMesh};
use rptam::scene::{Scene, SceneSource};
use rptam::style::{Preset, Style};
use rptam::tone_ramp::{self, RampView};

const SIZE: u32 = 320;

fn render_plane(
    ctx: &Context,
    renderer: &mut Renderer,
    plane: &PlaneView,
    style: &Style,
    settings: &HatchSettings,
    (w, h): (u32, u32),
) -> image::RgbaImage {
    let mesh = common::Uploaded::plane(ctx, plane);
    let draw = mesh.draw();
    renderer
        .render(ctx, &draw, style, &plane.camera(w, h), settings)
        .unwrap()
        .image
}

/// One preset and fading mode, at level fractions 0.33 and 0.67 facing and 0.5 at
/// 60 degrees: calibrated mean ink within 0.02 of the target for tones 0 to 0.95,
/// at least 0.9 at tone 1. With simultaneous fading the raw curve is rendered too
/// and misses by more (negative control, once per preset).
fn calibrated_mean_ink_equals_the_target_tone(preset: Preset, fade: Fade) {
    let ctx = common::validated_context();
    let mut renderer = Renderer::new(&ctx, SIZE, SIZE).unwrap();
    let views = [
        RampView {
            tilt_deg: 0.0,
            lod_fraction: 0.33,
        },
        RampView {
            tilt_deg: 0.0,
            lod_fraction: 0.67,
        },
        RampView {
            tilt_deg: 60.0,
            lod_fraction: 0.5,
        },
    ];
    let tones = [0.0, 0.15, 0.35, 0.55, 0.75, 0.95, 1.0];
    let mut report = Vec::new();
    let (style, look) = preset.style(64, 1).unwrap();
    for curve in [ToneCurve::Calibrated, ToneCurve::Raw] {
        let mut settings = HatchSettings::default();
        settings.apply_look(&look);
        settings.tone_fade = fade;
        settings.lod_fade = fade;
        settings.tone_curve = curve;
        // The raw curve only once per preset (the negative control).
        if curve == ToneCurve::Raw && fade != Fade::Simultaneous {
            continue;
        }
        let mut worst = 0.0f64;
        for view in &views {
            let plane = view.plane(&style, SIZE);
            for &tone in &tones {
                let lit = tone_ramp::constant_tone(&settings, tone);
                let image = render_plane(&ctx, &mut renderer, &plane, &style, &lit, (SIZE, SIZE));
                let ink = tone_ramp::mean_ink(&image, view.measured_region(&style, SIZE));
                let label = format!(
                    "{} {} {} {view:?} tone {tone}",
                    preset.name(),
                    fade.name(),
                    curve.name()
                );
                if tone <= 0.95 {
                    worst = worst.max((ink - tone).abs());
                }
                if curve == ToneCurve::Calibrated {
                    if tone <= 0.95 {
                        assert!((ink - tone).abs() <= 0.02, "{label}: mean ink {ink:.3}");
                    } else {
                        assert!(ink >= 0.9, "{label}: mean ink {ink:.3} at full tone");
                    }
                }
            }
        }
        report.push(format!(
            "{} {} {}: worst {worst:.3}",
            preset.name(),
            fade.name(),
            curve.name()
        ));
        if curve == ToneCurve::Raw {
            assert!(worst > 0.05, "raw curve is off by more: {worst}");
        }
    }
    eprintln!("{}", report.join("\n"));
    renderer.destroy(&ctx);
    common::assert_validation_clean(&ctx);
}

/// One test per preset and fading mode (so they run in parallel), named
/// `calibrated_mean_ink_<preset>_<fade>`.
macro_rules! calibrated_mean_ink_tests {
    ($($name:ident: $preset:ident, $fade:ident;)*) => {
        $(
            #[test]
            fn $name() {
                calibrated_mean_ink_equals_the_target_tone(Preset::$preset, Fade::$fade);
            }
        )*

        /// The tests above cover every preset and every fading mode.
        #[test]
        fn calibrated_mean_ink_covers_every_preset_and_fading_mode() {
            let tested = [$((Preset::$preset, Fade::$fade)),*];
            for &preset in Preset::ALL {
                for &fade in Fade::ALL {
                    assert!(
                        tested.contains(&(preset, fade)),
                        "no calibrated mean ink test for {} {}",
                        preset.name(),
                        fade.name()
                    );
                }
            }
        }
    };
}

calibrated_mean_ink_tests! {
    calibrated_mean_ink_pencil_simultaneous: Pencil, Simultaneous;
    calibrated_mean_ink_pencil_sequential: Pencil, Sequential;
    calibrated_mean_ink_pencil_interleaved: Pencil, Interleaved;
    calibrated_mean_ink_ink_simultaneous: Ink, Simultaneous;
    calibrated_mean_ink_ink_sequential: Ink, Sequential;
    calibrated_mean_ink_ink_interleaved: Ink, Interleaved;
    calibrated_mean_ink_sparse_simultaneous: Sparse, Simultaneous;
    calibrated_mean_ink_sparse_sequential: Sparse, Sequential;
    calibrated_mean_ink_sparse_interleaved: Sparse, Interleaved;
}

/// Far from level 0 (pencil, 64 seeds, the facing plane at levels 20.33 and
/// 20.67 sequential, -13.67 and -13.33 interleaved, where one drive table for
/// every level missed by 0.034 to 0.039) the calibrated mean ink is the
/// target tone within 0.02 for tones 0.15 to 0.95: the hatching reads the drive
/// table of the level's rank shift. The same level with level 0's tables misses
/// by more than 0.02 (`calibration::tests::each_level_has_its_own_drive_table`).
fn calibrated_mean_ink_far_from_level_0(fade: Fade, level: f64) {
    let ctx = common::validated_context();
    let mut renderer = Renderer::new(&ctx, SIZE, SIZE).unwrap();
    let (style, look) = Preset::Pencil.style(64, 1).unwrap();
    let mut settings = HatchSettings::default();
    settings.apply_look(&look);
    settings.tone_fade = fade;
    settings.lod_fade = fade;
    let mut worst = 0.0f64;
    for fraction in [0.33, 0.67] {
        let view = RampView {
            tilt_deg: 0.0,
            lod_fraction: level + fraction,
        };
        let plane = view.plane(&style, SIZE);
        for tone in [0.15, 0.35, 0.4, 0.55, 0.75, 0.95] {
            let lit = tone_ramp::constant_tone(&settings, tone);
            let image = render_plane(&ctx, &mut renderer, &plane, &style, &lit, (SIZE, SIZE));
            let ink = tone_ramp::mean_ink(&image, view.measured_region(&style, SIZE));
            worst = worst.max((ink - tone).abs());
            assert!(
                (ink - tone).abs() <= 0.02,
                "{} {view:?} tone {tone}: mean ink {ink:.3}",
                fade.name()
            );
        }
    }
    eprintln!("{} level {level}: worst {worst:.3}", fade.name());
    renderer.destroy(&ctx);
    common::assert_validation_clean(&ctx);
}

#[test]
fn calibrated_mean_ink_sequential_at_level_20() {
    calibrated_mean_ink_far_from_level_0(Fade::Sequential, 20.0);
}

#[test]
fn calibrated_mean_ink_interleaved_at_level_minus_14() {
    calibrated_mean_ink_far_from_level_0(Fade::Interleaved, -14.0);
}

/// The GPU equals the f64 reference with the calibration, interleaved fading and
/// the fill (the reference interpolates the same tables), on a tilted plane with a
/// tone ramp from the light.
#[test]
fn gpu_matches_the_reference_with_calibration_and_interleaved_fading() {
    let ctx = common::validated_context();
    let (w, h) = (160, 120);
    let mut renderer = Renderer::new(&ctx, w, h).unwrap();
    let plane = PlaneView {
        tilt_deg: 50.0,
        ..PlaneView::default()
    };
    for (preset, fade, interleave) in [
        (Preset::Pencil, Fade::Interleaved, 0.25),
        (Preset::Ink, Fade::Interleaved, 0.6),
        (Preset::Sparse, Fade::Sequential, 0.25),
    ] {
        let (style, look) = preset.style(16, 2).unwrap();
        let mut settings = HatchSettings::default();
        settings.apply_look(&look);
        settings.tone_fade = fade;
        settings.lod_fade = fade;
        settings.interleave = interleave;
        // A light grazing the plane: tones across the whole range, the fill included.
        settings.light_dir = [0.0, 1.0, 0.25];
        settings.ambient = 0.0;
        // Analytic level of detail (the plane's reference follows either mode).
        settings.lod = LodMode::Analytic;
        let gpu = render_plane(&ctx, &mut renderer, &plane, &style, &settings, (w, h));
        let reference =
            reference::render_plane(&plane, &style, renderer.stroke_textures(), &settings, w, h);
        let label = format!("{} {} {interleave}", preset.name(), fade.name());
        let cmp = common::compare_with_reference("tone", &label, &gpu, &reference);
        assert!(common::within_tolerance(&cmp), "{label}: {cmp:?}");
    }
    renderer.destroy(&ctx);
    common::assert_validation_clean(&ctx);
}

/// Interleaved fading keeps the given fraction of a layer's strokes in transition
/// at every tone of its range (batches of round(q N) strokes), and its two ends
/// are one stroke at a time and all strokes at once.
#[test]
fn interleaved_fading_keeps_a_constant_fraction_in_transition() {
    let n = 64usize;
    let settings = HatchSettings {
        tone_fade: Fade::Interleaved,
        ..HatchSettings::default()
    };
    for q in [0.0, 0.125, 0.25, 0.5, 1.0] {
        let settings = HatchSettings {
            interleave: q,
            ..settings
        };
        let batch = ((q * n as f64).round() as usize).clamp(1, n);
        let style = Style::cross_hatch(n as u64, 1, 1).unwrap();
        for step in 1..200 {
            let a = f64::from(step) / 200.0;
            let fades = reference::seed_fades(&style.layers[0], &settings, a);
            let moving = fades.iter().filter(|&&f| f > 0.0 && f < 1.0).count();
            // Exactly one batch moves, except on a batch boundary.
            assert!(
                moving == batch || moving == 0,
                "q {q} a {a}: {moving} of {n} in transition"
            );
        }
    }
}

/// The lit teapot: per bin of the lighting's tone, the mean ink of the pixels in
/// it is within 0.05 of the bin's mean tone, and the highlights (tone 0) are paper
/// white.
#[test]
fn teapot_ink_follows_the_light_with_white_highlights() {
    let ctx = common::validated_context();
    let (w, h) = (480, 360);
    let scene = Scene::load(&SceneSource::Teapot { level: 12 }).unwrap();
    // Half an octave and more in from the framing view, which fits the whole
    // bounding sphere: the teapot as large as the earlier default view drew it,
    // where this test was measured.
    let camera = scene.camera(w, h, 0.7, 0.0, 0.0);
    let (style, look) = Preset::Pencil.style(64, 1).unwrap();
    let mut settings = HatchSettings {
        light_dir: [0.2, -1.0, 1.2],
        ambient: 0.25,
        base_color: scene.base_color,
        ..HatchSettings::default()
    };
    settings.apply_look(&look);
    let mut renderer = Renderer::new(&ctx, w, h).unwrap();
    let mesh = common::Uploaded::new(&ctx, &scene.mesh, None, "teapot");
    let draw = mesh.draw();
    let image = renderer
        .render(&ctx, &draw, &style, &camera, &settings)
        .unwrap()
        .image;
    let reference = ReferenceMesh::new(&scene.mesh, DMat4::IDENTITY).unwrap();
    let tones = reference.tones(&camera, &settings);
    const BINS: usize = 10;
    let mut sum_tone = [0.0f64; BINS];
    let mut sum_ink = [0.0f64; BINS];
    let mut count = [0usize; BINS];
    let (mut highlight, mut white) = (0usize, 0usize);
    for (i, tone) in tones.iter().enumerate() {
        let Some(t) = *tone else { continue };
        let grey = image.as_raw()[4 * i];
        if t <= 0.0 {
            highlight += 1;
            white += usize::from(grey == 255);
            continue;
        }
        let b = ((t * BINS as f64) as usize).min(BINS - 1);
        sum_tone[b] += t;
        sum_ink[b] += 1.0 - f64::from(grey) / 255.0;
        count[b] += 1;
    }
    let mut report = Vec::new();
    for b in 0..BINS {
        if count[b] < 1000 {
            continue;
        }
        let (t, ink) = (sum_tone[b] / count[b] as f64, sum_ink[b] / count[b] as f64);
        report.push(format!(
            "tone {t:.3}: ink {ink:.3} over {} pixels",
            count[b]
        ));
        assert!((ink - t).abs() <= 0.05, "{}", report.join("\n"));
    }
    assert!(report.len() >= 4, "too few populated tone bins: {report:?}");
    assert!(
        highlight >= 100,
        "the view shows a highlight ({highlight} pixels)"
    );
    assert!(
        white as f64 >= 0.98 * highlight as f64,
        "{white} of {highlight} highlight pixels are white"
    );
    // The calibration the renderer used is the one the reference computes.
    let cal = Calibration::of(&style, renderer.stroke_textures(), &settings);
    assert!(cal.max_ink().unwrap() >= 0.9);
    eprintln!("{}", report.join("\n"));
    renderer.destroy(&ctx);
    common::assert_validation_clean(&ctx);
}

/// `rptam tone --levels` outside -16 to 32 is refused by name, before any GPU
/// work; a negative level parses.
#[test]
fn tone_levels_out_of_range_are_refused() {
    let out = common::rptam()
        .args(["tone", "--levels", "0,33"])
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("invalid --levels 33: expected -16 to 32"),
        "{err}"
    );
    let out = common::rptam()
        .args(["tone", "--levels", "-17"])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("invalid --levels -17"), "{err}");
}
