//! The f64 reference of the analytic plane: each pixel's UV from the exact
//! ray-plane intersection, its level of detail from the exact projection of the
//! tangent frame (the GPU's analytic mode).

use glam::{DVec2, DVec3};

use super::{shade_point, ReferenceImage, SurfacePoint};
use crate::method::calibration::Calibration;
use crate::method::stroke::StrokeTexture;
use crate::method::style::Style;
use crate::passes::hatch::HatchSettings;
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
    let mut value = Vec::with_capacity((width * height) as usize);
    let mut decidable = Vec::with_capacity((width * height) as usize);
    let mut covered = Vec::with_capacity((width * height) as usize);
    for y in 0..height {
        for x in 0..width {
            let (fx, fy) = (f64::from(x), f64::from(y));
            let centre = view.hit(&rays, fx, fy);
            let corners = [(-0.5, -0.5), (0.5, -0.5), (-0.5, 0.5), (0.5, 0.5)];
            decidable.push(
                corners.iter().all(|(dx, dy)| {
                    view.hit(&rays, fx + dx, fy + dy).is_some() == centre.is_some()
                }),
            );
            covered.push(centre.is_some());
            value.push(match centre {
                None => 1.0,
                Some(p) => shade_point(
                    style,
                    strokes,
                    settings,
                    &calibration,
                    &camera,
                    &plane_point(view, p),
                ),
            });
        }
    }
    ReferenceImage {
        width,
        height,
        value,
        decidable,
        covered,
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
