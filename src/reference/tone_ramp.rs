//! Tone reproduction measurements: the plane rendered at a constant target tone
//! with a chosen level-of-detail fraction and tilt, and the mean ink of the image
//! (`rptam tone`, the calibration tests).

use glam::DVec2;

use crate::method::settings::HatchSettings;
use crate::method::style::Style;
use crate::scene::plane::PlaneView;

/// Vertical field of view of the measuring camera, degrees: narrow, so that the
/// level of detail is nearly the same over the measured part of the image.
const FOV_Y_DEG: f64 = 10.0;

/// How the plane is seen for one measurement.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct RampView {
    /// Angle between the view axis and the plane normal, degrees.
    pub tilt_deg: f64,
    /// The level-of-detail fraction `m` at the image centre, along the plane's
    /// direction perpendicular to the tilt (the other direction is foreshortened
    /// by `1 / cos(tilt)`).
    pub lod_fraction: f64,
}

impl RampView {
    /// The plane view for a `height`-pixel image of `style`: the camera distance
    /// puts the level of detail at `lod_fraction` (level `M = log2(uv per pixel /
    /// F)` at the centre).
    pub fn plane(&self, style: &Style, height: u32) -> PlaneView {
        let half = (FOV_Y_DEG.to_radians() * 0.5).tan();
        // uv per pixel at the centre = 2 d tan(fov / 2) / H (uv_scale 1).
        let distance = style.density * f64::from(height) * self.lod_fraction.exp2() / (2.0 * half);
        PlaneView {
            tilt_deg: self.tilt_deg,
            distance,
            roll_deg: 0.0,
            uv_scale: 1.0,
            target: DVec2::new(0.37, 0.21),
            fov_y_deg: FOV_Y_DEG,
            absolute_uv: false,
        }
    }
}

impl RampView {
    /// The centred part of a `size`-pixel image that holds a whole number of
    /// seed-space periods (two seed tiles: every seed and survivor parity) in each
    /// direction, where the mean ink is measured: (width, height) in pixels.
    pub fn measured_region(&self, style: &Style, size: u32) -> (u32, u32) {
        // Pixels per period across the tilt; along it, foreshortened.
        let across = 2.0 / (style.density * self.lod_fraction.exp2());
        let along = across * self.tilt_deg.to_radians().cos();
        let fit = |period: f64| {
            let k = (f64::from(size) / period).floor().max(1.0);
            ((k * period).round() as u32).min(size)
        };
        (fit(across), fit(along))
    }
}

/// `settings` lit so that every point of the plane has tone `tone`: white base
/// colour, the light in the plane (no diffuse or highlight term), ambient
/// `1 - tone`.
pub fn constant_tone(settings: &HatchSettings, tone: f64) -> HatchSettings {
    HatchSettings {
        base_color: [1.0; 3],
        light_dir: [1.0, 0.0, 0.0],
        ambient: (1.0 - tone).clamp(0.0, 1.0),
        ..*settings
    }
}

/// Mean ink (1 - grey) of the centred `region` (width, height) of an image.
pub fn mean_ink(image: &image::RgbaImage, region: (u32, u32)) -> f64 {
    let (w, h) = image.dimensions();
    let (rw, rh) = (region.0.min(w), region.1.min(h));
    let (x0, y0) = ((w - rw) / 2, (h - rh) / 2);
    let (x1, y1) = (x0 + rw, y0 + rh);
    let mut sum = 0.0;
    let mut n = 0u64;
    for y in y0..y1 {
        for x in x0..x1 {
            sum += 1.0 - f64::from(image.get_pixel(x, y).0[0]) / 255.0;
            n += 1;
        }
    }
    sum / n.max(1) as f64
}
