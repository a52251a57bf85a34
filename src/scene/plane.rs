//! The analytic scene: a textured plane under a perspective camera.
//!
//! The plane is z = 0 and `uv = (target + p.xy) * uv_scale`. Geometry is
//! camera-relative (the mesh is centred on the looked-at point), and so are the
//! mesh's UVs: they are `p.xy * uv_scale`, and `target * uv_scale` is handed to the
//! shader as the UV origin, which it adds back exactly in seed space. So neither
//! positions nor UVs lose precision as the camera zooms in.

use glam::{DVec2, DVec3};

use crate::scene::camera::{Camera, Lens, PixelRays};
use crate::scene::mesh::{Mesh, Vertex};

/// Camera placement over the plane.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlaneView {
    /// Angle between the view axis and the plane normal, degrees (0 = facing).
    pub tilt_deg: f64,
    /// Distance from the camera to the looked-at point. Zooming by 2^k divides it by 2^k.
    pub distance: f64,
    /// Rotation about the view axis, degrees.
    pub roll_deg: f64,
    /// UV units per world unit.
    pub uv_scale: f64,
    /// The looked-at point on the plane (world x, y).
    pub target: DVec2,
    /// Vertical field of view, degrees.
    pub fov_y_deg: f64,
    /// Store absolute UVs in the mesh (origin zero) instead of camera-relative
    /// ones: shows where f32 UVs run out of precision.
    pub absolute_uv: bool,
}

impl Default for PlaneView {
    fn default() -> Self {
        Self {
            tilt_deg: 0.0,
            distance: 1.3,
            roll_deg: 0.0,
            uv_scale: 1.0,
            target: DVec2::new(0.37, 0.21),
            fov_y_deg: 45.0,
            absolute_uv: false,
        }
    }
}

/// The camera distances (after the zoom) the plane is drawn at: f32 positions of
/// up to 64 distances and their squares stay normal numbers.
pub const PLANE_DISTANCE: (f64, f64) = (1e-15, 1e15);

/// The bits of the plane mesh's UV origin, a double-float of two f32 (hi + lo,
/// 24 + 24 bits), which the shader adds back in seed space.
pub const UV_ORIGIN_BITS: u32 = 48;

/// Half the side of the plane quad, in units of the camera distance.
const EXTENT: f64 = 64.0;

impl PlaneView {
    /// The camera for a `width` x `height` image.
    pub fn camera(&self, width: u32, height: u32) -> Camera {
        let tilt = self.tilt_deg.to_radians();
        let eye = DVec3::new(0.0, -tilt.sin(), tilt.cos()) * self.distance;
        let forward = -eye.normalize();
        let up0 = DVec3::new(0.0, tilt.cos(), tilt.sin());
        let roll = self.roll_deg.to_radians();
        // Rodrigues rotation of `up0` about the view axis.
        let up = up0 * roll.cos()
            + forward.cross(up0) * roll.sin()
            + forward * forward.dot(up0) * (1.0 - roll.cos());
        let lens = Lens {
            fov_y: self.fov_y_deg.to_radians(),
            near: self.distance * 0.01,
            far: self.distance * 1000.0,
        };
        Camera::look_at(eye, DVec3::ZERO, up, &lens, width, height)
    }

    /// Half the side of the plane quad.
    pub fn extent(&self) -> f64 {
        EXTENT * self.distance
    }

    /// The range of zooms, in octaves, this view can be drawn at in a
    /// `height`-pixel image without leaving what it can prove:
    ///
    /// - in: the mesh's UV origin resolves 1/64 of a pixel: a pixel's UV
    ///   footprint at the looked-at point, `distance 2^-zoom 2 tan(fov_y / 2) /
    ///   height` times the UV scale, spans 64 spacings of its UV `|target|
    ///   uv_scale` in [`UV_ORIGIN_BITS`] bits (the shader's double-float origin;
    ///   the f64 reference has 52). The default view 120 pixels high: 2^36.6;
    ///   measured against the reference there: 100% within 2/255 at 2^36,
    ///   99.95% at 2^38, 98.7% at 2^39, 91.4% at 2^40.5;
    /// - both ways: the camera distance `distance 2^-zoom` stays within
    ///   [`PLANE_DISTANCE`] (the quad's f32 positions, 64 distances across, and
    ///   the shader's squares of them stay normal f32 numbers; past them the
    ///   image was flat grey, then blank).
    ///
    /// Returns `(least, greatest)`, both finite for every positive finite
    /// distance (worked out as sums of logarithms: the quotients themselves
    /// overflow f64 at a distance of 1e300); empty (least > greatest) where no
    /// zoom is.
    pub fn zoom_range(&self, height: u32) -> (f64, f64) {
        let (near, far) = PLANE_DISTANCE;
        let pixel = 2.0 * (self.fov_y_deg.to_radians() * 0.5).tan() / f64::from(height.max(1));
        let uv = self.target.abs().max_element().max(pixel);
        let distance = self.distance.log2();
        // log2(distance pixel / (PRECISION_ULPS 2^-UV_ORIGIN_BITS uv)).
        let precise = distance + pixel.log2() - super::source::PRECISION_ULPS.log2()
            + f64::from(UV_ORIGIN_BITS)
            - uv.log2();
        let least = distance - far.log2();
        let greatest = precise.min(distance - near.log2());
        (least, greatest)
    }

    /// UV of a plane point given camera-relative.
    pub fn uv_at(&self, p: DVec2) -> DVec2 {
        (self.target + p) * self.uv_scale
    }

    /// The UV origin the mesh's UVs are relative to.
    pub fn uv_origin(&self) -> [f64; 2] {
        if self.absolute_uv {
            [0.0, 0.0]
        } else {
            (self.target * self.uv_scale).to_array()
        }
    }

    /// The plane quad as a `GRID x GRID` grid of cells. Small triangles keep the
    /// rasterizer's attribute interpolation precise: interpolation error grows with
    /// triangle size, and one huge quad loses UV precision long before f32 does.
    pub fn mesh(&self) -> Mesh {
        const GRID: u32 = 64;
        let r = self.extent();
        let t = (1.0 / self.uv_scale) as f32;
        let mut vertices = Vec::with_capacity(((GRID + 1) * (GRID + 1)) as usize);
        for j in 0..=GRID {
            for i in 0..=GRID {
                let c = DVec2::new(f64::from(i), f64::from(j)) * (2.0 * r / f64::from(GRID)) - r;
                let uv = self.uv_at(c) - DVec2::from(self.uv_origin());
                vertices.push(Vertex {
                    position: [c.x as f32, c.y as f32, 0.0],
                    normal: [0.0, 0.0, 1.0],
                    uv: [uv.x as f32, uv.y as f32],
                    tangent_u: [t, 0.0, 0.0],
                    tangent_v: [0.0, t, 0.0],
                    ..Vertex::default()
                });
            }
        }
        let mut indices = Vec::with_capacity((6 * GRID * GRID) as usize);
        for j in 0..GRID {
            for i in 0..GRID {
                let a = j * (GRID + 1) + i;
                let (b, c, d) = (a + 1, a + GRID + 2, a + GRID + 1);
                indices.extend_from_slice(&[a, b, c, a, c, d]);
            }
        }
        Mesh { vertices, indices }
    }

    /// Where the ray through pixel (x, y) (sub-pixel offsets allowed) meets the
    /// quad, camera-relative; `None` if it misses or lies beyond the far plane.
    pub fn hit(&self, rays: &PixelRays<'_>, x: f64, y: f64) -> Option<DVec3> {
        let (origin, dir) = rays.through(x, y);
        if dir.z.abs() < 1e-300 {
            return None;
        }
        let t = -origin.z / dir.z;
        if t <= 0.0 {
            return None;
        }
        let p = origin + dir * t;
        let depth = -rays.camera.view.transform_point3(p).z;
        let r = self.extent();
        (p.x.abs() <= r && p.y.abs() <= r && depth <= self.distance * 1000.0).then_some(p)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The zoom range is finite at every positive finite distance (at 1e300 the
    /// quotients it is made of overflowed: "2^946.7 to 2^inf"), and it is the
    /// range of the quotients where they do not overflow.
    #[test]
    fn zoom_range_is_finite_at_extreme_distances() {
        for distance in [1e300, f64::MAX, 1e-300, 5e-324] {
            let view = PlaneView {
                distance,
                ..PlaneView::default()
            };
            let (lo, hi) = view.zoom_range(600);
            assert!(lo.is_finite() && hi.is_finite(), "{distance:e}: {lo} {hi}");
            // 1e15 is the farthest distance, 1e-15 the nearest.
            let octaves = distance.log2();
            assert!((lo - (octaves - 1e15f64.log2())).abs() < 1e-9, "{lo}");
            assert!(hi <= octaves - 1e-15f64.log2() + 1e-9, "{hi}");
        }
        // The default view, as the quotients give it (no overflow there).
        let view = PlaneView::default();
        let (lo, hi) = view.zoom_range(120);
        let pixel = 2.0 * (22.5f64.to_radians()).tan() / 120.0;
        let precise = (1.3 * pixel / (64.0 * 2f64.powi(-48) * 0.37)).log2();
        assert!((lo - (1.3 / 1e15f64).log2()).abs() < 1e-9, "{lo}");
        assert!((hi - precise).abs() < 1e-9, "{hi} vs {precise}");
        assert!((hi - 36.6).abs() < 0.05 && (lo + 49.5).abs() < 0.05);
        // At 1e300 the precision bound (not the near distance) is the tighter.
        let far = PlaneView {
            distance: 1e300,
            ..PlaneView::default()
        };
        let (lo, hi) = far.zoom_range(600);
        assert!(
            (lo - 946.7).abs() < 0.05 && (hi - 1030.5).abs() < 0.05,
            "{lo} {hi}"
        );
    }
}
