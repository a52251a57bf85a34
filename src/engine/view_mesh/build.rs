//! The loop over the triangles in view that builds a view mesh for one camera:
//! all of it but the fixed attributes of the model's layout ([`MovedView`]).

use glam::{DMat3, DMat4, DVec3};

use super::clip::clip;
use super::emit::Emitter;
use super::frame::{Corner, ViewFrame};
use super::layer_draws::ClusterRuns;
use super::moving::drawn_position;
use super::{ModelLayout, MovedView, ViewMesh, WorldMesh};
use crate::method::style::Style;
use crate::scene::camera::Camera;
use crate::scene::mesh::OverdrawCounter;

/// What a frame knows of a cluster before its triangles are visited.
#[derive(Clone, Copy, PartialEq, Eq)]
enum ClusterState {
    /// Its sphere proves every triangle drawn whole with the model's vertices.
    Shared,
    /// Its triangles are tested one by one; none visited yet.
    Untested,
    /// Its triangles are tested one by one; some visited.
    Tested,
}

impl WorldMesh {
    /// The camera-relative mesh to draw with `camera` and `style` (whose layers'
    /// detail directions and density set the levels of detail), levels clamped to
    /// +-`level_limit` as the shader clamps them.
    pub fn view_mesh(&self, camera: &Camera, style: &Style, level_limit: f64) -> ViewMesh {
        self.moved_view(camera, style, level_limit, None)
            .assemble(self)
    }

    /// All of [`WorldMesh::view_mesh`] for `camera`, `style` and `level_limit`
    /// but the attributes its layout fixes (see [`MovedView`]). `spare`: a moved
    /// view no longer needed, whose lists are refilled (those it holds take no
    /// fresh memory: fresh lists' page faults were a quarter of the time of a
    /// close frame on the 1M teapot). The renderer passes what
    /// [`MovedView::into_spare`] keeps, the index list alone, within the bound
    /// of bytes a triangle.
    pub fn moved_view(
        &self,
        camera: &Camera,
        style: &Style,
        level_limit: f64,
        spare: Option<MovedView>,
    ) -> MovedView {
        self.build(camera, style, level_limit, true, spare)
    }

    /// The build; `spheres`: clusters whose spheres decide them skip the
    /// per-triangle tests (the same result: tested with it off).
    pub(super) fn build(
        &self,
        camera: &Camera,
        style: &Style,
        level_limit: f64,
        spheres: bool,
        spare: Option<MovedView>,
    ) -> MovedView {
        self.build_as(camera, style, level_limit, spheres, spare, None)
    }

    /// [`Self::build`], anchored or not as `anchored` says where it is given
    /// (the tests compare the two), else as [`Self::anchored`] decides.
    pub(super) fn build_as(
        &self,
        camera: &Camera,
        style: &Style,
        level_limit: f64,
        spheres: bool,
        spare: Option<MovedView>,
        anchored: Option<bool>,
    ) -> MovedView {
        let mut frame = ViewFrame::new(camera, style, level_limit);
        // Each cluster's state, and the nearest view depth of any in view.
        let mut nearest = f64::INFINITY;
        let mut states: Vec<ClusterState> = self
            .clusters
            .list
            .iter()
            .zip(&self.share)
            .map(|(c, share)| {
                let sphere = frame.band_sphere(DVec3::from_array(c.centre), c.radius);
                if let Some(depth) = frame.sphere_nearest(&sphere) {
                    nearest = nearest.min(depth);
                }
                if spheres && frame.sphere_keeps_shared(&sphere, share) {
                    ClusterState::Shared
                } else {
                    ClusterState::Untested
                }
            })
            .collect();
        let anchored = anchored.unwrap_or_else(|| self.anchored(&frame, nearest));
        frame.anchor = anchored.then_some(self.anchor);
        let drawn_camera = frame.drawn_camera();
        let (eye, scale) = (frame.eye, frame.scale);
        let layout = ModelLayout {
            world: self.id(),
            scale: scale.to_bits(),
        };
        // Every cluster decided by its sphere: every triangle is drawn whole
        // with the model's vertices (the clusters are runs covering them all),
        // in the order of a visit that culls nothing, so the index list and the
        // runs are those of every whole view of this layout: a whole view's
        // kept by the spare ([`MovedView::into_spare`]) are reused.
        let whole =
            spheres && !states.is_empty() && states.iter().all(|&s| s == ClusterState::Shared);
        let (mut positions, mut pieces, mut indices, mut screen, kept_runs) = match spare {
            Some(m) => {
                let reusable = whole
                    && m.layout == layout
                    && m.whole()
                    && m.indices.len() == 3 * self.triangles.len()
                    && !m.runs.runs().is_empty();
                (
                    m.positions,
                    m.pieces,
                    m.indices,
                    m.screen,
                    reusable.then_some(m.runs),
                )
            }
            None => Default::default(),
        };
        positions.clear();
        screen.clear();
        screen.resize(self.layout_vertices, None);
        pieces.clear();
        if kept_runs.is_none() {
            indices.clear();
            indices.reserve(3 * self.triangles.len());
        }
        let mut out = Emitter {
            slots: &self.layout_slots,
            pieces,
            block: self.layout_vertices,
            indices,
            overdraw: OverdrawCounter::new(&drawn_camera),
            screen,
            piece_screen: Vec::new(),
        };
        // Each shared vertex's projection at its slot, and its position there
        // (`drawn_position` of its eye-relative f64 position) unless it is drawn
        // relative to the anchor: then it is the same in every such view, and
        // the moved view does not carry it ([`MovedView::shared_positions`]).
        if let Some(anchor) = frame.anchor {
            for (i, &slot) in self.layout_slots.iter().enumerate() {
                if let Some(at) = out.screen.get_mut(slot as usize) {
                    *at = out
                        .overdraw
                        .project(drawn_position(self.positions[i] - anchor, scale));
                }
            }
        } else {
            positions.resize(self.layout_vertices, [0.0f32; 3]);
            for (i, &slot) in self.layout_slots.iter().enumerate() {
                if let Some(at) = positions.get_mut(slot as usize) {
                    *at = drawn_position(self.positions[i] - eye, scale);
                    out.screen[slot as usize] = out.overdraw.project(*at);
                }
            }
        }
        let (mut visible, mut clipped, mut tested) = (0, 0, 0);
        let (outer, inner) = (frame.world_planes(1.0), frame.world_planes(-1.0));
        let rays = frame.camera.rays();
        let mut runs = ClusterRuns::default();
        let reused = kept_runs.is_some();
        if let Some(kept) = kept_runs {
            // The kept whole view's list: its triangles counted for the
            // estimate in its order, as the visit below would emit them.
            let screen = &out.screen;
            for t in out.indices.chunks_exact(3) {
                let (a, b, c) = (t[0] as usize, t[1] as usize, t[2] as usize);
                out.overdraw.triangle(screen[a], screen[b], screen[c]);
            }
            visible = self.triangles.len();
            runs = kept;
        }
        // Plain loops and indexing below: this runs for every triangle in view, in
        // every frame (the dev profile does not inline iterator adapters away).
        let visit = |t: u32, known_inside: bool| {
            let cluster = runs.enter(&self.clusters, t, out.indices.len());
            let tri = self.triangles[t as usize];
            if let Some(state) = cluster.and_then(|k| states.get_mut(k as usize)) {
                match *state {
                    // Inside the band, within the depth split and sharing, as
                    // the tests below would find it.
                    ClusterState::Shared => {
                        visible += 1;
                        out.shared_triangle(&tri);
                        return;
                    }
                    ClusterState::Untested => {
                        *state = ClusterState::Tested;
                        tested += 1;
                    }
                    ClusterState::Tested => {}
                }
            }
            let corners = [
                self.positions[tri[0] as usize] - eye,
                self.positions[tri[1] as usize] - eye,
                self.positions[tri[2] as usize] - eye,
            ];
            // Inside every plane: known from the BVH box, or tested here.
            let inside = if known_inside {
                true
            } else {
                match frame.corners_inside(&corners) {
                    Some(all_in) => all_in,
                    None => return, // wholly outside one plane
                }
            };
            visible += 1;
            let whole = inside && frame.triangle_within_depth_split(&corners);
            if whole && frame.needs_no_origin(self, t, corners[0]) {
                out.shared_triangle(&tri);
                return;
            }
            let polygon: Vec<Corner> = (0..3)
                .map(|k| Corner {
                    rel: corners[k],
                    bary: DVec3::AXES[k],
                })
                .collect();
            if whole {
                out.piece(&frame.piece(self, &rays, t, &polygon));
                return;
            }
            clipped += 1;
            let mut polygon = polygon;
            for &(n, d) in &frame.planes {
                polygon = clip(&polygon, |c| n.dot(c.rel) + d);
                if polygon.len() < 3 {
                    return;
                }
            }
            for part in frame.cut_by_depth(polygon) {
                let piece = frame.piece(self, &rays, t, &part);
                out.piece(&piece);
            }
        };
        if !reused {
            self.tree.visit_inside(&outer, &inner, visit);
        }
        let mut pieces = out.pieces;
        if scale != 1.0 {
            // Positions were scaled in f64 before rounding to f32; tangents here (a
            // power of two: exact).
            for v in &mut pieces {
                super::scale_tangents(v, scale as f32);
            }
        }
        let sphere_clusters = states
            .iter()
            .filter(|&&s| s == ClusterState::Shared)
            .count();
        MovedView {
            layout,
            anchored: frame.anchor.is_some(),
            positions,
            pieces,
            indices: out.indices,
            camera: drawn_camera,
            visible,
            clipped,
            overdraw: out.overdraw.finish(),
            runs,
            sphere_clusters,
            tested_clusters: tested,
            clusters: self.clusters.list.len(),
            screen: out.screen,
        }
    }
}

impl WorldMesh {
    /// Whether a view mesh of `frame` draws its positions relative to the
    /// model's anchor ([`super::ViewMesh::anchored`]): where the f32 arithmetic
    /// of positions that far from it, with the eye that far from it, puts no
    /// vertex in view (none nearer than view depth `nearest`) more than
    /// [`ANCHORED_ERROR_PX`] off its place on screen
    /// ([`ViewFrame::drawn_error_px`]). A function of the world mesh and the
    /// frame's camera alone, so every build of a view decides it alike.
    fn anchored(&self, frame: &ViewFrame<'_>, nearest: f64) -> bool {
        let offset = (frame.eye - self.anchor).length();
        let error = frame.drawn_error_px(self.anchor_reach, offset, nearest);
        // (False where anything is not finite: then relative to the eye.)
        error <= ANCHORED_ERROR_PX
    }
}

/// The most pixels the f32 arithmetic of a view drawn relative to the model's
/// anchor may put a vertex off its place ([`ViewFrame::drawn_error_px`]): far
/// below the rasterizer's subpixel grid (1/256 of a pixel on lavapipe).
pub const ANCHORED_ERROR_PX: f64 = 1.0 / 1024.0;

impl ViewFrame<'_> {
    /// The camera a view mesh of this frame is drawn with ([`ViewMesh::camera`]).
    pub(super) fn drawn_camera(&self) -> Camera {
        let mut drawn = self.camera;
        if let Some(anchor) = self.anchor {
            // The eye relative to the anchor (in f64), at the positions' scale:
            // the view's translation, the rotation's image of its opposite.
            let offset = (self.eye - anchor) * self.scale;
            drawn.view.w_axis = (-(DMat3::from_mat4(drawn.view) * offset)).extend(1.0);
        }
        if self.scale != 1.0 {
            if drawn.is_orthographic() {
                // Clip w is 1: the projection takes the positions' scale out of its
                // linear part (a power of two, so exactly).
                drawn.proj *= DMat4::from_scale(DVec3::splat(1.0 / self.scale));
            } else {
                // perspective_rh, depth 0..1: w_axis.z = n f / (n - f) scales with
                // the depths, z_axis.z = f / (n - f) does not.
                drawn.proj.w_axis.z *= self.scale;
            }
        }
        drawn
    }
}

/// Far planes within `2^±DRAWN_OCTAVES` are drawn at their own scale; beyond, the
/// view mesh is scaled by a power of two (see [`drawn_scale`]).
const DRAWN_OCTAVES: f64 = 50.0;

/// The power of two a view mesh whose far plane lies at `far` is drawn scaled by:
/// 1 within `2^±50`, else `2^-k` with `2^k` nearest `far`. The shaders square
/// eye-relative positions (lengths, normalization) in f32, which overflows past
/// about 1.8e19 and loses its normal numbers below 1.1e-19: a 1e25-unit model
/// was drawn with broken lighting. Positions and tangents scaled together, and the
/// projection's depth range with them, give the same image (the levels of detail
/// compare projected tangents with pixels; normals and the light are directions).
pub(super) fn drawn_scale(far: f64) -> f64 {
    let octaves = far.log2();
    if octaves.is_finite() && octaves.abs() > DRAWN_OCTAVES {
        (-octaves.round()).exp2()
    } else {
        1.0
    }
}

#[cfg(test)]
mod tests {
    use glam::{DMat4, DVec3};

    use crate::method::style::Style;
    use crate::scene::camera::{Camera, Lens};
    use crate::scene::mesh::Overdraw;
    use crate::scene::model::torus::torus;

    /// The estimate counted while the view mesh is emitted equals a second pass
    /// over the finished mesh ([`Overdraw::of`]) to the bit: at the framing view
    /// (shared vertices), close and grazing (clipped and cut pieces), behind the
    /// model (nothing in view), and a model 2^60 units large (positions scaled).
    #[test]
    fn folded_overdraw_equals_a_second_pass() {
        let mesh = torus(8).unwrap();
        let style = Style::cross_hatch(16, 4, 1).unwrap();
        let lens = |near: f64, far: f64| Lens {
            fov_y: 0.8,
            near,
            far,
        };
        let s = 2f64.powi(60);
        let cases = [
            (1.0, DVec3::new(0.3, 0.8, 3.0), DVec3::ZERO, lens(0.1, 10.0)),
            (
                1.0,
                DVec3::new(1.2, 0.05, 0.1),
                DVec3::new(-1.0, 0.0, -0.2),
                lens(1e-3, 10.0),
            ),
            (
                1.0,
                DVec3::new(0.0, 0.0, 5.0),
                DVec3::new(0.0, 0.0, 9.0),
                lens(0.1, 10.0),
            ),
            (
                s,
                DVec3::new(0.3, 0.8, 3.0) * s,
                DVec3::ZERO,
                lens(0.1 * s, 10.0 * s),
            ),
        ];
        let mut pieces = 0;
        for (k, (size, eye, target, lens)) in cases.into_iter().enumerate() {
            let world =
                super::WorldMesh::new(&mesh, DMat4::from_scale(DVec3::splat(size))).unwrap();
            let camera = Camera::look_at(eye, target, DVec3::Y, &lens, 96, 64);
            let view = world.view_mesh(&camera, &style, 12.0);
            let again = Overdraw::of(&view.mesh.vertices, &view.mesh.indices, &view.camera);
            assert_eq!(view.overdraw, again, "case {k}");
            assert_eq!(
                view.overdraw.triangles as usize,
                view.mesh.indices.len() / 3
            );
            if k == 2 {
                assert_eq!(view.overdraw, Overdraw::default(), "nothing in view");
            } else {
                assert!(view.overdraw.covered > 0.0, "case {k}: {:?}", view.overdraw);
            }
            pieces += view.clipped;
        }
        assert!(pieces > 0, "some triangles were clipped or cut");
    }
}
