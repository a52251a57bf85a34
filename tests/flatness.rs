//! Flatness, measured on rptam's own images with a stroke of known size: a
//! uniform box stroke (30x4 px, ink 0.7) drawn on the facing plane at level
//! fractions 1/8, 3/8, 5/8 and 7/8 of an octave (away from whole levels: where
//! the image holds two levels, the strokes cut where the level changes can
//! outnumber those that lie alone at this tone), each stroke that lies alone
//! measured one by one (`rptam::reference::coherence::isolated_strokes`), keeps
//! its size on screen (docs/method.md section 3: `2^m F e` in seed space is `e`
//! pixels at every `m`). Negative control: a 45 px stroke reads 1.5 times longer.

mod common;

use rptam::gpu::Context;
use rptam::hatch::{Fade, HatchSettings, Renderer};
use rptam::reference::coherence::{ink, isolated_strokes, StrokeSize};
use rptam::style::Style;
use rptam::tone_ramp::{constant_tone, RampView};

const SIDE: u32 = 384;

/// A one-layer style of `length` x 4 px uniform box strokes at 45 degrees, 64
/// seeds, F = 1/80, written next to its stroke image under `dir`.
fn box_style(dir: &std::path::Path, length: f64) -> (Style, rptam::style::StyleLook) {
    let png = dir.join("box.png");
    image::RgbaImage::from_pixel(128, 16, image::Rgba([0, 0, 0, 178]))
        .save(&png)
        .unwrap();
    let file = dir.join(format!("box-{length}.json"));
    std::fs::write(
        &file,
        format!(
            r#"{{ "density": 0.0125, "lod_fade": "interleaved",
  "layers": [ {{ "seeds": 64, "angle_deg": 45, "stroke_px": [{length}, 4],
                "tone_range": [0.0, 1.0], "stroke": "box.png" }} ] }}"#
        ),
    )
    .unwrap();
    Style::from_file(&file).unwrap()
}

/// The strokes alone in the image of `style` at level fraction `m`, at a sparse
/// tone with the strokes fading in one by one.
fn strokes_at(
    ctx: &Context,
    renderer: &mut Renderer,
    (style, look): &(Style, rptam::style::StyleLook),
    m: f64,
) -> StrokeSize {
    let mut settings = HatchSettings::default();
    settings.apply_look(look);
    let settings = HatchSettings {
        tone_fade: Fade::Sequential,
        ..constant_tone(&settings, 0.03)
    };
    let view = RampView {
        tilt_deg: 0.0,
        lod_fraction: m,
    }
    .plane(style, SIDE);
    let mesh = common::Uploaded::plane(ctx, &view);
    let image = renderer
        .render(
            ctx,
            &mesh.draw(),
            style,
            &view.camera(SIDE, SIDE),
            &settings,
        )
        .unwrap()
        .image;
    let ink = ink(&image);
    let margin = SIDE / 16;
    isolated_strokes(&ink, SIDE, (margin, margin, SIDE - margin, SIDE - margin))
        .unwrap_or_else(|| panic!("no strokes alone at m = {m}"))
}

#[test]
fn strokes_keep_their_size_on_screen_over_an_octave() {
    let ctx = common::validated_context();
    let mut renderer = Renderer::new(&ctx, SIDE, SIDE).unwrap();
    let dir = common::artifact_dir("flatness");
    let style = box_style(&dir, 30.0);
    let sizes: Vec<StrokeSize> = [0.125, 0.375, 0.625, 0.875]
        .iter()
        .map(|&m| strokes_at(&ctx, &mut renderer, &style, m))
        .collect();
    for s in &sizes {
        // The box's sides, less its half-pixel border fade.
        assert!((s.length / 30.0 - 1.0).abs() < 0.03, "{sizes:?}");
        assert!((s.width / 4.0 - 1.0).abs() < 0.12, "{sizes:?}");
        assert!(s.strokes >= 10, "{sizes:?}");
    }
    let spread = |f: fn(&StrokeSize) -> f64| {
        rptam::reference::coherence::spread(&sizes.iter().map(f).collect::<Vec<_>>())
    };
    assert!(spread(|s| s.length) < 1.02, "{sizes:?}");
    assert!(spread(|s| s.width) < 1.05, "{sizes:?}");
    // Negative control: a longer stroke reads longer.
    let long = strokes_at(&ctx, &mut renderer, &box_style(&dir, 45.0), 0.125);
    assert!(
        (long.length / sizes[0].length - 1.5).abs() < 0.05,
        "{long:?}"
    );
    renderer.destroy(&ctx);
    common::assert_validation_clean(&ctx);
}
