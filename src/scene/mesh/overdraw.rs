//! What a draw's geometry costs the rasterizer against what it covers: its triangle
//! count, its summed on-screen area and an estimate of the pixels it covers, from
//! which the hatcher decides per frame whether the depth pre-pass pays
//! (`crate::engine::prepass_pays`).
//!
//! The view mesh ([`crate::engine::view_mesh`]) is built on the CPU for each camera, so its
//! estimate comes with it at the cost of one projection per vertex; a draw without
//! one (a host's own buffers, a static mesh) keeps the pre-pass as the settings
//! say.

use glam::DVec4;

use crate::scene::camera::Camera;
use crate::scene::mesh::Vertex;

/// Side of the square cells, in pixels, in which [`Overdraw::covered`] is counted.
pub const CELL: u32 = 8;

/// A draw's geometry against the pixels it covers.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct Overdraw {
    /// Triangles drawn.
    pub triangles: u64,
    /// The triangles' summed area on screen, in pixels: each triangle's projected
    /// area times the share of its bounding box inside the viewport, so that parts
    /// in the guard band beyond it are (about) not counted.
    pub fragments: f64,
    /// Pixels some triangle may cover: the [`CELL`]-sized cells that some
    /// triangle's bounding box touches, in pixels, at most the viewport. At least
    /// the pixels covered; close to them where triangles are small next to a cell.
    pub covered: f64,
}

impl Overdraw {
    /// The estimate for `indices` into `vertices` drawn with `camera` and the
    /// identity model (triangles with a corner at or behind the eye count nothing:
    /// the view mesh is clipped to the near plane, so it has none).
    pub fn of(vertices: &[Vertex], indices: &[u32], camera: &Camera) -> Self {
        let (w, h) = (f64::from(camera.width), f64::from(camera.height));
        let view_proj = camera.view_proj();
        // Pixel position per vertex; `None` at or behind the eye.
        let screen: Vec<Option<[f64; 2]>> = vertices
            .iter()
            .map(|v| {
                let p = view_proj
                    * DVec4::new(
                        f64::from(v.position[0]),
                        f64::from(v.position[1]),
                        f64::from(v.position[2]),
                        1.0,
                    );
                (p.w > 0.0).then(|| [(p.x / p.w + 1.0) * 0.5 * w, (p.y / p.w + 1.0) * 0.5 * h])
            })
            .collect();
        let (cols, rows) = (
            camera.width.div_ceil(CELL) as usize,
            camera.height.div_ceil(CELL) as usize,
        );
        let mut cells = vec![false; cols * rows];
        let mut fragments = 0.0;
        let cell = f64::from(CELL);
        for t in indices.chunks_exact(3) {
            let (Some(a), Some(b), Some(c)) = (
                screen[t[0] as usize],
                screen[t[1] as usize],
                screen[t[2] as usize],
            ) else {
                continue;
            };
            let area = 0.5 * ((b[0] - a[0]) * (c[1] - a[1]) - (c[0] - a[0]) * (b[1] - a[1])).abs();
            let (x0, x1) = (a[0].min(b[0]).min(c[0]), a[0].max(b[0]).max(c[0]));
            let (y0, y1) = (a[1].min(b[1]).min(c[1]), a[1].max(b[1]).max(c[1]));
            let (cx0, cx1, cy0, cy1) = (x0.max(0.0), x1.min(w), y0.max(0.0), y1.min(h));
            if cx0 >= cx1 || cy0 >= cy1 {
                continue;
            }
            let box_area = (x1 - x0) * (y1 - y0);
            let inside = (cx1 - cx0) * (cy1 - cy0);
            fragments += if box_area > 0.0 {
                area * inside / box_area
            } else {
                0.0
            };
            // The cells the box [x0, x1) x [y0, y1) touches.
            let first = |x: f64, n: usize| ((x / cell) as usize).min(n - 1);
            let last = |x: f64, n: usize| (((x / cell).ceil() as usize).max(1) - 1).min(n - 1);
            for r in first(cy0, rows)..=last(cy1, rows) {
                for k in first(cx0, cols)..=last(cx1, cols) {
                    cells[r * cols + k] = true;
                }
            }
        }
        let marked = cells.iter().filter(|&&c| c).count() as f64;
        Self {
            triangles: (indices.len() / 3) as u64,
            fragments,
            covered: (marked * cell * cell).min(w * h),
        }
    }

    /// Fragments per covered pixel (1 where nothing is covered).
    pub fn depth_complexity(&self) -> f64 {
        if self.covered > 0.0 {
            (self.fragments / self.covered).max(1.0)
        } else {
            1.0
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::DVec3;

    /// A square of half side `s` at distance `z` in front of a camera at the
    /// origin looking down -z (a 90-degree field of view: `s = z` fills the view).
    fn square(s: f32, z: f32, base: u32) -> ([Vertex; 4], [u32; 6]) {
        let v = |x: f32, y: f32| Vertex {
            position: [x, y, -z],
            ..Vertex::default()
        };
        (
            [v(-s, -s), v(s, -s), v(s, s), v(-s, s)],
            [base, base + 1, base + 2, base, base + 2, base + 3],
        )
    }

    #[test]
    fn counts_area_and_covered_pixels() {
        let lens = crate::scene::camera::Lens {
            fov_y: std::f64::consts::FRAC_PI_2,
            near: 0.1,
            far: 100.0,
        };
        let camera = Camera::look_at(DVec3::ZERO, -DVec3::Z, DVec3::Y, &lens, 64, 64);
        // Half the view's side: a quarter of its pixels, in whole cells.
        let (v, i) = square(0.5, 1.0, 0);
        let o = Overdraw::of(&v, &i, &camera);
        assert_eq!(o.triangles, 2);
        assert!((o.fragments - 1024.0).abs() < 1e-6, "{o:?}");
        // Its 4 x 4 cells, or one more on a side where f32 rounding reaches into it.
        assert!(o.covered >= 1024.0 && o.covered <= 36.0 * 64.0, "{o:?}");
        assert_eq!(o.depth_complexity(), 1.0);
        // The same square again further away at twice the size, and one
        // three times the view's size: clipped to the view (its box's share).
        let (v2, i2) = square(1.0, 2.0, 4);
        let (v3, i3) = square(3.0, 1.0, 8);
        let vertices: Vec<Vertex> = v.iter().chain(&v2).chain(&v3).copied().collect();
        let indices: Vec<u32> = i.iter().chain(&i2).chain(&i3).copied().collect();
        let o = Overdraw::of(&vertices, &indices, &camera);
        assert!((o.fragments - (2048.0 + 4096.0)).abs() < 1e-6, "{o:?}");
        assert!((o.covered - 4096.0).abs() < 1e-6, "{o:?}");
        assert!((o.depth_complexity() - 1.5).abs() < 1e-9);
        // Two small triangles far apart: only their cells count.
        let (v5, i5) = square(0.01, 1.0, 0);
        let o = Overdraw::of(&v5, &i5, &camera);
        assert!(o.covered >= 64.0 && o.covered <= 4.0 * 64.0, "{o:?}");
        // Behind the eye: nothing.
        let (v4, i4) = square(0.5, -1.0, 0);
        assert_eq!(Overdraw::of(&v4, &i4, &camera).fragments, 0.0);
    }
}
