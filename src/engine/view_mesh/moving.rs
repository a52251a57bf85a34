//! The model's layout, which every view mesh of a world mesh has: the model's
//! vertices that some triangle names, each once at a fixed slot (the order in
//! which the triangles, visited as the build visits them when it culls
//! nothing, first name them), then the vertices of the pieces clipped or cut
//! in this view. Triangles drawn whole with the model's vertices index those
//! slots; the triangles are in the BVH's order of visits. (A view of a small
//! part of a large model so holds every shared vertex, as the framing view
//! does, and a build computes and uploads them all.)
//!
//! So two view meshes of one world mesh (drawn at one power-of-two scale)
//! differ in the shared vertices' positions alone (not even those where both
//! are anchored: relative to the model's fixed anchor), and in their pieces
//! and indices: [`WorldMesh::moved_view`] computes those (the build without the
//! attributes the layout fixes), and a renderer holding a view mesh of the
//! same layout writes them into its buffers
//! ([`crate::hatch::Renderer::view_moves`]). The build decides each cluster
//! from its bounding sphere (and [`ClusterShare`]) where it can: a cluster
//! wholly inside the band, within [`DEPTH_SPLIT`](super::DEPTH_SPLIT) and
//! passing the sharing test emits its triangles' slots without the
//! per-triangle tests; the others' triangles are tested one by one (clipped,
//! cut or given their own UV origins where they need it).

use std::borrow::Cow;

use super::layer_draws::ClusterRuns;
use super::{ViewMesh, WorldMesh};
use crate::scene::camera::Camera;
use crate::scene::mesh::{Mesh, Overdraw, Vertex};
use crate::util::error::{Error, Result};

/// Per cluster of a world mesh, bounds of what the sharing test
/// ([`super::frame::ViewFrame::needs_no_origin`]) reads at its triangles' first corners.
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

/// The layout of a world mesh's view meshes ([`super::ViewMesh::model_layout`]):
/// the world mesh and the positions' power-of-two scale (which the shared
/// vertices' tangents carry). Two view meshes with the same layout have the
/// same shared vertices but for their positions.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ModelLayout {
    pub(super) world: u64,
    pub(super) scale: u64,
}

/// What [`WorldMesh::moved_view`] computed: all of a view mesh but the
/// attributes its layout fixes.
#[derive(Clone, Debug)]
pub struct MovedView {
    /// The layout.
    pub layout: ModelLayout,
    /// Whether its positions are relative to the model's anchor
    /// ([`super::ViewMesh::anchored`]): then the shared vertices' positions are
    /// the same in every anchored view of the layout, and `positions` is empty
    /// ([`MovedView::shared_positions`] computes them).
    pub anchored: bool,
    /// The position of each shared vertex, relative to the eye (empty where
    /// `anchored`).
    pub positions: Vec<[f32; 3]>,
    /// The vertices of the clipped and cut pieces, which follow the shared ones.
    pub pieces: Vec<Vertex>,
    /// [`super::ViewMesh::mesh`]'s indices.
    pub indices: Vec<u32>,
    /// [`super::ViewMesh::camera`].
    pub camera: Camera,
    /// [`super::ViewMesh::visible`].
    pub visible: usize,
    /// [`super::ViewMesh::clipped`].
    pub clipped: usize,
    /// [`super::ViewMesh::overdraw`].
    pub overdraw: Overdraw,
    /// [`super::ViewMesh::runs`].
    pub runs: ClusterRuns,
    /// Clusters of the world mesh decided by their bounding spheres (their
    /// triangles emitted as the layout has them, untested), of `clusters`.
    pub sphere_clusters: usize,
    /// Clusters whose triangles were tested one by one (the others the BVH
    /// visited: in view, but not decided by their spheres).
    pub tested_clusters: usize,
    /// Clusters of the world mesh.
    pub clusters: usize,
    /// The pixel position of each shared vertex, for the estimate (kept for
    /// its memory, see [`WorldMesh::moved_view`]).
    pub(super) screen: Vec<Option<[f64; 2]>>,
}

impl MovedView {
    /// Whether every cluster was decided by its sphere: then every triangle is
    /// drawn whole with the model's vertices, in the order of a visit that
    /// culls nothing, so the indices are the same in every such view of its
    /// layout (a renderer holding them need not write them again).
    pub fn whole(&self) -> bool {
        self.sphere_clusters == self.clusters
    }

    /// The positions of the shared vertices of `world` (whose moved view this
    /// is) in this view: `positions`, or where it is anchored their positions
    /// relative to the anchor, the same in every anchored view of the layout.
    pub fn shared_positions<'a>(&'a self, world: &WorldMesh) -> Cow<'a, [[f32; 3]]> {
        if !self.anchored {
            return Cow::Borrowed(&self.positions);
        }
        let scale = f64::from_bits(self.layout.scale);
        let mut positions = vec![[0.0f32; 3]; world.layout_vertices];
        for (p, &slot) in world.positions.iter().zip(&world.layout_slots) {
            if let Some(at) = positions.get_mut(slot as usize) {
                *at = drawn_position(*p - world.anchor, scale);
            }
        }
        Cow::Owned(positions)
    }

    /// The view mesh: the shared vertices of `world` with these positions,
    /// then the pieces. Fails unless this is a moved view of `world` (its
    /// layout's world mesh, a position for each of its shared vertices unless
    /// anchored).
    pub fn into_view_mesh(self, world: &WorldMesh) -> Result<ViewMesh> {
        let carried = if self.anchored {
            0
        } else {
            world.layout_vertices
        };
        if self.layout.world != world.id() || self.positions.len() != carried {
            return Err(Error::invalid(
                "moved view",
                format!(
                    "of world mesh {} with {} shared positions, not of world mesh {} with {}",
                    self.layout.world,
                    self.positions.len(),
                    world.id(),
                    world.layout_vertices
                ),
            ));
        }
        Ok(self.assemble(world))
    }

    /// [`MovedView::into_view_mesh`] of `world`, whose moved view this is.
    pub(super) fn assemble(self, world: &WorldMesh) -> ViewMesh {
        let mut vertices = Vec::new();
        if !self.indices.is_empty() {
            let s = f64::from_bits(self.layout.scale) as f32;
            let positions = self.shared_positions(world);
            vertices.reserve_exact(positions.len() + self.pieces.len());
            vertices.resize(positions.len(), Vertex::default());
            for (i, &slot) in world.layout_slots.iter().enumerate() {
                if let Some(at) = vertices.get_mut(slot as usize) {
                    let mut v = world.shared_vertex(i as u32);
                    v.position = positions[slot as usize];
                    if s != 1.0 {
                        super::scale_tangents(&mut v, s);
                    }
                    *at = v;
                }
            }
            vertices.extend_from_slice(&self.pieces);
        }
        ViewMesh {
            model_layout: (!self.indices.is_empty()).then_some(self.layout),
            anchored: self.anchored,
            mesh: Mesh {
                vertices,
                indices: self.indices,
            },
            camera: self.camera,
            visible: self.visible,
            clipped: self.clipped,
            bounds: world.bounds,
            overdraw: self.overdraw,
            runs: self.runs,
            sphere_clusters: self.sphere_clusters,
            tested_clusters: self.tested_clusters,
        }
    }

    /// What a renderer keeps of it for the next moved view to refill
    /// ([`WorldMesh::moved_view`]'s `spare`): the index list alone (4 bytes an
    /// index, its capacity the model's), the largest list a moving camera
    /// writes in every frame whatever it clips, and where it is whole its
    /// cluster runs (8 bytes a cluster): the next whole view of its layout
    /// has the same list and runs, and takes them without visiting its
    /// triangles. The rest is freed: the pieces
    /// (100 bytes a piece vertex, as many as what the view clips) and the
    /// shared vertices' positions and pixel positions (36 bytes a vertex)
    /// would cost more than the bound of bytes a triangle allows at a close
    /// camera (BENCHMARKS.md, "The view mesh per frame").
    pub fn into_spare(self) -> Self {
        Self {
            positions: Vec::new(),
            pieces: Vec::new(),
            runs: if self.whole() {
                self.runs
            } else {
                ClusterRuns::default()
            },
            screen: Vec::new(),
            ..self
        }
    }

    /// The bytes its lists hold on the heap (their capacities).
    pub fn heap_bytes(&self) -> usize {
        use std::mem::size_of;
        self.positions.capacity() * size_of::<[f32; 3]>()
            + self.pieces.capacity() * size_of::<Vertex>()
            + self.indices.capacity() * size_of::<u32>()
            + self.screen.capacity() * size_of::<Option<[f64; 2]>>()
            + self.runs.heap_bytes()
    }
}

/// A shared vertex's f32 position from its eye-relative f64 one and the
/// positions' scale, as the view mesh's build writes it.
pub(super) fn drawn_position(rel: glam::DVec3, scale: f64) -> [f32; 3] {
    let rel = rel * scale;
    [rel.x as f32, rel.y as f32, rel.z as f32]
}

#[cfg(test)]
mod tests {
    use glam::{DMat4, DVec3};

    use super::super::WorldMesh;
    use super::MovedView;
    use crate::method::style::Style;
    use crate::scene::camera::{Camera, Lens};
    use crate::scene::model::{teapot::teapot, torus::torus};

    fn lens(near: f64, far: f64) -> Lens {
        Lens {
            fov_y: 0.8,
            near,
            far,
        }
    }

    /// Everything of a moved view but its counts of clusters, as bytes (f32 and
    /// f64 to the bit).
    fn bits(m: &MovedView) -> (Vec<u8>, Vec<u8>, String) {
        let mut mesh: Vec<u8> = bytemuck::cast_slice(&m.positions).to_vec();
        mesh.extend_from_slice(bytemuck::cast_slice(&m.pieces));
        (
            mesh,
            bytemuck::cast_slice(&m.indices).to_vec(),
            format!(
                "{:?} {:?} {:?} {:?} {} {} {}",
                m.layout,
                m.camera,
                m.runs,
                (m.overdraw.fragments.to_bits(), m.overdraw.covered.to_bits()),
                m.overdraw.triangles,
                m.visible,
                m.clipped
            ),
        )
    }

    /// The build deciding clusters by their spheres equals the build testing
    /// every triangle, to the bit; returns (sphere-decided, tested) clusters.
    /// The negative control: without spheres every cluster in view is tested.
    fn agrees(world: &WorldMesh, camera: &Camera, style: &Style) -> (usize, usize) {
        let moved = world.moved_view(camera, style, 12.0, None);
        let tested = world.build(camera, style, 12.0, false, None);
        assert_eq!(bits(&moved), bits(&tested));
        // Refilling the lists of another view's gives the same bits.
        let other = Camera::look_at(
            DVec3::new(0.5, 2.0, 7.0),
            DVec3::ZERO,
            DVec3::Y,
            &lens(0.1, 40.0),
            96,
            64,
        );
        let spare = world.moved_view(&other, style, 12.0, None);
        let kept = world.moved_view(camera, style, 12.0, Some(spare.clone().into_spare()));
        assert_eq!(bits(&kept), bits(&moved));
        let refilled = world.moved_view(camera, style, 12.0, Some(spare));
        assert_eq!(bits(&refilled), bits(&moved));
        assert_eq!(tested.sphere_clusters, 0);
        assert!(tested.tested_clusters >= moved.tested_clusters);
        assert_eq!(moved.clusters, world.clusters.list.len());
        let view = moved.clone().into_view_mesh(world).unwrap();
        assert_eq!(view.mesh.indices, moved.indices);
        assert_eq!(view.anchored, moved.anchored);
        let block = world.layout_vertices;
        let carried = if moved.anchored { 0 } else { block };
        assert_eq!(
            moved.positions.len(),
            carried,
            "anchored: no positions carried"
        );
        if !moved.indices.is_empty() {
            assert_eq!(
                view.mesh.vertices.len(),
                block + moved.pieces.len(),
                "the shared vertices, then the pieces"
            );
            assert_eq!(view.mesh.vertices[block..], moved.pieces[..]);
            let positions = moved.shared_positions(world);
            assert!(view.mesh.vertices[..block]
                .iter()
                .zip(positions.iter())
                .all(|(v, p)| v.position == *p));
        }
        (moved.sphere_clusters, moved.tested_clusters)
    }

    /// A mesh without its positions.
    fn strip(m: &crate::scene::mesh::Mesh) -> crate::scene::mesh::Mesh {
        let mut m = m.clone();
        m.vertices.iter_mut().for_each(|v| v.position = [0.0; 3]);
        m
    }

    /// Along an orbit with a zoom of the framing view the whole model keeps
    /// the model's vertices, most clusters decided by their spheres, drawn
    /// relative to the anchor: two views differ in their cameras alone (and
    /// relative to the eye, as the negative control, in their positions).
    #[test]
    fn moved_view_equals_the_build_along_an_orbit() {
        let style = Style::cross_hatch(16, 4, 1).unwrap();
        for (name, mesh) in [
            ("torus", torus(16).unwrap()),
            ("teapot", teapot(6).unwrap()),
        ] {
            let world = WorldMesh::new(&mesh, DMat4::IDENTITY).unwrap();
            let target = DVec3::new(0.0, 0.5, 0.0);
            let (mut views, mut relatives) = (Vec::new(), Vec::new());
            for k in 0..4 {
                let a = f64::from(k) * 2f64.to_radians();
                let d = 6.0 * 2f64.powf(-f64::from(k) / 8.0);
                let eye = target + DVec3::new(a.sin(), 0.5, a.cos()) * d;
                let camera = Camera::look_at(eye, target, DVec3::Y, &lens(0.1, 40.0), 160, 120);
                let (spheres, _) = agrees(&world, &camera, &style);
                let clusters = world.clusters.list.len();
                let whole = world.moved_view(&camera, &style, 12.0, None).whole();
                assert_eq!(whole, spheres == clusters, "{name} {k}");
                assert!(
                    2 * spheres > clusters,
                    "{name} {k}: {spheres} of {clusters}"
                );
                let view = world.view_mesh(&camera, &style, 12.0);
                assert_eq!((view.visible, view.clipped), (world.triangles.len(), 0));
                assert!(view.anchored, "{name} {k}: the whole model, anchored");
                // Relative to the eye, the same but for the positions and the
                // camera.
                let relative = world
                    .build_as(&camera, &style, 12.0, true, None, Some(false))
                    .assemble(&world);
                assert!(!relative.anchored);
                assert_eq!(strip(&relative.mesh), strip(&view.mesh), "{name} {k}");
                assert_eq!(relative.camera.proj, view.camera.proj);
                assert_ne!(relative.camera.view, view.camera.view);
                relatives.push(relative);
                views.push(view);
            }
            assert_eq!(strip(&views[0].mesh), strip(&views[3].mesh), "{name}");
            assert_eq!(views[0].mesh, views[3].mesh, "{name}: anchored, not moved");
            assert_ne!(views[0].camera, views[3].camera, "{name}: the camera moved");
            assert_ne!(
                relatives[0].mesh, relatives[3].mesh,
                "{name}: relative to the eye, the positions moved"
            );
        }
    }

    /// Views that clip, cut and cull: a close view, one from within the
    /// model's reach, a grazing one and an orthographic one cutting into the
    /// torus equal the build testing every triangle; some clusters are tested
    /// (their pieces are clipped), some decided by spheres; their shared
    /// vertices are the framing view's but for the positions.
    #[test]
    fn clipped_views_equal_the_build_testing_every_triangle() {
        let style = Style::cross_hatch(16, 4, 1).unwrap();
        let world = WorldMesh::new(&teapot(6).unwrap(), DMat4::IDENTITY).unwrap();
        let camera = |eye: DVec3, target: DVec3| {
            Camera::look_at(eye, target, DVec3::Y, &lens(0.05, 40.0), 160, 120)
        };
        let framing = world.view_mesh(
            &camera(DVec3::new(0.0, 1.0, 6.0), DVec3::new(0.0, 0.5, 0.0)),
            &style,
            12.0,
        );
        for (k, (eye, target)) in [
            (DVec3::new(0.3, 0.8, 1.6), DVec3::new(0.0, 0.7, 0.0)),
            (DVec3::new(0.0, 0.5, 0.6), DVec3::new(0.0, 0.5, 0.0)),
            (DVec3::new(4.0, 0.05, 0.0), DVec3::new(-1.0, 0.6, 0.0)),
        ]
        .into_iter()
        .enumerate()
        {
            let camera = camera(eye, target);
            let (spheres, tested) = agrees(&world, &camera, &style);
            let view = world.view_mesh(&camera, &style, 12.0);
            assert!(view.clipped > 0 && tested > 0, "case {k}: {tested}");
            assert!(
                !world.moved_view(&camera, &style, 12.0, None).whole(),
                "case {k}"
            );
            assert_eq!(
                spheres > 0,
                k != 1,
                "case {k}: {spheres} decided by spheres"
            );
            assert_eq!(view.model_layout, framing.model_layout, "case {k}");
            let block = framing.mesh.vertices.len();
            let shared = |v: &crate::scene::mesh::Vertex| crate::scene::mesh::Vertex {
                position: [0.0; 3],
                ..*v
            };
            for (a, b) in view.mesh.vertices[..block]
                .iter()
                .zip(&framing.mesh.vertices)
            {
                assert_eq!(shared(a), shared(b), "case {k}");
            }
        }
        let torus = WorldMesh::new(&torus(16).unwrap(), DMat4::IDENTITY).unwrap();
        // Looking at the tube (the axis passes through the hole).
        let (eye, forward) = (DVec3::new(1.5, 3.0, 4.0), DVec3::new(0.0, -3.0, -4.0));
        let close = Camera::orthographic(eye, forward, DVec3::Y, 0.2, 0.0, 20.0, 160, 120);
        let (_, tested) = agrees(&torus, &close, &style);
        assert!(tested > 0 && torus.view_mesh(&close, &style, 12.0).clipped > 0);
        // Nothing in view: no triangle, no layout to write into.
        let away = camera(DVec3::new(0.0, 0.5, 5.0), DVec3::new(0.0, 0.5, 9.0));
        agrees(&world, &away, &style);
        assert_eq!(world.view_mesh(&away, &style, 12.0).model_layout, None);
    }

    /// A moved view becomes a view mesh of its own world mesh alone: another
    /// world mesh of the same model (another id) or lists cut short are refused.
    #[test]
    fn moved_view_joins_its_own_world_mesh_alone() {
        let style = Style::cross_hatch(16, 4, 1).unwrap();
        let mesh = torus(4).unwrap();
        let (a, b) = (
            WorldMesh::new(&mesh, DMat4::IDENTITY).unwrap(),
            WorldMesh::new(&mesh, DMat4::IDENTITY).unwrap(),
        );
        let camera = Camera::look_at(
            DVec3::new(0.3, 2.0, 5.0),
            DVec3::ZERO,
            DVec3::Y,
            &lens(0.1, 40.0),
            96,
            64,
        );
        let moved = a.moved_view(&camera, &style, 12.0, None);
        assert!(moved.clone().into_view_mesh(&a).is_ok());
        let err = moved.clone().into_view_mesh(&b).unwrap_err().to_string();
        assert!(err.contains("moved view"), "{err}");
        let mut short = moved;
        if short.anchored {
            short.positions.push([0.0; 3]);
        } else {
            short.positions.pop();
        }
        assert!(short.into_view_mesh(&a).is_err());
    }

    /// A model 2^60 units large is drawn scaled (tangents too): the layout
    /// carries the scale, and the build's bits hold.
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
        agrees(&world, &camera, &style);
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
            world.moved_view(&camera, &style, 12.0, None).layout,
            near.moved_view(&plain, &style, 12.0, None).layout,
        );
        assert_ne!(a.scale, b.scale);
        let (big, small) = (
            world.view_mesh(&camera, &style, 12.0),
            near.view_mesh(&plain, &style, 12.0),
        );
        let t = |v: &super::ViewMesh| v.mesh.vertices[0].tangent_u;
        let drawn = (s * f64::from_bits(a.scale)) as f32;
        assert_eq!(t(&big), t(&small).map(|x| x * drawn), "tangents scaled");
        // Both anchored: the scaled positions relative to the scaled anchor,
        // and the view's translation with them, are the small model's.
        assert!(big.anchored && small.anchored);
        let p = |v: &super::ViewMesh| -> Vec<[f32; 3]> {
            v.mesh.vertices.iter().map(|v| v.position).collect()
        };
        let scaled: Vec<[f32; 3]> = p(&small).iter().map(|q| q.map(|x| x * drawn)).collect();
        assert!(p(&big) == scaled, "positions scaled");
    }

    /// The largest distance on screen, in pixels, between where the shaders'
    /// f32 arithmetic (emulated: the f32 view-projection times the f32
    /// position) puts the vertices `view` draws and where `exact` (a view of
    /// the same camera relative to the eye: the same triangles and pieces)
    /// has them in f64.
    fn drawn_error_px(view: &super::ViewMesh, exact: &super::ViewMesh) -> f64 {
        assert_eq!(view.mesh.indices, exact.mesh.indices);
        let camera = &view.camera;
        let size = glam::DVec2::new(f64::from(camera.width), f64::from(camera.height));
        let (drawn, f64_proj) = (camera.view_proj().as_mat4(), exact.camera.view_proj());
        let pixel = |c: glam::DVec4| (c.truncate().truncate() / c.w) * 0.5 * size;
        let mut worst = 0.0f64;
        for &i in &view.mesh.indices {
            let (v, e) = (
                view.mesh.vertices[i as usize].position,
                exact.mesh.vertices[i as usize].position,
            );
            let c = (drawn * glam::Vec3::from_array(v).extend(1.0)).as_dvec4();
            let e = f64_proj * glam::Vec3::from_array(e).as_dvec3().extend(1.0);
            worst = worst.max((pixel(c) - pixel(e)).abs().max_element());
        }
        worst
    }

    /// Zooming towards the torus's surface (an octave a step), the views are
    /// anchored while the bound of their f32 error holds, then relative to the
    /// eye; each equals the build testing every triangle to the bit. Where a
    /// view is anchored its emulated error is within [`ANCHORED_ERROR_PX`], and
    /// relative to the eye it is too; the negative control: the deepest view
    /// forced to the anchor is pixels off.
    #[test]
    fn anchored_views_hold_their_precision_and_switch_with_the_zoom() {
        use super::super::ANCHORED_ERROR_PX;
        let style = Style::cross_hatch(16, 4, 1).unwrap();
        let world = WorldMesh::new(&torus(16).unwrap(), DMat4::IDENTITY).unwrap();
        let focus = world.positions[world.triangles[0][0] as usize];
        let out = (focus * DVec3::new(1.0, 0.0, 1.0)).normalize() + DVec3::Y * 0.3;
        let mut anchored = Vec::new();
        for k in 0..24 {
            let d = 4.0 * 0.5f64.powi(k);
            let camera = Camera::look_at(
                focus + out * d,
                focus,
                DVec3::Y,
                &lens(d / 8.0, 40.0),
                160,
                120,
            );
            agrees(&world, &camera, &style);
            let view = world.view_mesh(&camera, &style, 12.0);
            let forced = |anchored| {
                world
                    .build_as(&camera, &style, 12.0, true, None, Some(anchored))
                    .assemble(&world)
            };
            let relative = forced(false);
            let error = drawn_error_px(&view, &relative);
            assert!(error <= ANCHORED_ERROR_PX, "step {k}: {error} px");
            anchored.push(view.anchored);
            if k == 23 {
                let error = drawn_error_px(&forced(true), &relative);
                assert!(error > 1.0, "deepest, anchored: {error} px");
            }
        }
        let switch = anchored
            .iter()
            .position(|a| !a)
            .expect("a view relative to the eye");
        assert!(switch > 0, "the farthest view anchored: {anchored:?}");
        assert!(anchored[switch..].iter().all(|a| !a), "{anchored:?}");
    }
}
