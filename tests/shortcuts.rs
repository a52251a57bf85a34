//! The approximations that trade error for time (`Shortcuts`): off by default, and
//! at their exact settings the same image; at other values what they drop, with
//! the coverage path still equal to brute force where both apply the shortcut.

mod common;

use rptam::gpu::Context;
use rptam::hatch::{HatchSettings, LodMode, Renderer, ShadingPath};
use rptam::method::settings::{Shortcuts, MAX_CANDIDATE_CAP};
use rptam::plane::PlaneView;
use rptam::reference;
use rptam::style::Style;

const W: u32 = 128;
const H: u32 = 96;

fn view() -> PlaneView {
    PlaneView {
        tilt_deg: 55.0,
        roll_deg: 15.0,
        ..PlaneView::default()
    }
}

fn render(
    ctx: &Context,
    renderer: &mut Renderer,
    style: &Style,
    settings: &HatchSettings,
) -> rptam::Result<image::RgbaImage> {
    let view = view();
    let mesh = common::Uploaded::plane(ctx, &view);
    let draw = mesh.draw();
    Ok(renderer
        .render(ctx, &draw, style, &view.camera(W, H), settings)?
        .image)
}

/// A dark scene (much ink), analytic level of detail so that the f64 reference
/// applies.
fn dark() -> HatchSettings {
    HatchSettings {
        lod: LodMode::Analytic,
        ambient: 0.0,
        light_dir: [0.0, 1.0, 0.3],
        ..HatchSettings::default()
    }
}

fn with(settings: &HatchSettings, shortcuts: Shortcuts) -> HatchSettings {
    HatchSettings {
        shortcuts,
        ..*settings
    }
}

/// Sum of the red channel: more ink, less light.
fn light(image: &image::RgbaImage) -> u64 {
    image.pixels().map(|p| u64::from(p.0[0])).sum()
}

#[test]
fn candidate_cap_keeps_the_lowest_ids_and_drops_ink_only_below_the_list() {
    let ctx = common::validated_context();
    let mut renderer = Renderer::new(&ctx, W, H).unwrap();
    let style = Style::cross_hatch(64, 4, 5).unwrap();
    let base = dark();
    let exact = render(&ctx, &mut renderer, &style, &base).unwrap();
    let cap = |n| {
        with(
            &base,
            Shortcuts {
                candidate_cap: Some(n),
                ..Shortcuts::default()
            },
        )
    };
    // A cap of every seed lists everything: the same image, bit for bit.
    let all = render(&ctx, &mut renderer, &style, &cap(MAX_CANDIDATE_CAP)).unwrap();
    assert_eq!(reference::max_difference(&exact, &all), 0);
    // One candidate per layer: strokes go missing (lighter), and the error
    // against the f64 reference grows.
    let one = render(&ctx, &mut renderer, &style, &cap(1)).unwrap();
    assert!(
        light(&one) > light(&exact) + u64::from(W * H),
        "a cap of 1 must drop ink: {} vs {}",
        light(&one),
        light(&exact)
    );
    assert!(
        exact
            .pixels()
            .zip(one.pixels())
            .all(|(e, o)| u16::from(o.0[0]) + 1 >= u16::from(e.0[0])),
        "dropping candidates never adds ink"
    );
    let f64_ref = reference::render_plane(&view(), &style, renderer.stroke_textures(), &base, W, H);
    let (e_exact, e_one) = (
        reference::compare(&exact, &f64_ref).mean_abs,
        reference::compare(&one, &f64_ref).mean_abs,
    );
    assert!(
        e_exact < 0.5 && e_one > 4.0 * e_exact.max(0.1),
        "{e_exact} vs {e_one}"
    );
    // Brute force lists nothing: the cap leaves it alone.
    let brute = |s: &HatchSettings| HatchSettings {
        path: ShadingPath::BruteForce,
        ..*s
    };
    let b = render(&ctx, &mut renderer, &style, &brute(&base)).unwrap();
    let b_one = render(&ctx, &mut renderer, &style, &brute(&cap(1))).unwrap();
    assert_eq!(reference::max_difference(&b, &b_one), 0);
    common::assert_validation_clean(&ctx);
    renderer.destroy(&ctx);
}

#[test]
fn saturation_stops_both_paths_at_the_same_layer() {
    let ctx = common::validated_context();
    let mut renderer = Renderer::new(&ctx, W, H).unwrap();
    let style = Style::cross_hatch(64, 4, 5).unwrap();
    let base = dark();
    let exact = render(&ctx, &mut renderer, &style, &base).unwrap();
    let saturate = |ink| {
        with(
            &base,
            Shortcuts {
                saturation: Some(ink),
                ..Shortcuts::default()
            },
        )
    };
    // Stopping at full ink changes nothing (black stays black).
    let full = render(&ctx, &mut renderer, &style, &saturate(1.0)).unwrap();
    assert_eq!(reference::max_difference(&exact, &full), 0);
    // Stopping at half ink: pixels get lighter, never darker, and the coverage
    // path still equals brute force.
    let s = saturate(0.5);
    let half = render(&ctx, &mut renderer, &style, &s).unwrap();
    let brute = HatchSettings {
        path: ShadingPath::BruteForce,
        ..s
    };
    let half_brute = render(&ctx, &mut renderer, &style, &brute).unwrap();
    assert!(reference::max_difference(&half, &half_brute) <= 1);
    assert!(
        exact
            .pixels()
            .zip(half.pixels())
            .all(|(e, h)| u16::from(h.0[0]) + 1 >= u16::from(e.0[0])),
        "stopping early never adds ink"
    );
    let lighter = exact
        .pixels()
        .zip(half.pixels())
        .filter(|(e, h)| u16::from(h.0[0]) > u16::from(e.0[0]) + 8)
        .count();
    assert!(lighter > 100, "half-ink stops must show ({lighter} pixels)");
    common::assert_validation_clean(&ctx);
    renderer.destroy(&ctx);
}

#[test]
fn shortcuts_out_of_range_are_refused_by_name() {
    let ctx = common::validated_context();
    let mut renderer = Renderer::new(&ctx, W, H).unwrap();
    let style = Style::cross_hatch(16, 4, 5).unwrap();
    let cases = [
        (
            Shortcuts {
                candidate_cap: Some(0),
                ..Shortcuts::default()
            },
            "candidate cap",
        ),
        (
            Shortcuts {
                candidate_cap: Some(MAX_CANDIDATE_CAP + 1),
                ..Shortcuts::default()
            },
            "candidate cap",
        ),
        (
            Shortcuts {
                saturation: Some(0.0),
                ..Shortcuts::default()
            },
            "saturation",
        ),
        (
            Shortcuts {
                saturation: Some(f64::NAN),
                ..Shortcuts::default()
            },
            "saturation",
        ),
    ];
    for (shortcuts, name) in cases {
        let err = render(&ctx, &mut renderer, &style, &with(&dark(), shortcuts)).unwrap_err();
        assert!(err.to_string().contains(name), "{shortcuts:?}: {err}");
    }
    common::assert_validation_clean(&ctx);
    renderer.destroy(&ctx);
}
