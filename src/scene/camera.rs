//! Cameras in f64 (the CPU references use them as they are; the GPU gets f32 copies).

use glam::{DMat3, DMat4, DVec3, DVec4};

/// A perspective camera and its viewport.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Camera {
    /// World to view.
    pub view: DMat4,
    /// View to Vulkan clip space (y down, depth 0..1).
    pub proj: DMat4,
    /// Viewport width in pixels.
    pub width: u32,
    /// Viewport height in pixels.
    pub height: u32,
}

/// The optics of a perspective camera.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Lens {
    /// Vertical field of view, radians.
    pub fov_y: f64,
    /// Near clip distance.
    pub near: f64,
    /// Far clip distance.
    pub far: f64,
}

/// The default key light of a model, in view space (x right, y up, z towards the
/// viewer): above, to the left of and in front of the camera, 55 degrees off the
/// line of sight. A surface facing the camera gets cos 55 = 0.57 of it (a mid
/// tone), one facing the light (paper white) is seen at a slant, so a model turned
/// towards the viewer shows a range of tones. ([`Camera::view_to_world`] turns it
/// into the world's direction of a camera.)
pub const KEY_LIGHT: [f64; 3] = [-0.5, 0.7, 0.6];

impl Camera {
    /// The direction `dir` of this camera's view space (x right, y up, z towards
    /// the viewer) in the world.
    pub fn view_to_world(&self, dir: [f64; 3]) -> [f64; 3] {
        (DMat3::from_mat4(self.view).transpose() * DVec3::from_array(dir)).to_array()
    }

    /// A camera at `eye` looking at `target` with `up`, through `lens`, for a
    /// `width` x `height` viewport.
    pub fn look_at(
        eye: DVec3,
        target: DVec3,
        up: DVec3,
        lens: &Lens,
        width: u32,
        height: u32,
    ) -> Self {
        let aspect = f64::from(width) / f64::from(height);
        let mut proj = DMat4::perspective_rh(lens.fov_y, aspect, lens.near, lens.far);
        // Vulkan's clip space has y pointing down: flip so that world up is screen up.
        proj.y_axis.y = -proj.y_axis.y;
        Self {
            view: DMat4::look_at_rh(eye, target, up),
            proj,
            width,
            height,
        }
    }

    /// World to clip.
    pub fn view_proj(&self) -> DMat4 {
        self.proj * self.view
    }

    /// Where the camera is in the world (its view is a rigid motion).
    pub fn eye(&self) -> DVec3 {
        -(DMat3::from_mat4(self.view).transpose() * self.view.w_axis.truncate())
    }

    /// The same camera moved to the origin: its view keeps only the rotation. A
    /// world point `p` is seen by it at `p - self.eye()`, so meshes given relative
    /// to the eye keep their precision however close the camera comes.
    pub fn relative(&self) -> Camera {
        Camera {
            view: DMat4::from_mat3(DMat3::from_mat4(self.view)),
            ..*self
        }
    }

    /// The near and far clip distances of its perspective projection.
    pub fn depth_range(&self) -> (f64, f64) {
        // perspective_rh (depth 0..1): z_axis.z = f / (n - f), w_axis.z = n f / (n - f).
        let (zz, wz) = (self.proj.z_axis.z, self.proj.w_axis.z);
        (wz / zz, wz / (zz + 1.0))
    }

    /// Rays through its pixels (the eye-relative view-projection inverted once for
    /// all of them, so that rays stay precise when the camera is near a surface far
    /// from the origin).
    pub fn rays(&self) -> PixelRays<'_> {
        PixelRays {
            camera: self,
            inverse: self.relative().view_proj().inverse(),
            eye: self.eye(),
        }
    }
}

/// World-space rays through a camera's pixels.
pub struct PixelRays<'a> {
    /// The camera.
    pub camera: &'a Camera,
    inverse: DMat4,
    eye: DVec3,
}

impl PixelRays<'_> {
    /// The ray through the centre of pixel (x, y) (sub-pixel offsets allowed):
    /// origin on the near plane and unit direction.
    pub fn through(&self, x: f64, y: f64) -> (DVec3, DVec3) {
        let ndc_x = (x + 0.5) / f64::from(self.camera.width) * 2.0 - 1.0;
        let ndc_y = (y + 0.5) / f64::from(self.camera.height) * 2.0 - 1.0;
        let near = self.inverse * DVec4::new(ndc_x, ndc_y, 0.0, 1.0);
        let far = self.inverse * DVec4::new(ndc_x, ndc_y, 1.0, 1.0);
        let (near, far) = (near.truncate() / near.w, far.truncate() / far.w);
        (self.eye + near, (far - near).normalize())
    }
}
