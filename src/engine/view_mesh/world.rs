//! The mesh in f64 world space: the model's vertices, their world positions, the
//! BVH over the triangles, and the vertex outputs derived from them on use.

use glam::{DMat4, DVec3};

use super::moving::{layout_slots, ClusterShare};
use super::SHARED_UV_PIXELS;
use crate::method::shading::SurfacePoint;
use crate::scene::bvh::{BvhStats, BvhTree, Hit, Triangle};
use crate::scene::camera::Camera;
use crate::scene::clusters::Clusters;
use crate::scene::mesh::{vertex_transform, Mesh, Vertex, VertexBounds};
use crate::scene::Scene;
use crate::util::error::Result;

/// A triangle mesh in f64 world space: the vertex shader's outputs per vertex
/// (derived on demand from the model's f32 vertices and its matrix, in f64) and a
/// BVH over the triangles.
#[derive(Clone, Debug)]
pub struct WorldMesh {
    /// This mesh's own number ([`WorldMesh::id`]).
    id: u64,
    /// The model's vertices as given (object space, f32) but for their positions
    /// (`positions` holds them in world space) and with their UVs in f64
    /// ([`ModelVertex`], 80 bytes against [`Vertex`]'s 100): the vertex outputs
    /// ([`WorldMesh::vertex_point`]) and the view mesh's vertices where a triangle
    /// keeps the model's are computed from them in each use, with the same f64
    /// arithmetic each time, instead of being stored (136 + 100 bytes a vertex).
    /// This and the fields below are for reading (make a new mesh for a changed
    /// one).
    pub(super) source: Vec<ModelVertex>,
    /// The vertex shader's transforms of the model matrix (which gave
    /// `positions`), as columns: its linear part for tangents, that part's
    /// cofactor matrix for normals.
    linear: [[f64; 3]; 3],
    cofactor: [[f64; 3]; 3],
    /// Vertex indices per triangle, in the BVH's leaf order (not the mesh's): the
    /// triangle numbers of the BVH ([`WorldMesh::nearest`]) and
    /// [`WorldMesh::point`].
    pub triangles: Vec<[u32; 3]>,
    /// The world positions of the vertices: the loop over the triangles in view
    /// reads them in every frame.
    pub(super) positions: Vec<DVec3>,
    /// Per triangle, the least pixel footprint (UV units a pixel) at which it
    /// keeps the model's vertices: the least power of two at least its largest UV
    /// coordinate (magnitude) over [`SHARED_UV_PIXELS`]. Kept as its f64 bits' exponent field
    /// ([`PowerOfTwo`], 2 bytes where the f64 took 8): read with
    /// [`WorldMesh::least_shared_footprint`].
    least_shared_footprint: Vec<PowerOfTwo>,
    /// The bounds of the vertices drawn shared ([`WorldMesh::shared_vertex`]),
    /// which hold for every view mesh.
    pub(super) bounds: Option<VertexBounds>,
    /// A BVH over the world-space triangles (indexed as `triangles`), which it
    /// builds from `positions` where a query needs one ([`WorldMesh::triangle`]):
    /// a copy of them would be 72 bytes a triangle.
    pub(super) tree: BvhTree,
    /// The triangles' clusters (runs of `triangles`), with the bounds of the
    /// vertices drawn shared: the per-cluster counts of [`WorldMesh::cluster_counts`].
    pub(super) clusters: Clusters,
    /// Per cluster, the bounds of what the sharing test reads
    /// ([`ClusterShare`]): every build decides a cluster whose sphere passes
    /// without testing its triangles (they keep the model's vertices).
    pub(super) share: Vec<ClusterShare>,
    /// Each model vertex's slot in the layout every view mesh of this world
    /// mesh has ([`super::ModelLayout`]: the shared vertices first, the clipped
    /// and cut pieces after them; `u32::MAX`: in no triangle), and how many
    /// slots there are.
    pub(super) layout_slots: Vec<u32>,
    pub(super) layout_vertices: usize,
    /// The fixed point the shared vertices are drawn relative to where the
    /// view's precision allows ([`super::ViewMesh::anchored`]): the centre of
    /// the box around the vertices that some triangle names.
    pub(super) anchor: DVec3,
    /// The largest distance of such a vertex from `anchor` (rounded up).
    pub(super) anchor_reach: f64,
}

/// A model vertex as the world mesh keeps it: [`Vertex`] without its position
/// (the world mesh's f64 `positions` replace it) and with its UV in f64
/// ([`Vertex::uv_f64`]: the origin added back, as every use read it), so 80 bytes
/// where [`Vertex`] takes 100. Every field a use reads holds the value it read
/// from the [`Vertex`] before.
#[derive(Clone, Copy, Debug)]
pub(super) struct ModelVertex {
    normal: [f32; 3],
    tangent_u: [f32; 3],
    tangent_v: [f32; 3],
    color: [f32; 4],
    material_uv: [f32; 3],
    /// [`Vertex::uv_f64`].
    uv: [f64; 2],
}

impl ModelVertex {
    fn of(v: &Vertex) -> Self {
        Self {
            normal: v.normal,
            tangent_u: v.tangent_u,
            tangent_v: v.tangent_v,
            color: v.color,
            material_uv: v.material_uv,
            uv: v.uv_f64().to_array(),
        }
    }

    /// The UV, in f64.
    pub(super) fn uv_f64(&self) -> glam::DVec2 {
        glam::DVec2::from_array(self.uv)
    }
}

/// The next [`WorldMesh::id`].
static NEXT_ID: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);

fn d3(a: [f32; 3]) -> DVec3 {
    DVec3::from_array(a.map(f64::from))
}

/// `m * v` for the columns `m`, in glam's order of operations (so the same bits
/// as `DMat3 * DVec3`): `(c0 v.x + c1 v.y) + c2 v.z`.
fn mat_vec(m: &[[f64; 3]; 3], v: [f32; 3]) -> [f64; 3] {
    let [x, y, z] = [f64::from(v[0]), f64::from(v[1]), f64::from(v[2])];
    [
        m[0][0] * x + m[1][0] * y + m[2][0] * z,
        m[0][1] * x + m[1][1] * y + m[2][1] * z,
        m[0][2] * x + m[1][2] * y + m[2][2] * z,
    ]
}

/// The bytes a [`WorldMesh`] holds on the heap, per list (capacities, counted).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize)]
pub struct WorldMeshBytes {
    /// The model's f32 vertices.
    pub source: usize,
    /// The f64 world positions the per-frame loop reads.
    pub positions: usize,
    /// Vertex indices per triangle.
    pub triangles: usize,
    /// The least shared footprint per triangle.
    pub footprints: usize,
    /// The BVH: its nodes (its triangles are read from the positions; its order
    /// is the identity, not stored).
    pub bvh: usize,
    /// The clusters ([`Clusters::heap_bytes`]) and their sharing bounds (24 bytes
    /// a cluster), which every build reads ([`WorldMesh::moved_view`]).
    pub clusters: usize,
    /// Each model vertex's slot in the layout every view mesh has (4 bytes a
    /// vertex).
    pub layout: usize,
}

impl WorldMeshBytes {
    /// All of them.
    pub fn total(&self) -> usize {
        self.source
            + self.positions
            + self.triangles
            + self.footprints
            + self.bvh
            + self.clusters
            + self.layout
    }
}

impl WorldMesh {
    /// Prepares `mesh` drawn with the `model` matrix. Fails if the index count is
    /// not a multiple of three or an index is out of range.
    pub fn new(mesh: &Mesh, model: DMat4) -> Result<Self> {
        let positions = mesh.positions_f64();
        Self::with_positions(mesh, &positions, model)
    }

    /// The camera-relative mesh of `scene`: its mesh with its f64 positions.
    pub fn of_scene(scene: &Scene) -> Result<Self> {
        Self::with_positions(&scene.mesh, &scene.positions, DMat4::IDENTITY)
    }

    /// [`Self::new`] with the vertices' positions in f64 (`positions[i]` for
    /// `mesh.vertices[i]`, whose own f32 position is not read): a model placed far
    /// from the origin by f64 node transforms keeps its shape. Fails also if the
    /// counts differ.
    pub fn with_positions(mesh: &Mesh, positions: &[DVec3], model: DMat4) -> Result<Self> {
        mesh.check_triangles(positions.len())?;
        let (linear, cofactor) = vertex_transform(model);
        let positions: Vec<DVec3> = positions
            .iter()
            .map(|&p| (model * p.extend(1.0)).truncate())
            .collect();
        // Triangles renumbered in the BVH's leaf order: the loop over the triangles
        // in view reads them in memory order (12% of a build before).
        let (tree, triangles) = BvhTree::over_indexed(&mesh.indices, &positions);
        let mut world = Self {
            id: NEXT_ID.fetch_add(1, std::sync::atomic::Ordering::Relaxed),
            source: mesh.vertices.iter().map(ModelVertex::of).collect(),
            linear: linear.to_cols_array_2d(),
            cofactor: cofactor.to_cols_array_2d(),
            positions,
            triangles,
            least_shared_footprint: Vec::new(),
            bounds: None,
            tree,
            clusters: Clusters::default(),
            share: Vec::new(),
            layout_slots: Vec::new(),
            layout_vertices: 0,
            anchor: DVec3::ZERO,
            anchor_reach: 0.0,
        };
        // The bounds over the shared vertices (their list dropped at once: the
        // normal cone's axis depends on all of them).
        let shared: Vec<Vertex> = (0..world.source.len() as u32)
            .map(|i| world.shared_vertex(i))
            .collect();
        world.bounds = VertexBounds::of(&shared);
        world.clusters = Clusters::of(&world.triangles, &world.positions, |i| shared[i as usize]);
        world.least_shared_footprint = world
            .triangles
            .iter()
            .map(|t| {
                let extent = t
                    .iter()
                    .map(|&i| world.source[i as usize].uv_f64().abs().max_element())
                    .fold(0.0, f64::max);
                PowerOfTwo::of(power_of_two_at_least(extent / SHARED_UV_PIXELS))
            })
            .collect();
        world.share = ClusterShare::of(&world);
        (world.layout_slots, world.layout_vertices) = layout_slots(&world);
        (world.anchor, world.anchor_reach) = world.anchor_and_reach();
        Ok(world)
    }

    /// The centre of the box around the vertices some triangle names and their
    /// largest distance from it (rounded up), for [`WorldMesh::anchor`].
    fn anchor_and_reach(&self) -> (DVec3, f64) {
        let named = || {
            self.positions
                .iter()
                .zip(&self.layout_slots)
                .filter(|(_, &slot)| slot != u32::MAX)
                .map(|(p, _)| *p)
        };
        let (lo, hi) = named().fold(
            (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY)),
            |(lo, hi), p| (lo.min(p), hi.max(p)),
        );
        if lo.x > hi.x {
            return (DVec3::ZERO, 0.0);
        }
        let anchor = (lo + hi) * 0.5;
        let reach = named().map(|p| (p - anchor).length()).fold(0.0, f64::max);
        (anchor, reach * (1.0 + 1e-9))
    }

    /// The shared vertices of its layout ([`super::ModelLayout`]): the first
    /// vertices of each of its view meshes.
    pub fn layout_vertices(&self) -> usize {
        self.layout_vertices
    }

    /// A number no other world mesh made in this process has (a clone keeps its
    /// original's, whose contents it has): a [`super::ViewKey`] tells meshes apart
    /// by it, so a new pose (a new mesh) is never drawn with an old view mesh. A
    /// world mesh is not changed after it is made.
    pub fn id(&self) -> u64 {
        self.id
    }

    /// Triangle `tri`'s least pixel footprint at which it keeps the model's vertices
    /// (see the field).
    pub(super) fn least_shared_footprint(&self, tri: u32) -> f64 {
        self.least_shared_footprint[tri as usize].get()
    }

    /// The model's vertices.
    pub fn vertex_count(&self) -> usize {
        self.source.len()
    }

    /// Its clusters ([`crate::scene::clusters::Clusters`]).
    pub fn cluster_count(&self) -> usize {
        self.clusters.list.len()
    }

    /// The vertex shader's outputs at vertex `i` in f64: world = model * p,
    /// normal = cofactor(linear) * n, tangents = linear * t.
    pub fn vertex_point(&self, i: u32) -> SurfacePoint {
        let v = &self.source[i as usize];
        SurfacePoint {
            world: self.positions[i as usize],
            normal: DVec3::from_array(mat_vec(&self.cofactor, v.normal)),
            uv: v.uv_f64(),
            tangent_u: DVec3::from_array(mat_vec(&self.linear, v.tangent_u)),
            tangent_v: DVec3::from_array(mat_vec(&self.linear, v.tangent_v)),
            color: d3([v.color[0], v.color[1], v.color[2]]),
        }
    }

    /// The tangents of [`WorldMesh::vertex_point`] alone.
    pub(super) fn vertex_tangents(&self, i: u32) -> (DVec3, DVec3) {
        let v = &self.source[i as usize];
        (
            DVec3::from_array(mat_vec(&self.linear, v.tangent_u)),
            DVec3::from_array(mat_vec(&self.linear, v.tangent_v)),
        )
    }

    /// The view mesh's vertex `i` where a triangle keeps the model's vertices, but
    /// for its position (relative to each frame's eye): the outputs in f32 with
    /// the whole UV, and the model's colour and base colour texture coordinates.
    pub(super) fn shared_vertex(&self, i: u32) -> Vertex {
        // Plain arithmetic (no glam), the same as `vertex_point`'s: this runs for
        // each vertex of the view mesh in every frame, and the dev profile does
        // not inline glam's operators.
        let v = &self.source[i as usize];
        let f3 = |a: [f64; 3]| [a[0] as f32, a[1] as f32, a[2] as f32];
        let uv = v.uv_f64();
        Vertex {
            position: [0.0; 3],
            normal: f3(mat_vec(&self.cofactor, v.normal)),
            uv: [uv.x as f32, uv.y as f32],
            tangent_u: f3(mat_vec(&self.linear, v.tangent_u)),
            tangent_v: f3(mat_vec(&self.linear, v.tangent_v)),
            color: v.color,
            material_uv: v.material_uv,
            // The UV above is the whole one (origin included).
            uv_origin: [0.0; 4],
        }
    }

    /// Whether the model meets the ray through some pixel centre of `camera`'s
    /// image (ahead of its near plane): whether a render draws any pixel of it
    /// (up to the rasterizer's ties at edges). Pixels are tried coarse to fine
    /// (every 64th row and column, then every 16th, 4th, all), so a model in view
    /// is found after a few rays; a view that shows nothing costs one ray per
    /// pixel.
    pub fn covers_a_pixel(&self, camera: &Camera) -> bool {
        let rays = camera.rays();
        for step in [64u32, 16, 4, 1] {
            for y in (0..camera.height).step_by(step as usize) {
                for x in (0..camera.width).step_by(step as usize) {
                    let (origin, dir) = rays.through(f64::from(x), f64::from(y));
                    if self.nearest(origin, dir, f64::INFINITY).is_some() {
                        return true;
                    }
                }
            }
        }
        false
    }

    /// Triangle `tri` (numbered as [`WorldMesh::triangles`]) in world space.
    pub fn triangle(&self, tri: u32) -> Triangle {
        let [a, b, c] = self.triangles[tri as usize];
        Triangle::new(
            self.positions[a as usize],
            self.positions[b as usize],
            self.positions[c as usize],
        )
    }

    /// The nearest triangle along the ray `origin + t dir` with `0 <= t < t_max`
    /// (ties: whichever the traversal meets first), numbered as
    /// [`WorldMesh::triangles`].
    pub fn nearest(&self, origin: DVec3, dir: DVec3, t_max: f64) -> Option<Hit> {
        self.tree.nearest(|t| self.triangle(t), origin, dir, t_max)
    }

    /// The shape of its BVH and the work its build did.
    pub fn bvh_stats(&self) -> BvhStats {
        self.tree.stats()
    }

    /// What it holds on the heap, per list.
    pub fn heap_bytes(&self) -> WorldMeshBytes {
        fn bytes<T>(v: &Vec<T>) -> usize {
            v.capacity() * std::mem::size_of::<T>()
        }
        WorldMeshBytes {
            source: bytes(&self.source),
            positions: bytes(&self.positions),
            triangles: bytes(&self.triangles),
            footprints: bytes(&self.least_shared_footprint),
            bvh: self.tree.heap_bytes(),
            clusters: self.clusters.heap_bytes() + bytes(&self.share),
            layout: bytes(&self.layout_slots),
        }
    }

    /// The interpolated vertex outputs of triangle `tri` at barycentrics `w`.
    pub fn point(&self, tri: u32, w: DVec3) -> SurfacePoint {
        interpolate(&self.vertex_points(tri), w)
    }

    /// [`WorldMesh::vertex_point`] of triangle `tri`'s corners.
    pub(super) fn vertex_points(&self, tri: u32) -> [SurfacePoint; 3] {
        self.triangles[tri as usize].map(|i| self.vertex_point(i))
    }

    /// The colour and base colour texture coordinates of triangle `tri` at
    /// barycentrics `w`, as the rasterizer interpolates them.
    pub(super) fn material_at(&self, tri: u32, w: DVec3) -> ([f32; 4], [f32; 3]) {
        let [a, b, c] = self.triangles[tri as usize].map(|i| &self.source[i as usize]);
        let mix = |x: f32, y: f32, z: f32| {
            (f64::from(x) * w.x + f64::from(y) * w.y + f64::from(z) * w.z) as f32
        };
        (
            std::array::from_fn(|k| mix(a.color[k], b.color[k], c.color[k])),
            std::array::from_fn(|k| mix(a.material_uv[k], b.material_uv[k], c.material_uv[k])),
        )
    }
}

/// The vertex outputs `[a, b, c]` of a triangle's corners interpolated at
/// barycentrics `w` ([`WorldMesh::point`]).
pub(super) fn interpolate([a, b, c]: &[SurfacePoint; 3], w: DVec3) -> SurfacePoint {
    SurfacePoint {
        world: a.world * w.x + b.world * w.y + c.world * w.z,
        normal: a.normal * w.x + b.normal * w.y + c.normal * w.z,
        uv: a.uv * w.x + b.uv * w.y + c.uv * w.z,
        tangent_u: a.tangent_u * w.x + b.tangent_u * w.y + c.tangent_u * w.z,
        tangent_v: a.tangent_v * w.x + b.tangent_v * w.y + c.tangent_v * w.z,
        color: a.color * w.x + b.color * w.y + c.color * w.z,
    }
}

/// A value of [`power_of_two_at_least`] in 2 bytes, exactly: 0, a power of two
/// from 2^-1022 to 2^1023 or infinity (the exponent field of its f64 bits, whose
/// mantissa is zero), or NaN.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct PowerOfTwo(u16);

impl PowerOfTwo {
    const NAN: u16 = u16::MAX;

    /// `x`, a value [`power_of_two_at_least`] gives.
    fn of(x: f64) -> Self {
        let bits = x.to_bits();
        debug_assert!(x.is_nan() || bits & ((1u64 << 52) - 1) == 0 && x >= 0.0);
        if x.is_nan() {
            Self(Self::NAN)
        } else {
            Self((bits >> 52) as u16)
        }
    }

    fn get(self) -> f64 {
        if self.0 == Self::NAN {
            f64::NAN
        } else {
            f64::from_bits(u64::from(self.0) << 52)
        }
    }
}

/// The least power of two at least `x` (0 for `x <= 0`; infinity stays so; NaN
/// gives NaN, which no footprint is at least).
fn power_of_two_at_least(x: f64) -> f64 {
    if x.is_nan() {
        return x;
    }
    if x <= 0.0 {
        return 0.0;
    }
    let bits = x.to_bits();
    let mantissa = (1u64 << 52) - 1;
    if bits & mantissa == 0 {
        x
    } else {
        // The next exponent up (a subnormal's mantissa carries into the least
        // normal exponent).
        f64::from_bits((bits & !mantissa) + (1u64 << 52))
    }
}

#[cfg(test)]
mod tests {
    use super::{power_of_two_at_least, PowerOfTwo, WorldMesh};

    /// The world mesh's bytes, counted: the model's vertices (80 bytes each,
    /// without their f32 positions) and f64 positions, 14 bytes a triangle of
    /// indices and footprints, the BVH's nodes and the clusters (about 4 bytes a
    /// triangle); at most 110 bytes a triangle on the dense torus (the model's 100-byte vertices and f64 footprints made it
    /// 116, the f64 vertex outputs and the f32 shared vertices it kept before 340,
    /// the BVH's copy of the triangles and its order 270, its f64 boxes 195).
    #[test]
    fn world_mesh_bytes_are_counted_and_bounded() {
        let mesh = crate::scene::model::torus::torus(16).unwrap();
        let world = WorldMesh::new(&mesh, glam::DMat4::IDENTITY).unwrap();
        let (v, t) = (mesh.vertices.len(), mesh.indices.len() / 3);
        let b = world.heap_bytes();
        assert_eq!(b.source, v * 80);
        assert_eq!(b.positions, v * 24);
        assert_eq!((b.triangles, b.footprints), (t * 12, t * 2));
        // Its nodes alone: 32 bytes each (f32 boxes), at least one a triangle
        // pair (leaves of at most 2 split from 8), at most two a triangle.
        assert!(b.bvh >= t / 2 * 32 && b.bvh <= t * 2 * 32, "{b:?}");
        let per_triangle = b.total() as f64 / t as f64;
        assert!(
            per_triangle <= 110.0,
            "{per_triangle} bytes a triangle: {b:?}"
        );
        assert_eq!(world.vertex_count(), v);
    }

    /// Every copy the camera-relative path holds of a model at its framing view,
    /// counted: the world mesh, the view mesh on the CPU (held until its upload)
    /// and its GPU buffers (the same bytes: `GpuMesh` uploads the lists as they
    /// are), at most 250 bytes a triangle on the 65k-triangle torus (the scaling
    /// report measures 225 with the allocator's GPU bytes at 262k). The scene's
    /// mesh, from which the world mesh is built, is not needed after that.
    #[test]
    fn camera_relative_path_bytes_are_bounded() {
        let mesh = crate::scene::model::torus::torus(32).unwrap();
        let t = mesh.indices.len() / 3;
        let world = WorldMesh::new(&mesh, glam::DMat4::IDENTITY).unwrap();
        let scene = crate::scene::Scene::from_mesh(mesh, [0.9; 3]);
        let camera = scene.camera(320, 200, 0.0, 0.0, 0.0);
        let style = crate::method::style::Style::cross_hatch(64, 4, 1).unwrap();
        let view = world.view_mesh(&camera, &style, 12.0);
        // The framing view shows about half of the torus, drawn with the model's
        // shared vertices.
        assert!(view.visible > t / 3, "{} of {t} in view", view.visible);
        let view_bytes = view.mesh.heap_bytes();
        let uploaded = std::mem::size_of_val(view.mesh.vertices.as_slice())
            + std::mem::size_of_val(view.mesh.indices.as_slice());
        let total = world.heap_bytes().total() + view_bytes + uploaded;
        let per_triangle = total as f64 / t as f64;
        assert!(per_triangle <= 250.0, "{per_triangle} bytes a triangle");
        // The negative control: the scene's own mesh kept beside them (as the
        // scaling report kept it, with its GPU copy, before) breaks the bound.
        let kept = total + 2 * scene.mesh.heap_bytes();
        assert!(kept as f64 / t as f64 > 250.0, "{kept} bytes kept");
    }

    /// The hierarchy without its triangles answers as a [`Bvh`] holding them: the
    /// same nearest hits along rays through the torus and the same triangles
    /// visited, in the same order, inside a box of planes.
    #[test]
    fn tree_over_positions_answers_as_a_bvh_with_triangles() {
        use crate::scene::bvh::Bvh;
        use glam::DVec3;
        let mesh = crate::scene::model::torus::torus(6).unwrap();
        let world = WorldMesh::new(&mesh, glam::DMat4::from_rotation_x(0.3)).unwrap();
        let n = world.triangles.len() as u32;
        let bvh = Bvh::new((0..n).map(|t| world.triangle(t)).collect());
        let mut hits = 0;
        for k in 0..200 {
            let a = f64::from(k) * 0.37;
            let origin = DVec3::new(3.0 * a.cos(), 0.5 * (a * 1.3).sin(), 3.0 * a.sin());
            let dir = DVec3::new(-origin.x, 0.1 * a.cos(), -origin.z + 0.2 * a.sin());
            let hit = world.nearest(origin, dir, f64::INFINITY);
            assert_eq!(hit, bvh.nearest(origin, dir, f64::INFINITY), "ray {k}");
            hits += usize::from(hit.is_some());
        }
        assert!(hits > 50, "{hits} of 200 rays hit the torus");
        let planes = [(DVec3::X, -0.2), (-DVec3::Y, -0.1), (DVec3::Z, 0.3)];
        let (mut ours, mut theirs) = (Vec::new(), Vec::new());
        world
            .tree
            .visit_inside(&planes, &planes, |t, i| ours.push((t, i)));
        bvh.visit_inside(&planes, &planes, |t, i| theirs.push((t, i)));
        assert!(
            !ours.is_empty() && ours.len() < n as usize,
            "{}",
            ours.len()
        );
        assert_eq!(ours, theirs);
    }

    #[test]
    fn powers_of_two_at_least() {
        assert_eq!(power_of_two_at_least(0.0), 0.0);
        assert_eq!(power_of_two_at_least(-3.0), 0.0);
        assert_eq!(power_of_two_at_least(1.0), 1.0);
        assert_eq!(power_of_two_at_least(3.0), 4.0);
        assert_eq!(power_of_two_at_least(0.3), 0.5);
        assert_eq!(power_of_two_at_least(0.25), 0.25);
        assert_eq!(power_of_two_at_least(1e-310), f64::MIN_POSITIVE);
        assert_eq!(power_of_two_at_least(f64::MAX), f64::INFINITY);
        assert_eq!(power_of_two_at_least(f64::INFINITY), f64::INFINITY);
        assert!(power_of_two_at_least(f64::NAN).is_nan());
    }

    /// Every value of `power_of_two_at_least` comes back from its 2 bytes as it
    /// went in, to the bit.
    #[test]
    fn powers_of_two_keep_their_bits_in_two_bytes() {
        let mut values = vec![0.0, f64::INFINITY, f64::MIN_POSITIVE, f64::MAX];
        values.extend((-1022..=1023).map(|e| 2f64.powi(e)));
        values.extend([3.0, 1e-310, 0.3, -2.0, 1e300].map(power_of_two_at_least));
        for x in values {
            let x = power_of_two_at_least(x);
            assert_eq!(PowerOfTwo::of(x).get().to_bits(), x.to_bits(), "{x:e}");
        }
        assert!(PowerOfTwo::of(f64::NAN).get().is_nan());
        assert_ne!(PowerOfTwo::of(1.0), PowerOfTwo::of(2.0));
    }
}
