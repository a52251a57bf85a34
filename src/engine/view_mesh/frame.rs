//! One frame's camera relative to its eye: the guard band's planes, the cut by
//! depth, and each clipped piece's vertices with its UV origin.

use glam::{DMat3, DMat4, DVec2, DVec3, DVec4};

use super::build::drawn_scale;
use super::clip::clip;
use super::moving::drawn_position;
use super::moving::ClusterShare;
use super::world::interpolate;
use super::{WorldMesh, DEPTH_SPLIT, GUARD_BAND, LEVEL_MARGIN};
use crate::method::shading::SurfacePoint;
use crate::method::style::Style;
use crate::scene::bvh::Triangle;
use crate::scene::camera::{Camera, PixelRays};
use crate::scene::mesh::Vertex;

/// A corner of a clipped piece: its eye-relative position and its barycentrics
/// in the model's triangle.
#[derive(Clone, Copy, Debug)]
pub(super) struct Corner {
    pub(super) rel: DVec3,
    pub(super) bary: DVec3,
}

/// A piece ready to emit: its corners' vertices (UVs already relative to the
/// piece's origin, which they carry).
pub(super) struct Piece {
    pub(super) vertices: Vec<Vertex>,
}

/// A bounding sphere against a frame's band ([`ViewFrame::band_sphere`]):
/// relative to the eye, its radius loosened far beyond the rounding of the
/// tests on the triangles within it, and where it lies against the planes.
pub(super) struct BandSphere {
    /// The centre, relative to the eye.
    c: DVec3,
    /// The loosened radius.
    r: f64,
    /// Wholly inside every plane of the band.
    inside: bool,
    /// Wholly outside some plane of the band.
    outside: bool,
}

/// The camera of one frame, relative to its eye, and the planes of its band.
pub(super) struct ViewFrame<'a> {
    pub(super) eye: DVec3,
    /// The model's anchor where this frame draws positions relative to it
    /// ([`super::ViewMesh::anchored`]; set by the build), else `None`: relative
    /// to the eye.
    pub(super) anchor: Option<DVec3>,
    /// The power of two positions are drawn scaled by ([`drawn_scale`]).
    pub(super) scale: f64,
    pub(super) camera: Camera,
    /// Towards the scene (unit).
    forward: DVec3,
    near: f64,
    /// An orthographic camera: pixels the same size at every depth, so pieces
    /// are not cut by depth.
    orthographic: bool,
    /// The band's half-spaces `n . rel + d <= 0` (eye-relative world space).
    pub(super) planes: [(DVec3, f64); 6],
    style: &'a Style,
    level_limit: f64,
    /// `2^level_limit`, the largest footprint of a pixel in UV units.
    footprint_limit: f64,
    /// The relative camera's view-projection and viewport size.
    view_proj: DMat4,
    size: DVec2,
    /// The rows of `view_proj` giving clip x, y and w, for the sharing test.
    clip_rows: [DVec4; 3],
    /// Each layer's detail direction in seed space.
    detail_dirs: Vec<DVec2>,
}

impl<'a> ViewFrame<'a> {
    pub(super) fn new(camera: &Camera, style: &'a Style, level_limit: f64) -> Self {
        let eye = camera.eye();
        let relative = camera.relative();
        let view_proj = relative.view_proj();
        let (near, far) = camera.depth_range();
        // Rows of the rotation are the view axes in world space.
        let to_world = DMat3::from_mat4(relative.view).transpose();
        let (tx, ty) = (
            GUARD_BAND / camera.proj.x_axis.x.abs(),
            GUARD_BAND / camera.proj.y_axis.y.abs(),
        );
        let orthographic = camera.is_orthographic();
        // In view space (z towards the viewer): z <= -near, -z <= far, and
        // perspective |x| <= tx (-z), |y| <= ty (-z); orthographic (x and y in
        // clip space are the view's over its half extents) |x| <= tx, |y| <= ty.
        let view_planes = if orthographic {
            [
                (DVec3::Z, near),
                (-DVec3::Z, -far),
                (DVec3::X, -tx),
                (-DVec3::X, -tx),
                (DVec3::Y, -ty),
                (-DVec3::Y, -ty),
            ]
        } else {
            [
                (DVec3::Z, near),
                (-DVec3::Z, -far),
                (DVec3::new(1.0, 0.0, tx), 0.0),
                (DVec3::new(-1.0, 0.0, tx), 0.0),
                (DVec3::new(0.0, 1.0, ty), 0.0),
                (DVec3::new(0.0, -1.0, ty), 0.0),
            ]
        };
        Self {
            eye,
            anchor: None,
            scale: drawn_scale(far),
            camera: relative,
            forward: -(to_world * DVec3::Z),
            near,
            orthographic,
            planes: view_planes.map(|(n, d)| (to_world * n, d)),
            style,
            level_limit,
            footprint_limit: level_limit.exp2(),
            view_proj,
            clip_rows: {
                let rows = view_proj.transpose();
                [rows.x_axis, rows.y_axis, rows.w_axis]
            },
            size: DVec2::new(f64::from(camera.width), f64::from(camera.height)),
            detail_dirs: style
                .layers
                .iter()
                .map(|l| {
                    let (s, c) = l.angle_deg.to_radians().sin_cos();
                    DVec2::new(-s, c)
                })
                .collect(),
        }
    }

    /// The band's planes in world space, for the BVH cull: loosened (`side` 1) or
    /// tightened (-1) by more than the rounding of the move to the eye.
    pub(super) fn world_planes(&self, side: f64) -> [(DVec3, f64); 6] {
        let slack = self.eye.abs().max_element() * 1e-12;
        self.planes
            .map(|(n, d)| (n, d - n.dot(self.eye) - side * slack * n.length()))
    }

    /// Whether a triangle with eye-relative `corners` lies inside every plane of
    /// the band (`Some(true)`), crosses some (`Some(false)`), or lies wholly
    /// outside one (`None`).
    #[inline]
    pub(super) fn corners_inside(&self, corners: &[DVec3; 3]) -> Option<bool> {
        let (mut all_in, mut any_plane_out) = (true, false);
        for &(n, d) in &self.planes {
            let mut out_count = 0;
            for c in corners {
                if n.dot(*c) + d > 0.0 {
                    out_count += 1;
                }
            }
            all_in &= out_count == 0;
            any_plane_out |= out_count == 3;
        }
        if any_plane_out {
            None
        } else {
            Some(all_in)
        }
    }

    /// [`Self::within_depth_split`] of a triangle's eye-relative `corners`.
    #[inline]
    pub(super) fn triangle_within_depth_split(&self, corners: &[DVec3; 3]) -> bool {
        let depth = [
            self.depth(corners[0]),
            self.depth(corners[1]),
            self.depth(corners[2]),
        ];
        let (lo, hi) = (
            depth[0].min(depth[1]).min(depth[2]),
            depth[0].max(depth[1]).max(depth[2]),
        );
        self.within_depth_split(lo, hi)
    }

    /// The sphere at world `centre` with `radius` against the band's planes
    /// ([`BandSphere`]), for [`Self::sphere_nearest`] and
    /// [`Self::sphere_keeps_shared`].
    pub(super) fn band_sphere(&self, centre: DVec3, radius: f64) -> BandSphere {
        let c = centre - self.eye;
        // The corners lie within `r` of `c`, with the rounding of their move to
        // the eye and of the tests' dot products (relative 2^-50) far inside.
        let scale = c.length() + radius + self.eye.abs().max_element();
        let r = radius + 1e-9 * scale;
        let (mut inside, mut outside) = (true, false);
        for &(n, d) in &self.planes {
            let margin = 1e-9 * (n.length() * scale + d.abs());
            let (at, reach) = (n.dot(c) + d, r * n.length());
            inside &= at + reach + margin <= 0.0;
            outside |= at - reach - margin > 0.0;
        }
        BandSphere {
            c,
            r,
            inside,
            outside,
        }
    }

    /// The nearest view depth of the part of `sphere` inside the band (at least
    /// the near plane; `None`: the sphere is wholly outside one of the band's
    /// planes).
    pub(super) fn sphere_nearest(&self, sphere: &BandSphere) -> Option<f64> {
        (!sphere.outside).then(|| (self.depth(sphere.c) - sphere.r).max(self.near))
    }

    /// Whether every triangle within `sphere`, whose first corners' tangents and
    /// least shared footprints `share` bounds, is drawn whole with the model's
    /// vertices: each of its corners inside every plane of the band
    /// ([`Self::corners_inside`]), its depths within [`DEPTH_SPLIT`] and
    /// [`Self::needs_no_origin`] true. Decided for the sphere, with margins far
    /// above the rounding of those tests (so a `true` here is theirs); `false`
    /// says nothing (the caller tests each triangle).
    pub(super) fn sphere_keeps_shared(&self, sphere: &BandSphere, share: &ClusterShare) -> bool {
        let (c, r) = (sphere.c, sphere.r);
        if !sphere.inside {
            return false;
        }
        if !self.orthographic {
            let dc = self.depth(c);
            let within = dc + r <= (dc - r) * DEPTH_SPLIT;
            if !within {
                return false;
            }
        }
        // The sharing test at a first corner `rel` with tangent `t` compares
        // `(q |num|)^2` with `w^4` (see `needs_no_origin`), where
        // num.x = t . (lx w - lw cx) sx / 2 (lx, lw: the rows' linear parts) and
        // likewise num.y: bounded over the sphere, with |t| bounded by `share`
        // and w from below.
        let Some(&h) = self.detail_dirs.first() else {
            return true;
        };
        // The same clamps as there, with the same arithmetic (`q` is at least
        // each triangle's, and each comparison is monotone in it).
        let q = share.footprint;
        let density = self.style.density;
        let below_limit = q <= self.footprint_limit * density;
        if !below_limit {
            return false;
        }
        if q * self.footprint_limit <= density {
            return true;
        }
        let t = (share.tangent_u * h.x.abs() + share.tangent_v * h.y.abs()) * (1.0 + 1e-9);
        let [rx, ry, rw] = &self.clip_rows;
        let (lx, ly, lw) = (rx.truncate(), ry.truncate(), rw.truncate());
        let (cx, cy, cw) = (lx.dot(c) + rx.w, ly.dot(c) + ry.w, lw.dot(c) + rw.w);
        let cw_lo = cw - lw.length() * r;
        let ahead = cw_lo > 0.0;
        if !ahead {
            return false;
        }
        // num.x = t . (lx cw - lw cx) times sx / 2: the vector is affine in the
        // corner, within 2 |lx| |lw| r of its value at the centre.
        let reach =
            |l: DVec3, cl: f64| (l * cw - lw * cl).length() + 2.0 * l.length() * lw.length() * r;
        let num = DVec2::new(reach(lx, cx), reach(ly, cy)) * t * 0.5 * self.size;
        q * num.length() * (1.0 + 1e-6) <= cw_lo * cw_lo
    }

    pub(super) fn depth(&self, rel: DVec3) -> f64 {
        self.forward.dot(rel)
    }

    /// Whether a piece whose depths span `lo` to `hi` is drawn whole: an
    /// orthographic view's always (its pixels are the same size at every depth,
    /// and the rasterizer interpolates affinely), a perspective view's where
    /// the span is within a factor `DEPTH_SPLIT`.
    pub(super) fn within_depth_split(&self, lo: f64, hi: f64) -> bool {
        self.orthographic || hi <= lo * DEPTH_SPLIT
    }

    /// `polygon` cut at the depths `near * DEPTH_SPLIT^j` inside its depth range,
    /// if that range spans more than `DEPTH_SPLIT` (never for an orthographic
    /// view: [`Self::within_depth_split`]).
    pub(super) fn cut_by_depth(&self, polygon: Vec<Corner>) -> Vec<Vec<Corner>> {
        if self.orthographic {
            return vec![polygon];
        }
        let depths = polygon.iter().map(|c| self.depth(c.rel));
        let (lo, hi) = depths.fold((f64::INFINITY, 0.0f64), |(lo, hi), d| {
            (lo.min(d), hi.max(d))
        });
        if hi.is_nan() || hi <= lo * DEPTH_SPLIT || lo <= 0.0 {
            return vec![polygon];
        }
        let step = DEPTH_SPLIT.ln();
        let first = ((lo / self.near).ln() / step).ceil() as i32;
        let last = ((hi / self.near).ln() / step).floor() as i32;
        let mut parts = Vec::new();
        let mut rest = polygon;
        for j in first..=last {
            let cut = self.near * DEPTH_SPLIT.powi(j);
            let forward = self.forward;
            let front = clip(&rest, |c| forward.dot(c.rel) - cut);
            let back = clip(&rest, |c| cut - forward.dot(c.rel));
            if front.len() >= 3 {
                parts.push(front);
            }
            rest = back;
            if rest.len() < 3 {
                return parts;
            }
        }
        parts.push(rest);
        parts
    }

    /// The vertices of a piece of triangle `tri` with its UV origin.
    pub(super) fn piece(
        &self,
        mesh: &WorldMesh,
        rays: &PixelRays<'_>,
        tri: u32,
        corners: &[Corner],
    ) -> Piece {
        // The corners' vertex outputs once for the piece (the same values as
        // `WorldMesh::point` computes for each point).
        let vertex_points = mesh.vertex_points(tri);
        let points: Vec<SurfacePoint> = corners
            .iter()
            .map(|c| SurfacePoint {
                world: c.rel,
                ..interpolate(&vertex_points, c.bary)
            })
            .collect();
        let level = self.coarsest_level(&vertex_points, rays, &points);
        let period = (level.floor() + LEVEL_MARGIN + 1.0).exp2();
        let mut origin = DVec2::ZERO;
        for k in 0..2 {
            let (lo, hi) = points
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| {
                    (lo.min(p.uv[k]), hi.max(p.uv[k]))
                });
            // Small UVs need no whole periods dropped.
            if lo.abs().max(hi.abs()) > 4.0 * period {
                origin[k] = (lo / period).floor() * period;
            }
        }
        let f3 = |v: DVec3| v.to_array().map(|x| x as f32);
        // The piece's own origin: its first corner's UV less the whole periods, a
        // double-float the shader adds back exactly. The corners' UVs relative to it
        // are as small as the piece, so the rasterizer's f32 interpolation keeps
        // their screen derivatives and seed-space positions precise (relative to
        // the whole periods alone, a long piece at a grazing view kept UVs of up to
        // 2^(L+3), too coarse for the finest layer: its level of detail from
        // derivatives was off by 10^-3 octave, enough to change a fading stroke).
        // They come from barycentric differences, so the UVs themselves, large
        // next to a pixel's footprint when zoomed in, cancel exactly.
        let [a, b, c] = mesh.triangles[tri as usize].map(|i| mesh.source[i as usize].uv_f64());
        let first = corners[0].bary;
        let own = (a - origin) + (b - a) * first.y + (c - a) * first.z;
        let hi = own.as_vec2();
        let lo = (own - hi.as_dvec2()).as_vec2();
        let uv_origin = [hi.x, hi.y, lo.x, lo.y];
        let vertices = corners
            .iter()
            .zip(&points)
            .map(|(corner, p)| {
                let uv = (b - a) * (corner.bary.y - first.y) + (c - a) * (corner.bary.z - first.z);
                let (color, material_uv) = mesh.material_at(tri, corner.bary);
                Vertex {
                    position: self.drawn_corner(mesh, tri, corner),
                    normal: f3(p.normal),
                    uv: [uv.x as f32, uv.y as f32],
                    tangent_u: f3(p.tangent_u),
                    tangent_v: f3(p.tangent_v),
                    color,
                    material_uv,
                    uv_origin,
                }
            })
            .collect();
        Piece { vertices }
    }

    /// The f32 position a piece's `corner` (of triangle `tri`) is drawn at:
    /// relative to the eye, or to the anchor where the frame has one. There a
    /// corner at a model vertex (its barycentrics an axis) takes the shared
    /// vertex's own position, and the others their eye-relative position moved
    /// to the anchor (both ends of a shared edge give the same corners, so the
    /// pieces stay watertight with their neighbours).
    fn drawn_corner(&self, mesh: &WorldMesh, tri: u32, corner: &Corner) -> [f32; 3] {
        let Some(anchor) = self.anchor else {
            return drawn_position(corner.rel, self.scale);
        };
        let at_vertex = (0..3).find(|&k| corner.bary == DVec3::AXES[k]);
        let rel = match at_vertex {
            Some(k) => mesh.positions[mesh.triangles[tri as usize][k] as usize] - anchor,
            None => corner.rel + (self.eye - anchor),
        };
        drawn_position(rel, self.scale)
    }

    /// A bound on how far the shaders' f32 arithmetic puts a vertex off its
    /// place on screen, in pixels, where its position is drawn relative to a
    /// fixed point `reach` or less from it (positions rounded to f32, relative
    /// error `u = 2^-24`), the eye `offset` from that point, and no vertex in
    /// view nearer than view depth `nearest`.
    ///
    /// The vertex shader computes `clip = view_proj q` in f32 with `view_proj`
    /// rounded from f64: its translation column is `-M offset` (`M` the
    /// projection times the rotation), so each clip coordinate `i` is off by at
    /// most `6 u |M_i| (reach + offset)` (the rounding of `q`, of the matrix's
    /// entries and of four products and three sums). In the band `|x / w| <= 2`
    /// ([`GUARD_BAND`]), so `x / w` is off by at most `6 u (|M_x| + 2 |M_w|)
    /// (reach + offset) / w`, times half the width in pixels (`|M_w|` is 1 for
    /// a perspective camera, 0 for an orthographic one, whose `w` is exactly
    /// 1). With `offset` 0 and `reach` the distance to the eye this is the
    /// eye-relative path's own error.
    pub(super) fn drawn_error_px(&self, reach: f64, offset: f64, nearest: f64) -> f64 {
        const U: f64 = 1.0 / (1u64 << 24) as f64;
        let (px, py) = (
            self.camera.proj.x_axis.x.abs(),
            self.camera.proj.y_axis.y.abs(),
        );
        let (w_row, w) = if self.orthographic {
            (0.0, 1.0)
        } else {
            (1.0, nearest)
        };
        let spread = 3.0 * U * (reach + offset) / w;
        let x = spread * (px + GUARD_BAND * w_row) * self.size.x;
        let y = spread * (py + GUARD_BAND * w_row) * self.size.y;
        x.max(y)
    }

    /// Whether triangle `tri` (first corner at `rel`, eye-relative) can keep its
    /// UVs as they are, decided cheaply: they are within
    /// [`SHARED_UV_PIXELS`](super::SHARED_UV_PIXELS) times the pixel footprint
    /// `density 2^level` at the analytic level of the first layer at the first
    /// corner (clamped as the shader clamps it), that is, that footprint is at
    /// least the triangle's `least_shared_footprint`. No square root, division or
    /// logarithm: this runs for every triangle in view, in every frame.
    pub(super) fn needs_no_origin(&self, mesh: &WorldMesh, tri: u32, rel: DVec3) -> bool {
        let first = mesh.triangles[tri as usize][0];
        let Some(&h) = self.detail_dirs.first() else {
            return true;
        };
        let (tangent_u, tangent_v) = mesh.vertex_tangents(first);
        // Clip x, y, w of the corner and their derivatives along the detail
        // direction's world tangent.
        let [rx, ry, rw] = &self.clip_rows;
        let t = tangent_u * h.x + tangent_v * h.y;
        let (cx, cy, cw) = (
            rx.truncate().dot(rel) + rx.w,
            ry.truncate().dot(rel) + ry.w,
            rw.truncate().dot(rel) + rw.w,
        );
        let (dx, dy, dw) = (
            rx.truncate().dot(t),
            ry.truncate().dot(t),
            rw.truncate().dot(t),
        );
        // The pixel footprint is 1 / gt (the analytic level's footprint 2^level
        // is 1 / (gt density)), with gt the pixels per unit along the detail
        // direction: |num| / w^2, num the derivative of the normalized position
        // (times w^2) in pixels. The least pixel footprint `q` is reached where
        // q gt <= 1, squared: (q |num|)^2 <= w^4.
        let num = DVec2::new(dx * cw - cx * dw, dy * cw - cy * dw) * 0.5 * self.size;
        let w2 = (cw * cw).max(1e-30);
        let q = mesh.least_shared_footprint(tri);
        let (lhs, rhs) = (q * q * num.length_squared(), w2 * w2);
        if lhs.is_nan() || rhs.is_nan() {
            return false;
        }
        // The footprint `2^level` is clamped to [1 / limit, limit]: the pixel
        // footprint to `density` times that.
        let density = self.style.density;
        q <= self.footprint_limit * density && (q * self.footprint_limit <= density || lhs <= rhs)
    }

    /// The coarsest level of detail of any layer at the piece's corners, by both
    /// level-of-detail modes (clamped like the shader's): `level_analytic` and
    /// `level_from_derivatives` of [`crate::reference`], with what does not depend
    /// on the layer computed once per corner.
    fn coarsest_level(
        &self,
        [a, b, c]: &[SurfacePoint; 3],
        rays: &PixelRays<'_>,
        points: &[SurfacePoint],
    ) -> f64 {
        let plane = Triangle::new(a.world - self.eye, b.world - self.eye, c.world - self.eye);
        // UV differences from barycentric differences: the UVs themselves, large
        // next to a pixel's footprint when zoomed in, cancel exactly.
        let bary_at = |x: f64, y: f64| {
            let (origin, dir) = rays.through(x, y);
            plane.line_hit(origin, dir).map(|h| DVec2::new(h.u, h.v))
        };
        let duv = |p: DVec2, q: DVec2| (b.uv - a.uv) * (q.x - p.x) + (c.uv - a.uv) * (q.y - p.y);
        let (vp, size, limit) = (&self.view_proj, self.size, self.level_limit);
        // Levels are compared before taking logarithms: the coarsest level has the
        // fewest pixels per UV unit (analytic: the least `gt`; derivatives: the
        // largest `det J / |adj(J) h|`).
        const TINY: f64 = 1e-30;
        let cross2 = |p: DVec2, q: DVec2| p.x * q.y - p.y * q.x;
        let (mut least_gt, mut most_ratio) = (f64::INFINITY, 0.0f64);
        for p in points {
            let cp = *vp * DVec4::from((p.world, 1.0));
            let pixel = (cp.truncate().truncate() / cp.w + 1.0) * 0.5 * size - 0.5;
            let (dx, dy) = match (
                bary_at(pixel.x, pixel.y),
                bary_at(pixel.x + 1.0, pixel.y),
                bary_at(pixel.x, pixel.y + 1.0),
            ) {
                (Some(o), Some(x), Some(y)) => (duv(o, x), duv(o, y)),
                // The plane runs along the ray: the shader's level is the limit.
                _ => return limit,
            };
            let det = cross2(dx, dy).abs().max(TINY);
            let (ctu, ctv) = (
                *vp * DVec4::from((p.tangent_u, 0.0)),
                *vp * DVec4::from((p.tangent_v, 0.0)),
            );
            for &h in &self.detail_dirs {
                let cd = ctu * h.x + ctv * h.y;
                let dndc = (cd.truncate().truncate() * cp.w - cp.truncate().truncate() * cd.w)
                    / (cp.w * cp.w).max(TINY);
                least_gt = least_gt.min((dndc * 0.5 * size).length().max(TINY));
                let len = DVec2::new(cross2(h, dy), cross2(dx, h)).length().max(TINY);
                most_ratio = most_ratio.max(det / len);
            }
        }
        let level = (-least_gt.log2()).max(most_ratio.log2()) - self.style.density.log2();
        if level.is_nan() {
            limit
        } else {
            level.clamp(-limit, limit)
        }
    }
}
