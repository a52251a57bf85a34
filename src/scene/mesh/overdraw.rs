//! What a draw's geometry costs the rasterizer against what it covers: its triangle
//! count, its summed on-screen area and an estimate of the pixels it covers, from
//! which the hatcher decides per frame whether the depth pre-pass pays
//! (`crate::engine::prepass_pays`).
//!
//! The view mesh ([`crate::engine::view_mesh`]) is built on the CPU for each camera, so its
//! estimate comes with it at the cost of one projection per vertex; a draw without
//! one (a host's own buffers, a static mesh) keeps the pre-pass as the settings
//! say.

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
        let mut counter = OverdrawCounter::new(camera);
        let screen: Vec<Option<[f64; 2]>> = vertices
            .iter()
            .map(|v| counter.project(v.position))
            .collect();
        for t in indices.chunks_exact(3) {
            counter.triangle(
                screen[t[0] as usize],
                screen[t[1] as usize],
                screen[t[2] as usize],
            );
        }
        counter.finish()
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

/// [`Overdraw::of`] one triangle at a time, for a mesh being built (the view mesh
/// counts its triangles as it emits them, without a second pass over its
/// vertices): [`OverdrawCounter::project`] each vertex's position once, pass each
/// triangle's three projections to [`OverdrawCounter::triangle`] in index order,
/// then [`OverdrawCounter::finish`]. The same arithmetic in the same order as
/// [`Overdraw::of`], so the same estimate to the bit.
#[derive(Clone, Debug)]
pub(crate) struct OverdrawCounter {
    /// The viewport's size in pixels.
    size: [f64; 2],
    /// Rows 0, 1 and 3 of the view-projection: clip x, y and w.
    rows: [[f64; 4]; 3],
    /// Cells per row and column of the viewport.
    grid: [usize; 2],
    /// Per cell, whether some triangle's bounding box touches it.
    cells: Vec<bool>,
    fragments: f64,
    triangles: u64,
}

impl OverdrawCounter {
    /// An empty count for draws with `camera` and the identity model.
    pub(crate) fn new(camera: &Camera) -> Self {
        let m = camera.view_proj().transpose().to_cols_array_2d();
        let grid = [
            camera.width.div_ceil(CELL) as usize,
            camera.height.div_ceil(CELL) as usize,
        ];
        Self {
            size: [f64::from(camera.width), f64::from(camera.height)],
            rows: [m[0], m[1], m[3]],
            grid,
            cells: vec![false; grid[0] * grid[1]],
            fragments: 0.0,
            triangles: 0,
        }
    }

    /// The pixel position of a vertex at `position`; `None` at or behind the eye.
    #[inline]
    pub(crate) fn project(&self, position: [f32; 3]) -> Option<[f64; 2]> {
        // Plain arithmetic: this runs for every vertex of a view mesh in every
        // frame, and the dev profile does not inline glam's operators.
        let [x, y, z] = [
            f64::from(position[0]),
            f64::from(position[1]),
            f64::from(position[2]),
        ];
        let [rx, ry, rw] = &self.rows;
        let cx = rx[0] * x + rx[1] * y + rx[2] * z + rx[3];
        let cy = ry[0] * x + ry[1] * y + ry[2] * z + ry[3];
        let cw = rw[0] * x + rw[1] * y + rw[2] * z + rw[3];
        if cw > 0.0 {
            let [w, h] = self.size;
            Some([(cx / cw + 1.0) * 0.5 * w, (cy / cw + 1.0) * 0.5 * h])
        } else {
            None
        }
    }

    /// Counts one triangle with its corners' projections. Always inlined: it runs
    /// for every triangle of a view mesh in every frame, and called out of line
    /// from the view mesh's loop it cost that loop about a fifth more (release).
    #[inline(always)]
    pub(crate) fn triangle(
        &mut self,
        a: Option<[f64; 2]>,
        b: Option<[f64; 2]>,
        c: Option<[f64; 2]>,
    ) {
        self.triangles += 1;
        let (Some(a), Some(b), Some(c)) = (a, b, c) else {
            return;
        };
        let [w, h] = self.size;
        let [cols, rows] = self.grid;
        let cell = f64::from(CELL);
        let area = 0.5 * ((b[0] - a[0]) * (c[1] - a[1]) - (c[0] - a[0]) * (b[1] - a[1])).abs();
        let (x0, x1) = (a[0].min(b[0]).min(c[0]), a[0].max(b[0]).max(c[0]));
        let (y0, y1) = (a[1].min(b[1]).min(c[1]), a[1].max(b[1]).max(c[1]));
        let (cx0, cx1, cy0, cy1) = (x0.max(0.0), x1.min(w), y0.max(0.0), y1.min(h));
        if cx0 >= cx1 || cy0 >= cy1 {
            return;
        }
        // A box wholly inside the viewport (most triangles: no division) counts
        // its area as it is.
        let whole = x0 >= 0.0 && x1 <= w && y0 >= 0.0 && y1 <= h;
        self.fragments += if whole {
            area
        } else {
            let box_area = (x1 - x0) * (y1 - y0);
            let inside = (cx1 - cx0) * (cy1 - cy0);
            if box_area > 0.0 {
                area * inside / box_area
            } else {
                0.0
            }
        };
        // The cells the box [x0, x1) x [y0, y1) touches (plain comparisons and
        // loops: the dev profile does not inline `min` and range iterators; a
        // product with the cell's inverse, a power of two, is the quotient).
        let per_cell = 1.0 / cell;
        let (k0, k1) = (
            cell_at(cx0 * per_cell, cols),
            last_cell_before(cx1 * per_cell, cols),
        );
        let (r0, r1) = (
            cell_at(cy0 * per_cell, rows),
            last_cell_before(cy1 * per_cell, rows),
        );
        if k0 == k1 && r0 == r1 {
            // Within one cell (most triangles of a dense mesh).
            self.cells[r0 * cols + k0] = true;
            return;
        }
        let mut r = r0;
        while r <= r1 {
            let mut k = k0;
            while k <= k1 {
                self.cells[r * cols + k] = true;
                k += 1;
            }
            r += 1;
        }
    }

    /// The estimate of the triangles counted.
    pub(crate) fn finish(self) -> Overdraw {
        let cell = f64::from(CELL);
        let marked = self.cells.iter().filter(|&&c| c).count() as f64;
        let [w, h] = self.size;
        Overdraw {
            triangles: self.triangles,
            fragments: self.fragments,
            covered: (marked * cell * cell).min(w * h),
        }
    }
}

/// `ceil(x) - 1` for `x > 0` (the last cell a box ending at cell coordinate `x`
/// touches) clamped to `0..n`, without the call to `ceil` the dev profile makes.
fn last_cell_before(x: f64, n: usize) -> usize {
    // `as` saturates; below, `k as f64 < x` unless `x` is a whole number.
    let k = x as usize;
    let k = if (k as f64) < x {
        k
    } else {
        k.saturating_sub(1)
    };
    if k >= n {
        n - 1
    } else {
        k
    }
}

/// The cell index `x` (a cell coordinate, rounded down) clamped to `0..n`.
fn cell_at(x: f64, n: usize) -> usize {
    // `as` saturates: negative and NaN give 0.
    let k = x as usize;
    if k >= n {
        n - 1
    } else {
        k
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

    /// The last cell before a box's end is `ceil(x) - 1`, clamped, at whole and
    /// fractional cell coordinates, past the grid and at infinity.
    #[test]
    fn last_cell_is_the_ceiling_less_one() {
        for x in [
            1e-300,
            0.25,
            1.0,
            1.5,
            2.0,
            3.999,
            7.0,
            7.5,
            8.0,
            40.0,
            f64::INFINITY,
        ] {
            assert_eq!(last_cell_before(x, 8), cell_at(x.ceil() - 1.0, 8), "{x}");
        }
    }
}
