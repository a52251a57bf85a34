//! The CPU f64 references of the hatching pass: the analytic plane
//! ([`render_plane`]) and any triangle mesh ([`ReferenceMesh`]).
//!
//! Both find each pixel's surface point exactly and shade it here with
//! [`shade_point`], which repeats `shaders/include/hatching.glsl` step by step,
//! including the bilinear lookup of the (f16-quantized) stroke texture at the same
//! mip level.

pub mod coherence;
pub mod coverage;
mod edges;
mod mesh;
pub mod outline;
mod plane;
mod rows;
#[doc(hidden)]
pub mod tone_ramp;
pub mod work;

pub use mesh::ReferenceMesh;
use plane::plane_point;
pub use plane::render_plane;
// The CPU mirror of the shading moved to `method::shading`; its old paths here stay.
#[doc(hidden)]
pub use crate::method::shading::{
    fade_in, level_analytic, level_from_derivatives, seed_fades, shade_layer, tone, Footprint,
    SurfacePoint,
};

use glam::DVec2;

use crate::method::calibration::Calibration;
use crate::method::settings::HatchSettings;
use crate::method::shading::{seed_space, shade_layer_range};
use crate::method::stroke::StrokeTexture;
use crate::method::style::Style;
use crate::scene::camera::Camera;

/// A reference image: intensity in [0, 1] per pixel, which pixels show the surface,
/// and which pixels are decidable: not within a pixel of an edge where
/// rasterization rules decide what the pixel shows (the plane's border; a mesh's
/// silhouettes and UV seams).
#[derive(Clone, Debug)]
pub struct ReferenceImage {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// Intensity per pixel, row-major, row 0 at the top.
    pub value: Vec<f64>,
    /// False where the comparison leaves the pixel out: it straddles the plane's
    /// edge; for meshes also background pixels, those within a pixel of a
    /// silhouette or a UV seam and, with derivative LOD, those the rasterizer may
    /// give to either of two triangles whose values differ.
    pub decidable: Vec<bool>,
    /// True where the ray through the pixel centre meets the surface.
    pub covered: Vec<bool>,
}

/// Shades one surface point (the fragment shader's `main` with analytic LOD), with
/// the style's tone calibration ([`Calibration::of`]).
pub fn shade_point(
    style: &Style,
    strokes: &[StrokeTexture],
    settings: &HatchSettings,
    calibration: &Calibration,
    camera: &Camera,
    point: &SurfacePoint,
) -> f64 {
    shade_point_with(
        style,
        strokes,
        settings,
        calibration,
        camera,
        point,
        DVec2::ZERO,
        Footprint::Analytic,
    )
}

/// Shades one surface point with the level of detail from `footprint` (the
/// fragment shader's `main`). The point's UV is `uv_origin + point.uv`, added in
/// seed space as the shader adds its origin: each part scaled by the level's power
/// of two and reduced mod 2 exactly, so a small `point.uv` next to a large origin
/// keeps all its bits however fine the level. The tone goes through the style's
/// calibration ([`Calibration::of`]`(style, strokes, settings)`).
#[allow(clippy::too_many_arguments)]
pub fn shade_point_with(
    style: &Style,
    strokes: &[StrokeTexture],
    settings: &HatchSettings,
    calibration: &Calibration,
    camera: &Camera,
    point: &SurfacePoint,
    uv_origin: DVec2,
    footprint: Footprint,
) -> f64 {
    let t = tone(
        point.normal,
        point.color,
        camera.toward_eye(point.world),
        settings,
    );
    if t <= 0.0 {
        return 1.0;
    }
    let t_target = t;
    let t = calibration.warp(t);
    let mut c = 1.0;
    for (l, (layer, stroke)) in style.layers.iter().zip(strokes).enumerate() {
        let a = crate::method::calibration::tone_fraction(t, layer.tone_range);
        if a <= 0.0 {
            continue;
        }
        let (s, co) = layer.angle_deg.to_radians().sin_cos();
        let h = DVec2::new(-s, co);
        let (density, limit) = (style.density, settings.level_limit);
        let level = match footprint {
            Footprint::Analytic => level_analytic(camera, point, h, density, limit),
            Footprint::Derivatives { duv_dx, duv_dy } => {
                level_from_derivatives(duv_dx, duv_dy, h, density, limit)
            }
        };
        let (m, xs) = seed_space(level, uv_origin, point.uv);
        let a = calibration.drive(l, level.floor(), a, m);
        c = shade_layer(
            c,
            layer,
            stroke,
            style.density,
            xs,
            level.floor(),
            m,
            a,
            settings,
        );
    }
    c * (1.0 - calibration.fill(t_target))
}

/// How a GPU image compares with a reference, over the decidable pixels.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct Comparison {
    /// Pixels compared.
    pub pixels: usize,
    /// Pixels whose centre shows the surface.
    pub covered: usize,
    /// Covered pixels left out (within a pixel of an edge, silhouette or UV seam).
    pub excluded: usize,
    /// `excluded / covered`.
    pub excluded_fraction: f64,
    /// Fraction within 2/255.
    pub within_2: f64,
    /// Mean absolute error in units of 1/255.
    pub mean_abs: f64,
    /// Largest error in units of 1/255.
    pub max_abs: f64,
}

/// Compares the red channel of `gpu` with `reference`.
pub fn compare(gpu: &image::RgbaImage, reference: &ReferenceImage) -> Comparison {
    let mut n = 0usize;
    let (mut within, mut sum, mut max) = (0usize, 0.0f64, 0.0f64);
    let (mut covered, mut excluded) = (0usize, 0usize);
    for (i, p) in gpu.pixels().enumerate() {
        covered += usize::from(reference.covered[i]);
        if !reference.decidable[i] {
            excluded += usize::from(reference.covered[i]);
            continue;
        }
        let err = (f64::from(p.0[0]) - reference.value[i] * 255.0).abs();
        n += 1;
        within += usize::from(err <= 2.0);
        sum += err;
        max = max.max(err);
    }
    let n_f = n.max(1) as f64;
    Comparison {
        pixels: n,
        covered,
        excluded,
        excluded_fraction: excluded as f64 / covered.max(1) as f64,
        within_2: within as f64 / n_f,
        mean_abs: sum / n_f,
        max_abs: max,
    }
}

/// Compares two GPU images (red channel), in units of 1/255: the largest difference.
pub fn max_difference(a: &image::RgbaImage, b: &image::RgbaImage) -> u8 {
    a.pixels()
        .zip(b.pixels())
        .map(|(p, q)| p.0[0].abs_diff(q.0[0]))
        .max()
        .unwrap_or(0)
}

/// The reference as an 8-bit image.
pub fn to_image(reference: &ReferenceImage) -> image::RgbaImage {
    image::RgbaImage::from_fn(reference.width, reference.height, |x, y| {
        let v = (reference.value[(y * reference.width + x) as usize] * 255.0)
            .round()
            .clamp(0.0, 255.0) as u8;
        image::Rgba([v, v, v, 255])
    })
}

/// A difference image: grey where equal, red where the GPU is darker, blue where
/// lighter, intensity x8; undecidable pixels in green.
pub fn diff_image(gpu: &image::RgbaImage, reference: &ReferenceImage) -> image::RgbImage {
    image::RgbImage::from_fn(reference.width, reference.height, |x, y| {
        let i = (y * reference.width + x) as usize;
        if !reference.decidable[i] {
            return image::Rgb([0, 160, 0]);
        }
        let d = f64::from(gpu.get_pixel(x, y).0[0]) - reference.value[i] * 255.0;
        let amp = (d.abs() * 8.0).min(255.0) as u8;
        if d < 0.0 {
            image::Rgb([128u8.saturating_add(amp / 2), 128 - amp / 2, 128 - amp / 2])
        } else {
            image::Rgb([128 - amp / 2, 128 - amp / 2, 128u8.saturating_add(amp / 2)])
        }
    })
}

/// A stroke instance covering a point: which layer, its centre in UV, and its ink
/// there. Used to measure that strokes stay glued to the surface under zoom.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StrokeHit {
    /// Layer index.
    pub layer: usize,
    /// Centre of the stroke instance in UV.
    pub centre_uv: DVec2,
    /// Ink the stroke puts at the point (0..1).
    pub ink: f64,
}

/// The strokes covering UV point `uv` at nesting level `level` of every layer
/// whose tone is reached (brute force, f64): the same evaluation as
/// [`shade_layer`], reporting each contributing instance instead of compositing.
pub fn strokes_at(
    style: &Style,
    strokes: &[StrokeTexture],
    settings: &HatchSettings,
    uv: DVec2,
    levels: &[f64],
    tone: f64,
) -> Vec<StrokeHit> {
    let mut hits = Vec::new();
    let calibration = Calibration::of(style, strokes, settings);
    let tone = calibration.warp(tone);
    for (l, (layer, stroke)) in style.layers.iter().zip(strokes).enumerate() {
        let a = crate::method::calibration::tone_fraction(tone, layer.tone_range);
        if a <= 0.0 {
            continue;
        }
        let n = levels[l].floor();
        let m = levels[l] - n;
        let a = calibration.drive(l, n, a, m);
        let scale_uv = 2f64.powi(n as i32);
        let xs_full = uv / scale_uv;
        let base = 2.0 * (xs_full * 0.5).floor();
        let xs = xs_full - base;
        for i in 0..layer.seeds.len() {
            let seed = DVec2::from(layer.seeds.seed_f64(i));
            let delta = xs - seed + 0.5;
            let w = delta.floor();
            // The ink of seed i alone.
            let c = shade_layer_range(
                1.0,
                layer,
                stroke,
                style.density,
                xs,
                n,
                m,
                a,
                settings,
                i..i + 1,
            );
            if c < 1.0 {
                hits.push(StrokeHit {
                    layer: l,
                    centre_uv: (seed + w + base) * scale_uv,
                    ink: 1.0 - c,
                });
            }
        }
    }
    hits
}
