//! The TAM and DST baselines drawn from the style: their mean ink equals the target
//! tone (as the hatching's calibration makes it, tests/tone.rs), and a layer's angle
//! or stroke size reaches their images (it did not when they had a fixed look).

mod common;

use rptam::baseline::{tam::TamDesc, BaselineKind, BaselineRenderer};
use rptam::gpu::Context;
use rptam::hatch::HatchSettings;
use rptam::plane::PlaneView;
use rptam::style::{Preset, Style};
use rptam::tone_ramp::{self, RampView};

const SIZE: u32 = 192;

fn render(
    ctx: &Context,
    baselines: &mut BaselineRenderer,
    kind: BaselineKind,
    plane: &PlaneView,
    style: &Style,
    settings: &HatchSettings,
) -> image::RgbaImage {
    let mesh = common::Uploaded::plane(ctx, plane);
    let draw = mesh.draw();
    baselines
        .render(ctx, kind, &draw, style, &plane.camera(SIZE, SIZE), settings)
        .unwrap()
        .image
}

fn tone_case(kind: BaselineKind, preset: Preset) {
    let ctx = common::validated_context();
    let mut baselines = BaselineRenderer::new(&ctx, SIZE, SIZE, &TamDesc::default()).unwrap();
    let (style, look) = preset.style(64, 1).unwrap();
    let mut settings = HatchSettings::default();
    settings.apply_look(&look);
    let mut worst: f64 = 0.0;
    let mut report = Vec::new();
    for lod_fraction in [0.25, 0.75] {
        let view = RampView {
            tilt_deg: 0.0,
            lod_fraction,
        };
        let plane = view.plane(&style, SIZE);
        for tone in [0.15, 0.35, 0.55, 0.75, 0.95] {
            let lit = tone_ramp::constant_tone(&settings, tone);
            let image = render(&ctx, &mut baselines, kind, &plane, &style, &lit);
            let ink = tone_ramp::mean_ink(&image, view.measured_region(&style, SIZE));
            report.push(format!("m {lod_fraction} tone {tone}: {ink:.3}"));
            worst = worst.max((ink - tone).abs());
        }
    }
    eprintln!("{kind:?} {preset:?}: {}", report.join(", "));
    assert!(
        worst <= 0.02,
        "{kind:?} {preset:?}: worst tone error {worst:.3}"
    );
    baselines.destroy(&ctx);
    common::assert_validation_clean(&ctx);
}

#[test]
fn tam_mean_ink_equals_the_tone() {
    tone_case(BaselineKind::Tam, Preset::Pencil);
}

#[test]
fn dst_mean_ink_equals_the_tone() {
    tone_case(BaselineKind::Dst, Preset::Pencil);
}

#[test]
fn dst_mean_ink_equals_the_tone_with_the_ink_preset() {
    tone_case(BaselineKind::Dst, Preset::Ink);
}

/// A layer's angle and its stroke size reach the image of baseline `kind`; the
/// same style twice gives the same image (so the difference is the style's).
fn baseline_follows_the_style_layers(kind: BaselineKind) {
    let ctx = common::validated_context();
    let mut baselines = BaselineRenderer::new(
        &ctx,
        SIZE,
        SIZE,
        &TamDesc {
            levels: 2,
            ..TamDesc::default()
        },
    )
    .unwrap();
    let style = Style::cross_hatch(16, 2, 1).unwrap();
    let mut turned = style.clone();
    turned.layers[0].angle_deg += 40.0;
    let mut bigger = style.clone();
    bigger.layers[0].stroke_px = [45.0, 6.0];
    let plane = PlaneView::default();
    let lit = tone_ramp::constant_tone(&HatchSettings::default(), 0.4);
    {
        let base = render(&ctx, &mut baselines, kind, &plane, &style, &lit);
        let other = render(&ctx, &mut baselines, kind, &plane, &turned, &lit);
        let wider = render(&ctx, &mut baselines, kind, &plane, &bigger, &lit);
        let again = render(&ctx, &mut baselines, kind, &plane, &style, &lit);
        assert_eq!(base, again, "{kind:?}: the same style draws the same image");
        for (what, image) in [("angle", &other), ("stroke size", &wider)] {
            let changed = base
                .pixels()
                .zip(image.pixels())
                .filter(|(a, b)| a.0[0].abs_diff(b.0[0]) > 32)
                .count();
            assert!(
                changed > (SIZE * SIZE / 20) as usize,
                "{kind:?}: changing a layer's {what} changed {changed} pixels"
            );
        }
    }
    baselines.destroy(&ctx);
    common::assert_validation_clean(&ctx);
}

#[test]
fn tam_follows_the_style_layers() {
    baseline_follows_the_style_layers(BaselineKind::Tam);
}

#[test]
fn dst_follows_the_style_layers() {
    baseline_follows_the_style_layers(BaselineKind::Dst);
}
