//! A default camera for a model.

use glam::DVec3;

/// The direction from the target to the eye: a 3/4 view from the front right, above.
const VIEW_DIRECTION: [f64; 3] = [1.0, -1.4, 0.9];

/// How far the bounding sphere's outline reaches towards the image border, as a
/// fraction of the half width or half height (whichever is smaller): 0.9 leaves
/// 5% of the image's smaller side free on both edges, more than the 2% that
/// `tests/framing.rs` asserts (rasterization covers a pixel that the outline only
/// touches, and an outline adds its width).
pub const FIT: f64 = 0.9;

/// A camera that frames the sphere of `radius` around `centre`.
///
/// Convention: right-handed, **z up**. The eye looks from the direction
/// `normalize(1, -1.4, 0.9)` (front right, above) at `centre`, far enough that
/// the sphere's outline (a circle about the image centre, of angular radius
/// `asin(radius / distance)`) reaches [`FIT`] of the way to the nearer image
/// border in both the vertical field of view `fov_y_rad` and the horizontal one
/// derived from `aspect` (width / height); any orbit about `centre` at that
/// distance keeps it so. Build the view with `look_at_rh(eye, target, up = +z)`.
/// `near` and `far` enclose the sphere (`near = 0.5 (distance - radius)`;
/// `far = distance + 2 radius`).
///
/// The fit is relative: a sphere of any size (1e-300 to 1e300) gets the same
/// view, scaled. Never panics and always returns finite values: a non-finite
/// centre counts as the origin, a radius that is not positive and finite as
/// `1e-3 max(1, |centre|)`, a field of view outside (0, pi) is clamped, and a
/// non-positive or non-finite `aspect` counts as 1. Where the distance would
/// overflow, the unit sphere around the origin is framed.
///
/// Returns `(eye, near, far)`.
pub fn frame_camera(
    centre: [f64; 3],
    radius: f64,
    fov_y_rad: f64,
    aspect: f64,
) -> ([f64; 3], f64, f64) {
    let centre = DVec3::from_array(centre);
    let centre = if centre.is_finite() {
        centre
    } else {
        DVec3::ZERO
    };
    let radius = if radius.is_finite() && radius > 0.0 {
        radius
    } else {
        1e-3 * centre.length().max(1.0)
    };
    let fov_y = if fov_y_rad.is_finite() {
        fov_y_rad.clamp(1e-3, std::f64::consts::PI - 1e-3)
    } else {
        1.0
    };
    let aspect = if aspect.is_finite() && aspect > 0.0 {
        aspect
    } else {
        1.0
    };
    // tan of the half fields; the outline's half angle has FIT of the smaller.
    let half_tan = (fov_y * 0.5).tan() * aspect.min(1.0);
    let outline = (FIT * half_tan).atan();
    let distance = radius / outline.sin();
    let eye = centre + DVec3::from_array(VIEW_DIRECTION).normalize() * distance;
    let near = 0.5 * (distance - radius);
    let far = distance + 2.0 * radius;
    if !(eye.is_finite() && far.is_finite() && near > 0.0) {
        // A sphere so large that the distances overflow.
        return frame_camera([0.0; 3], 1.0, fov_y, aspect);
    }
    (eye.to_array(), near, far)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frames_the_sphere() {
        for (fov, aspect) in [
            (0.8, 16.0 / 9.0),
            (0.8, 0.5),
            (1.2, 1.0),
            (0.7, 8.0),
            (0.7, 0.1),
        ] {
            for radius in [1e-9, 2.5, 1e9] {
                let c = DVec3::new(0.2, 0.0, 1.575) * radius;
                let (eye, near, far) = frame_camera(c.to_array(), radius, fov, aspect);
                let d = DVec3::from_array(eye) - c;
                assert!(d.x > 0.0 && d.y < 0.0 && d.z > 0.0);
                let fov_x = 2.0 * ((fov / 2.0f64).tan() * aspect).atan();
                // The outline's half angle, and FIT of the smaller half field.
                let outline = (radius / d.length()).asin();
                let half = (fov / 2.0f64).min(fov_x / 2.0);
                assert!(
                    (outline.tan() - FIT * half.tan()).abs() < 1e-12,
                    "{fov} {aspect} {radius}"
                );
                assert!(near > 0.0 && near < d.length() - radius && far > d.length() + radius);
            }
        }
    }

    #[test]
    fn degenerate_inputs_stay_finite() {
        for (centre, radius, fov, aspect) in [
            ([0.0; 3], 0.0, 0.8, 1.0),
            ([f64::NAN; 3], f64::NAN, f64::NAN, -1.0),
            ([1.0; 3], -1.0, 10.0, f64::INFINITY),
            ([1e300; 3], 1e300, 0.0, 0.0),
            ([0.0; 3], f64::MAX, 0.8, 1.0),
        ] {
            let (eye, near, far) = frame_camera(centre, radius, fov, aspect);
            assert!(eye.iter().all(|x| x.is_finite()), "{eye:?}");
            assert!(
                near.is_finite() && far.is_finite() && near > 0.0 && far > near,
                "{near} {far}"
            );
        }
    }
}
