//! The f64 reference of the analytic plane: each pixel's UV from the exact
//! ray-plane intersection, its level of detail as `settings.lod` says: from the
//! exact projection of the tangent frame (analytic), or from the UV differences
//! across the pixel's 2x2 quad (derivatives: `dFdxFine`, `dFdyFine`), each quad
//! pixel's UV where its ray meets the plane z = 0, also outside the drawn quad,
//! as the GPU evaluates helper pixels (the mesh reference does the same).

use glam::{DVec2, DVec3};

use super::{shade_point_with, ReferenceImage};
use crate::gpu::layout::LodMode;
use crate::method::calibration::Calibration;
use crate::method::settings::HatchSettings;
use crate::method::shading::Footprint;
use crate::method::shading::SurfacePoint;
use crate::method::stroke::StrokeTexture;
use crate::method::style::Style;
use crate::scene::camera::PixelRays;
use crate::scene::plane::PlaneView;

/// Renders the plane scene in f64.
pub fn render_plane(
    view: &PlaneView,
    style: &Style,
    strokes: &[StrokeTexture],
    settings: &HatchSettings,
    width: u32,
    height: u32,
) -> ReferenceImage {
    let camera = view.camera(width, height);
    let rays = camera.rays();
    let calibration = Calibration::of(style, strokes, settings);
    let pixels = super::rows::pixels(width, height, |x, y| {
        let (fx, fy) = (f64::from(x), f64::from(y));
        let centre = view.hit(&rays, fx, fy);
        let corners = [(-0.5, -0.5), (0.5, -0.5), (-0.5, 0.5), (0.5, 0.5)];
        let decidable = corners
            .iter()
            .all(|(dx, dy)| view.hit(&rays, fx + dx, fy + dy).is_some() == centre.is_some());
        let value = match centre {
            None => 1.0,
            Some(p) => shade_point_with(
                style,
                strokes,
                settings,
                &calibration,
                &camera,
                &plane_point(view, p),
                DVec2::ZERO,
                match settings.lod {
                    LodMode::Analytic => Footprint::Analytic,
                    LodMode::Derivatives => quad_derivatives(view, &rays, x, y),
                },
            ),
        };
        (value, decidable, centre.is_some())
    });
    let value = pixels.iter().map(|p| p.0).collect();
    let decidable = pixels.iter().map(|p| p.1).collect();
    let covered = pixels.iter().map(|p| p.2).collect();
    ReferenceImage {
        width,
        height,
        value,
        decidable,
        covered,
    }
}

/// The fine UV derivatives the GPU takes at pixel (x, y): differences across the
/// pixel's 2x2 quad along its row and its column, between the points where the
/// rays through the pixel centres meet the plane z = 0 (unbounded: a quad's other
/// pixels are evaluated on the plane of the drawn triangle even where they lie
/// outside it), times the UV scale (the target's UV offset cancels). Zero where a
/// ray runs along the plane, which the level's clamp turns into the limit, as the
/// shader's.
fn quad_derivatives(view: &PlaneView, rays: &PixelRays<'_>, x: u32, y: u32) -> Footprint {
    let (fx, fy) = (f64::from(x), f64::from(y));
    let (x0, y0) = (f64::from(x & !1), f64::from(y & !1));
    let at = |x: f64, y: f64| {
        let (origin, dir) = rays.through(x, y);
        let p = origin - dir * (origin.z / dir.z);
        p.is_finite().then_some(DVec2::new(p.x, p.y))
    };
    let diff = |p: Option<DVec2>, q: Option<DVec2>| match (p, q) {
        (Some(p), Some(q)) => (q - p) * view.uv_scale,
        _ => DVec2::ZERO,
    };
    Footprint::Derivatives {
        duv_dx: diff(at(x0, fy), at(x0 + 1.0, fy)),
        duv_dy: diff(at(fx, y0), at(fx, y0 + 1.0)),
    }
}

/// The plane scene's surface point at `p` (on the plane z = 0): its UV and the
/// tangents `dP/du`, `dP/dv` from the view's UV scale, a white vertex colour.
pub(super) fn plane_point(view: &PlaneView, p: DVec3) -> SurfacePoint {
    let t = 1.0 / view.uv_scale;
    SurfacePoint {
        world: p,
        normal: DVec3::Z,
        uv: view.uv_at(DVec2::new(p.x, p.y)),
        tangent_u: DVec3::new(t, 0.0, 0.0),
        tangent_v: DVec3::new(0.0, t, 0.0),
        color: DVec3::ONE,
    }
}
