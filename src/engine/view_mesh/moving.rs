//! A moving camera that sees the whole model unclipped: its view mesh is the
//! world mesh's own layout (every triangle whole, with the model's vertices, in
//! the BVH's order of visits), so it differs from one frame to the next only in
//! its positions (relative to the eye) and its overdraw estimate.
//!
//! [`WorldMesh::view_mesh`] draws a triangle with the model's vertices where it
//! lies inside the guard band, within [`DEPTH_SPLIT`](super::DEPTH_SPLIT) in depth
//! and passes the sharing test. Where that holds for every triangle, the mesh
//! it builds is a fixed function of the world mesh but for the positions:
//! the shared vertices in the order the triangles first name them, the
//! triangles in the BVH's order (a visit that culls nothing visits every node in
//! the same order), each vertex's attributes from the model alone.
//! [`WorldMesh::moved_view`] decides that per cluster from its bounding sphere
//! (and [`ClusterShare`]), testing the triangles of a cluster the sphere does not
//! decide one by one with the build's own tests, and then computes only the
//! positions, with the build's arithmetic, and the overdraw, in the build's order:
//! the same bits as the build's mesh, for a few percent of its time.

use glam::DVec3;

use super::frame::ViewFrame;
use super::layer_draws::ClusterRuns;
use super::WorldMesh;
use crate::method::style::Style;
use crate::scene::camera::Camera;
use crate::scene::mesh::{Overdraw, OverdrawCounter};

/// Per cluster of a world mesh, bounds of what the sharing test
/// ([`ViewFrame::needs_no_origin`]) reads at its triangles' first corners.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(super) struct ClusterShare {
    /// The largest length of a first corner's world `tangent_u` (rounded up).
    pub(super) tangent_u: f64,
    /// The same of `tangent_v`.
    pub(super) tangent_v: f64,
    /// The largest least shared footprint of its triangles.
    pub(super) footprint: f64,
}

/// Each model vertex's place in the model's layout (`u32::MAX`: named by no
/// triangle), the order in which the triangles, visited as the build visits
/// them when it culls nothing, first name them; and how many are placed.
pub(super) fn layout_slots(world: &WorldMesh) -> (Vec<u32>, usize) {
    let mut slots = vec![u32::MAX; world.source.len()];
    let mut next = 0u32;
    world.tree.visit_inside(&[], &[], |t, _| {
        for i in world.triangles[t as usize] {
            if slots[i as usize] == u32::MAX {
                slots[i as usize] = next;
                next += 1;
            }
        }
    });
    (slots, next as usize)
}

impl ClusterShare {
    /// The bounds of each of `world`'s clusters.
    pub(super) fn of(world: &WorldMesh) -> Vec<Self> {
        world
            .clusters
            .list
            .iter()
            .map(|c| {
                let mut share = Self::default();
                for t in c.first..c.first + c.count {
                    let (u, v) = world.vertex_tangents(world.triangles[t as usize][0]);
                    share.tangent_u = share.tangent_u.max(u.length() * (1.0 + 1e-9));
                    share.tangent_v = share.tangent_v.max(v.length() * (1.0 + 1e-9));
                    share.footprint = share.footprint.max(world.least_shared_footprint(t));
                }
                share
            })
            .collect()
    }
}

/// Which layout a view mesh has when every triangle of its world mesh is drawn
/// whole with the model's vertices ([`super::ViewMesh::model_layout`]): the
/// world mesh and the positions' power-of-two scale (which the tangents carry).
/// Two view meshes with the same layout have the same indices and the same
/// vertices but for their positions.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ModelLayout {
    pub(super) world: u64,
    pub(super) scale: u64,
    pub(super) vertices: usize,
}

impl ModelLayout {
    /// The vertices of a mesh with this layout.
    pub fn vertices(&self) -> usize {
        self.vertices
    }
}

/// What [`WorldMesh::moved_view`] computed for a camera whose view mesh has the
/// model's layout: all of that view mesh but for what the layout fixes.
#[derive(Clone, Debug)]
pub struct MovedView {
    /// The layout ([`super::ViewMesh::model_layout`] of the view mesh).
    pub layout: ModelLayout,
    /// The position of each of its vertices ([`super::ViewMesh::mesh`]'s).
    pub positions: Vec<[f32; 3]>,
    /// [`super::ViewMesh::camera`].
    pub camera: Camera,
    /// [`super::ViewMesh::overdraw`].
    pub overdraw: Overdraw,
    /// [`super::ViewMesh::runs`].
    pub runs: ClusterRuns,
    /// Its triangles (all of the world mesh's, all visible, none clipped).
    pub triangles: usize,
    /// Clusters of the world mesh decided by their bounding spheres, of
    /// `clusters`; the others' triangles were tested one by one.
    pub sphere_clusters: usize,
    /// Clusters of the world mesh.
    pub clusters: usize,
}

impl WorldMesh {
    /// The positions and overdraw of [`WorldMesh::view_mesh`] for `camera`,
    /// `style` and `level_limit`, where that mesh has the model's layout (every
    /// triangle drawn whole with the model's vertices: see the module); `None`
    /// where it has not, or where the test is not sure (then build it). The same
    /// bits as the build's (tested), without building the vertices.
    pub fn moved_view(
        &self,
        camera: &Camera,
        style: &Style,
        level_limit: f64,
    ) -> Option<MovedView> {
        let frame = ViewFrame::new(camera, style, level_limit);
        if self.triangles.is_empty() {
            return None;
        }
        let sphere_clusters = self.keeps_layout(&frame)?;
        let drawn_camera = frame.drawn_camera();
        let mut overdraw = OverdrawCounter::new(&drawn_camera);
        let (eye, scale) = (frame.eye, frame.scale);
        // Each vertex once, in the model's order (the build's arithmetic,
        // `Emitter::shared_vertex`, and its projection), placed at its slot in
        // the layout; then the triangles in the build's order (a visit that culls
        // nothing), whose estimate sums in that order.
        let mut positions = vec![[0.0f32; 3]; self.layout_vertices];
        let mut screen = Vec::with_capacity(self.source.len());
        for (i, &slot) in self.layout_slots.iter().enumerate() {
            let p = drawn_position(self.positions[i] - eye, scale);
            screen.push(overdraw.project(p));
            if let Some(at) = positions.get_mut(slot as usize) {
                *at = p;
            }
        }
        let (mut runs, mut indices) = (ClusterRuns::default(), 0);
        self.tree.visit_inside(&[], &[], |t, _| {
            runs.enter(&self.clusters, t, indices);
            indices += 3;
            let [a, b, c] = self.triangles[t as usize];
            overdraw.triangle(screen[a as usize], screen[b as usize], screen[c as usize]);
        });
        Some(MovedView {
            layout: ModelLayout {
                world: self.id(),
                scale: scale.to_bits(),
                vertices: self.layout_vertices,
            },
            positions,
            camera: drawn_camera,
            overdraw: overdraw.finish(),
            runs,
            triangles: self.triangles.len(),
            sphere_clusters,
            clusters: self.clusters.list.len(),
        })
    }

    /// Whether every triangle is drawn whole with the model's vertices in
    /// `frame`: each cluster decided by its sphere, or else each of its
    /// triangles by the build's tests. Returns how many clusters their spheres
    /// decided; `None` where some triangle is not.
    fn keeps_layout(&self, frame: &ViewFrame<'_>) -> Option<usize> {
        let mut spheres = 0;
        for (c, share) in self.clusters.list.iter().zip(&self.share) {
            if frame.sphere_keeps_shared(DVec3::from_array(c.centre), c.radius, share) {
                spheres += 1;
                continue;
            }
            for t in c.first..c.first + c.count {
                let tri = self.triangles[t as usize];
                let corners = tri.map(|i| self.positions[i as usize] - frame.eye);
                // Inside every plane per corner: the BVH visits it, and the build
                // finds it inside (from the box or from these tests).
                if frame.corners_inside(&corners) != Some(true)
                    || !frame.triangle_within_depth_split(&corners)
                    || !frame.needs_no_origin(self, t, corners[0])
                {
                    return None;
                }
            }
        }
        Some(spheres)
    }
}

/// A shared vertex's f32 position from its eye-relative f64 one and the
/// positions' scale, as the view mesh's build writes it.
pub(super) fn drawn_position(rel: DVec3, scale: f64) -> [f32; 3] {
    let rel = rel * scale;
    [rel.x as f32, rel.y as f32, rel.z as f32]
}

#[cfg(test)]
mod tests {
    use glam::{DMat4, DVec3};

    use super::super::WorldMesh;
    use crate::method::style::Style;
    use crate::scene::camera::{Camera, Lens};
    use crate::scene::mesh::Mesh;
    use crate::scene::model::{teapot::teapot, torus::torus};

    fn lens(near: f64, far: f64) -> Lens {
        Lens {
            fov_y: 0.8,
            near,
            far,
        }
    }

    /// Checks `moved_view` against the build for `camera`: `Some` with the
    /// build's bits where the build has the model's layout, else `None` (the
    /// layout never claimed wrongly). Returns the clusters decided by spheres.
    fn agrees(world: &WorldMesh, camera: &Camera, style: &Style) -> Option<(usize, usize)> {
        let view = world.view_mesh(camera, style, 12.0);
        let moved = world.moved_view(camera, style, 12.0)?;
        assert_eq!(
            view.model_layout,
            Some(moved.layout),
            "the build has the layout"
        );
        let positions: Vec<[f32; 3]> = view.mesh.vertices.iter().map(|v| v.position).collect();
        assert_eq!(positions, moved.positions);
        assert_eq!(view.overdraw, moved.overdraw);
        assert_eq!(view.camera, moved.camera);
        assert_eq!(view.runs, moved.runs);
        assert_eq!(view.mesh.indices.len() / 3, moved.triangles);
        assert_eq!((view.visible, view.clipped), (moved.triangles, 0));
        Some((moved.sphere_clusters, moved.clusters))
    }

    /// Along an orbit with a zoom of the framing view, the positions and overdraw
    /// equal the build's to the bit, and most clusters are decided by their
    /// spheres; two views with the layout differ only in positions.
    #[test]
    fn moved_view_equals_the_build_along_an_orbit() {
        let style = Style::cross_hatch(16, 4, 1).unwrap();
        for (name, mesh) in [
            ("torus", torus(16).unwrap()),
            ("teapot", teapot(6).unwrap()),
        ] {
            let world = WorldMesh::new(&mesh, DMat4::IDENTITY).unwrap();
            let target = DVec3::new(0.0, 0.5, 0.0);
            let mut layouts = Vec::new();
            for k in 0..4 {
                let a = f64::from(k) * 2f64.to_radians();
                let d = 6.0 * 2f64.powf(-f64::from(k) / 8.0);
                let eye = target + DVec3::new(a.sin(), 0.5, a.cos()) * d;
                let camera = Camera::look_at(eye, target, DVec3::Y, &lens(0.1, 40.0), 160, 120);
                let (spheres, clusters) = agrees(&world, &camera, &style)
                    .unwrap_or_else(|| panic!("{name} {k}: the whole model in view"));
                assert!(
                    2 * spheres > clusters,
                    "{name} {k}: {spheres} of {clusters}"
                );
                layouts.push(world.view_mesh(&camera, &style, 12.0));
            }
            let strip = |m: &Mesh| {
                let mut m = m.clone();
                m.vertices.iter_mut().for_each(|v| v.position = [0.0; 3]);
                m
            };
            assert_eq!(strip(&layouts[0].mesh), strip(&layouts[3].mesh), "{name}");
            assert_ne!(
                layouts[0].mesh, layouts[3].mesh,
                "{name}: the positions moved"
            );
        }
    }

    /// An orthographic camera (no depth split; clip w is 1) moving sideways over
    /// the whole torus: the build's bits; one that cuts into it: no layout.
    #[test]
    fn orthographic_views_keep_the_build_bits() {
        let style = Style::cross_hatch(16, 4, 1).unwrap();
        let world = WorldMesh::new(&torus(16).unwrap(), DMat4::IDENTITY).unwrap();
        let view = |x: f64, half_height: f64| {
            let eye = DVec3::new(x, 3.0, 4.0);
            Camera::orthographic(eye, -eye, DVec3::Y, half_height, 0.0, 20.0, 160, 120)
        };
        for k in 0..3 {
            let (spheres, clusters) = agrees(&world, &view(0.1 * f64::from(k), 2.0), &style)
                .unwrap_or_else(|| panic!("{k}: the whole torus in view"));
            assert!(2 * spheres > clusters, "{k}: {spheres} of {clusters}");
        }
        let close = view(0.0, 0.2);
        assert_eq!(world.view_mesh(&close, &style, 12.0).model_layout, None);
        assert!(agrees(&world, &close, &style).is_none());
    }

    /// Negative controls: a view close to the surface (clipped and cut pieces,
    /// clusters culled), one from behind the near plane's reach and a grazing
    /// one have no layout, and `moved_view` says so.
    #[test]
    fn clipped_views_have_no_layout() {
        let style = Style::cross_hatch(16, 4, 1).unwrap();
        let world = WorldMesh::new(&teapot(6).unwrap(), DMat4::IDENTITY).unwrap();
        for (k, (eye, target)) in [
            (DVec3::new(0.3, 0.8, 1.6), DVec3::new(0.0, 0.7, 0.0)),
            (DVec3::new(0.0, 0.5, 0.6), DVec3::new(0.0, 0.5, 0.0)),
            (DVec3::new(4.0, 0.05, 0.0), DVec3::new(-1.0, 0.6, 0.0)),
        ]
        .into_iter()
        .enumerate()
        {
            let camera = Camera::look_at(eye, target, DVec3::Y, &lens(0.05, 40.0), 160, 120);
            let view = world.view_mesh(&camera, &style, 12.0);
            assert_eq!(view.model_layout, None, "case {k}");
            assert!(agrees(&world, &camera, &style).is_none(), "case {k}");
        }
    }

    /// A model 2^60 units large is drawn scaled (tangents too): the layout
    /// carries the scale, and the positions still equal the build's.
    #[test]
    fn scaled_views_keep_the_build_bits() {
        let style = Style::cross_hatch(16, 4, 1).unwrap();
        let s = 2f64.powi(60);
        let world = WorldMesh::new(&torus(8).unwrap(), DMat4::from_scale(DVec3::splat(s))).unwrap();
        let camera = Camera::look_at(
            DVec3::new(0.3, 2.0, 5.0) * s,
            DVec3::ZERO,
            DVec3::Y,
            &lens(0.1 * s, 40.0 * s),
            160,
            120,
        );
        agrees(&world, &camera, &style).expect("the whole torus in view");
        let near = WorldMesh::new(&torus(8).unwrap(), DMat4::IDENTITY).unwrap();
        let plain = Camera::look_at(
            DVec3::new(0.3, 2.0, 5.0),
            DVec3::ZERO,
            DVec3::Y,
            &lens(0.1, 40.0),
            160,
            120,
        );
        let (a, b) = (
            world.moved_view(&camera, &style, 12.0).unwrap().layout,
            near.moved_view(&plain, &style, 12.0).unwrap().layout,
        );
        assert_ne!(a.scale, b.scale);
    }
}
