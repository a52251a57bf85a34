//! A default camera for a model.

use glam::DVec3;

/// The direction from the target to the eye: a 3/4 view from the front right, above.
const VIEW_DIRECTION: [f64; 3] = [1.0, -1.4, 0.9];

/// A camera that frames the bounding sphere of `bounds` (`(min, max)` corners).
///
/// Convention: right-handed, **z up**. The eye looks from the direction
/// `normalize(1, -1.4, 0.9)` (front right, above) at the centre of the bounding box,
/// far enough that the bounding sphere (the box's circumscribed sphere) fits with a
/// 5 % margin in both the vertical field of view `fov_y_rad` and the horizontal one
/// derived from `aspect` (width / height). Build the view with
/// `look_at_rh(eye, target, up = +z)`. `near` and `far` enclose the sphere
/// (`near = 0.5 (distance - radius)`, at least `distance / 1000`;
/// `far = distance + 2 radius`).
///
/// Never panics and always returns finite values: non-finite or inverted bounds are
/// treated as the unit cube around the origin, a zero-size box as a sphere of radius
/// 1e-3, a field of view outside (0, pi) is clamped, and a non-positive or
/// non-finite `aspect` counts as 1.
///
/// Returns `(eye, target, near, far)`.
pub fn frame_camera(
    bounds: ([f64; 3], [f64; 3]),
    fov_y_rad: f64,
    aspect: f64,
) -> ([f64; 3], [f64; 3], f64, f64) {
    let (lo, hi) = (DVec3::from_array(bounds.0), DVec3::from_array(bounds.1));
    let (lo, hi) = if lo.is_finite() && hi.is_finite() && lo.cmple(hi).all() {
        (lo, hi)
    } else {
        (DVec3::splat(-1.0), DVec3::splat(1.0))
    };
    let centre = (lo + hi) * 0.5;
    let radius = ((hi - lo).length() * 0.5).max(1e-3);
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
    let fov_x = 2.0 * ((fov_y * 0.5).tan() * aspect).atan();
    let half = 0.5 * fov_y.min(fov_x);
    let distance = 1.05 * radius / half.sin();
    let eye = centre + DVec3::from_array(VIEW_DIRECTION).normalize() * distance;
    let near = (0.5 * (distance - radius)).max(distance * 1e-3);
    let far = distance + 2.0 * radius;
    if !(eye.is_finite() && far.is_finite()) {
        // Bounds so large that the distances overflow.
        return frame_camera(([-1.0; 3], [1.0; 3]), fov_y, aspect);
    }
    (eye.to_array(), centre.to_array(), near, far)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frames_the_sphere() {
        let bounds = ([-3.0, -2.0, 0.0], [3.4, 2.0, 3.15]);
        for (fov, aspect) in [(0.8, 16.0 / 9.0), (0.8, 0.5), (1.2, 1.0)] {
            let (eye, target, near, far) = frame_camera(bounds, fov, aspect);
            let (e, t) = (DVec3::from_array(eye), DVec3::from_array(target));
            assert!((t - DVec3::new(0.2, 0.0, 1.575)).length() < 1e-12);
            let d = e - t;
            assert!(d.x > 0.0 && d.y < 0.0 && d.z > 0.0);
            let r = (DVec3::from_array(bounds.1) - DVec3::from_array(bounds.0)).length() / 2.0;
            let fov_x = 2.0 * ((fov / 2.0f64).tan() * aspect).atan();
            // The sphere subtends less than the smaller field of view.
            assert!((r / d.length()).asin() * 2.0 < fov.min(fov_x));
            assert!(near > 0.0 && near < d.length() - r && far > d.length() + r);
        }
    }

    #[test]
    fn degenerate_inputs_stay_finite() {
        for (bounds, fov, aspect) in [
            (([0.0; 3], [0.0; 3]), 0.8, 1.0),
            (([f64::NAN; 3], [1.0; 3]), f64::NAN, -1.0),
            (([1.0; 3], [-1.0; 3]), 10.0, f64::INFINITY),
            (([0.0; 3], [1e300; 3]), 0.0, 0.0),
            (([-1e308; 3], [1e308; 3]), 0.8, 1.0),
        ] {
            let (eye, target, near, far) = frame_camera(bounds, fov, aspect);
            assert!(
                eye.iter().chain(&target).all(|x| x.is_finite()),
                "{eye:?} {target:?}"
            );
            assert!(
                near.is_finite() && far.is_finite() && near > 0.0 && far > near,
                "{near} {far}"
            );
        }
    }
}
