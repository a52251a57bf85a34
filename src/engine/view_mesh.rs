//! The one draw path of every mesh: a camera-relative mesh built in f64 for each
//! frame, so that zooming towards a surface never runs out of f32 precision.
//!
//! A mesh is kept in f64 world space ([`WorldMesh`], with a [`Bvh`] over its
//! triangles). For each camera, [`WorldMesh::view_mesh`]
//!
//! 1. culls the triangles outside a guard band around the view frustum (twice its
//!    width and height, between its near and far planes) with the BVH;
//! 2. clips the rest to that band in f64 and cuts pieces whose depth spans more
//!    than a factor [`DEPTH_SPLIT`] at depths `near * DEPTH_SPLIT^j`, so that no
//!    emitted vertex lies far off screen and no piece is interpolated across a
//!    huge range of pixel sizes (the rasterizer interpolates in f32: across a
//!    triangle whose corners are 2^40 pixels away the attributes would be noise);
//! 3. writes positions relative to the eye, for [`Camera::relative`] (the camera
//!    held in f64, moved to the origin), so f32 positions are precise near the eye;
//! 4. writes UVs relative to a per-piece origin, which each vertex carries
//!    ([`Vertex::uv_origin`], a double-float) and the fragment shader adds back
//!    exactly in seed space: the corners' f32 UVs are as small as the piece, so
//!    their interpolation, screen derivatives and seed-space positions stay
//!    precise. Before the split, whole periods `2^(L+1)` of the seed-space tiling
//!    at the coarsest level `L` the piece can be shaded at are dropped from the
//!    UVs (the shader reduces `uv 2^-n` mod 2 at level `n <= L`, where a period
//!    times `2^-n` is even): that changes nothing in seed space and keeps the origin
//!    small, so its double-float is exact to far below a pixel. `L` is estimated
//!    in f64 at the piece's corners, from the tangent frame (analytic LOD) and
//!    from the piece's own UV map (derivative LOD), with a margin of
//!    [`LEVEL_MARGIN`] octaves.
//!
//! Clipping and cutting compute a shared edge's new corners from its two ends in
//! a fixed order, so neighbouring triangles stay watertight. Triangles that need
//! no clipping and whose UVs are small next to their pixels' footprint
//! (`SHARED_UV_BOUND`) keep their shared vertices, so at the framing view the
//! mesh drawn is the model's own (moved to the eye).

use glam::{DMat3, DMat4, DVec2, DVec3, DVec4};

use crate::gpu::Context;
use crate::method::shading::SurfacePoint;
use crate::method::style::Style;
use crate::scene::bvh::{Bvh, Triangle};
use crate::scene::camera::{Camera, PixelRays};
use crate::scene::material::MaterialIo;
use crate::scene::mesh::Draw;
use crate::scene::mesh::Overdraw;
use crate::scene::mesh::{vertex_transform, GpuMesh, Mesh, Vertex, VertexBounds};
use crate::scene::Scene;
use crate::util::error::Result;

/// Half width and height of the clipping band around the frustum, in units of the
/// frustum's own: geometry beyond it is never seen.
const GUARD_BAND: f64 = 2.0;
/// Pieces whose depth spans more than this factor are cut at depths
/// `near * DEPTH_SPLIT^j`.
pub const DEPTH_SPLIT: f64 = 4.0;
/// Octaves added to the coarsest level estimated at a piece's corners, for the
/// whole periods its UVs drop: the level inside a piece may exceed that at its
/// corners (by more than 2 octaves near the horizon of a grazing view, where a
/// dropped period then moved strokes), and the GPU's f32 derivatives jitter. A
/// wide margin costs no precision: the piece's own origin is a double-float
/// (relative error 2^-48) and its corners' UVs are relative to it.
pub const LEVEL_MARGIN: f64 = 8.0;
/// A triangle keeps the model's vertices (absolute UVs, shared with its
/// neighbours) while its UVs are within this many times `2^level` (the first
/// layer's analytic level at its first corner): the f32 UVs then resolve a
/// pixel's footprint `density 2^level` to `2^-24 * SHARED_UV_BOUND / density`,
/// about 10^-4 of it.
const SHARED_UV_BOUND: f64 = 32.0;

/// A triangle mesh in f64 world space: the vertex shader's outputs per vertex
/// (derived on demand from the model's f32 vertices and its matrix, in f64) and a
/// BVH over the triangles.
#[derive(Clone, Debug)]
pub struct WorldMesh {
    /// The model's vertices as given (object space, f32): the vertex outputs
    /// ([`WorldMesh::vertex_point`]) and the view mesh's vertices where a triangle
    /// keeps the model's are computed from them in each use, with the same f64
    /// arithmetic each time, instead of being stored (136 + 100 bytes a vertex).
    /// This and the fields below are for reading (make a new mesh for a changed
    /// one).
    source: Vec<Vertex>,
    /// The vertex shader's transforms of the model matrix (which gave
    /// `positions`), as columns: its linear part for tangents, that part's
    /// cofactor matrix for normals.
    linear: [[f64; 3]; 3],
    cofactor: [[f64; 3]; 3],
    /// Vertex indices per triangle, in the BVH's leaf order (not the mesh's): the
    /// triangle numbers of `bvh` and [`WorldMesh::point`].
    pub triangles: Vec<[u32; 3]>,
    /// The world positions of the vertices: the loop over the triangles in view
    /// reads them in every frame.
    positions: Vec<DVec3>,
    /// Per triangle, the least footprint `2^floor(level)` at which it keeps the
    /// model's vertices: the least power of two at least its largest UV coordinate
    /// (magnitude) over [`SHARED_UV_BOUND`].
    least_shared_footprint: Vec<f64>,
    /// The bounds of the vertices drawn shared ([`WorldMesh::shared_vertex`]),
    /// which hold for every view mesh.
    bounds: Option<VertexBounds>,
    /// Over the world-space triangles (indexed as `triangles`).
    pub bvh: Bvh,
}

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

/// What [`WorldMesh::view_mesh`] built for one camera.
#[derive(Clone, Debug)]
pub struct ViewMesh {
    /// Positions relative to the eye (world axes), UVs relative to per-piece
    /// origins; drawn with the identity model matrix and a zero UV origin.
    pub mesh: Mesh,
    /// The camera to draw it with: [`Camera::relative`], its depth range scaled
    /// as the positions are where the view is beyond 2^50 or below 2^-50 units
    /// deep (then `mesh`'s positions and tangents are scaled by a power of two:
    /// the same image, within f32's range for the shaders' squares).
    pub camera: Camera,
    /// Triangles of the model that reached the view (after culling).
    pub visible: usize,
    /// Of those, how many were clipped or cut.
    pub clipped: usize,
    /// The model's [`VertexBounds`], which hold for every view mesh: its vertices
    /// interpolate the model's within its triangles (taken once, not per frame).
    pub bounds: Option<VertexBounds>,
    /// Its geometry against the pixels it covers, with `camera`: whether the depth
    /// pre-pass pays ([`crate::engine::prepass_pays`]).
    pub overdraw: Overdraw,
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
    /// The BVH: its f64 triangles, nodes and order.
    pub bvh: usize,
}

impl WorldMeshBytes {
    /// All of them.
    pub fn total(&self) -> usize {
        self.source + self.positions + self.triangles + self.footprints + self.bvh
    }
}

/// The sizes of a view mesh.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize)]
pub struct ViewCounts {
    /// Triangles drawn.
    pub triangles: usize,
    /// Triangles of the model that reached the view (after culling).
    pub visible: usize,
    /// Of those, how many were clipped or cut.
    pub clipped: usize,
}

impl ViewMesh {
    /// Uploads the mesh. A view that shows nothing gets one triangle at the eye,
    /// which the near plane clips: a draw needs buffers.
    pub fn upload(&self, ctx: &Context) -> Result<GpuMesh> {
        let mut gpu = GpuMesh::with_bounds(ctx, self.drawn(), self.bounds, "view mesh")?;
        gpu.overdraw = Some(self.overdraw);
        Ok(gpu)
    }

    /// Uploads the mesh into `slot`: into the buffers of the mesh there where they
    /// have room ([`GpuMesh::rewrite`]), so that a view mesh rebuilt in every frame
    /// reuses its buffers, else into new ones.
    ///
    /// # Safety
    /// No pending GPU work may use the mesh in `slot`.
    pub unsafe fn upload_into<'a>(
        &self,
        ctx: &Context,
        slot: &'a mut Option<GpuMesh>,
    ) -> Result<&'a GpuMesh> {
        match slot {
            Some(gpu) => {
                // SAFETY: guaranteed by the caller.
                unsafe { gpu.rewrite(ctx, self.drawn(), self.bounds, "view mesh")? };
                gpu.overdraw = Some(self.overdraw);
                Ok(gpu)
            }
            None => Ok(slot.insert(self.upload(ctx)?)),
        }
    }

    /// The mesh to draw: this one, or for a view that shows nothing one triangle at
    /// the eye, which the near plane clips (a draw needs buffers).
    fn drawn(&self) -> &Mesh {
        static NOTHING: std::sync::LazyLock<Mesh> = std::sync::LazyLock::new(|| Mesh {
            vertices: vec![Vertex::default(); 3],
            indices: vec![0, 1, 2],
        });
        if self.mesh.indices.is_empty() {
            &NOTHING
        } else {
            &self.mesh
        }
    }

    /// The draw of `gpu` (this mesh uploaded) with the model's `material`:
    /// identity model, zero UV origin.
    pub fn draw(gpu: &GpuMesh, material: Option<MaterialIo>) -> Draw {
        Draw {
            mesh: gpu.io(),
            model: DMat4::IDENTITY,
            uv_origin: [0.0, 0.0],
            material,
        }
    }
}

impl WorldMesh {
    /// Prepares `mesh` drawn with the `model` matrix. Fails if the index count is
    /// not a multiple of three or an index is out of range.
    pub fn new(mesh: &Mesh, model: DMat4) -> Result<Self> {
        let positions: Vec<DVec3> = mesh
            .vertices
            .iter()
            .map(|v| DVec3::from_array(v.position.map(f64::from)))
            .collect();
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
        let triangles: Vec<[u32; 3]> = mesh
            .indices
            .chunks_exact(3)
            .map(|t| [t[0], t[1], t[2]])
            .collect();
        let bvh = Bvh::new(
            triangles
                .iter()
                .map(|t| {
                    Triangle::new(
                        positions[t[0] as usize],
                        positions[t[1] as usize],
                        positions[t[2] as usize],
                    )
                })
                .collect(),
        );
        // Triangles renumbered in the BVH's leaf order: the loop over the triangles
        // in view reads them in memory order (12% of a build before).
        let (bvh, old) = bvh.in_leaf_order();
        let triangles: Vec<[u32; 3]> = old.iter().map(|&t| triangles[t as usize]).collect();
        let mut world = Self {
            source: mesh.vertices.clone(),
            linear: linear.to_cols_array_2d(),
            cofactor: cofactor.to_cols_array_2d(),
            positions,
            triangles,
            least_shared_footprint: Vec::new(),
            bounds: None,
            bvh,
        };
        // The bounds over the shared vertices (their list dropped at once: the
        // normal cone's axis depends on all of them).
        let shared: Vec<Vertex> = (0..world.source.len() as u32)
            .map(|i| world.shared_vertex(i))
            .collect();
        world.bounds = VertexBounds::of(&shared);
        world.least_shared_footprint = world
            .triangles
            .iter()
            .map(|t| {
                let extent = t
                    .iter()
                    .map(|&i| world.source[i as usize].uv_f64().abs().max_element())
                    .fold(0.0, f64::max);
                power_of_two_at_least(extent / SHARED_UV_BOUND)
            })
            .collect();
        Ok(world)
    }

    /// The model's vertices.
    pub fn vertex_count(&self) -> usize {
        self.source.len()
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
    fn vertex_tangents(&self, i: u32) -> (DVec3, DVec3) {
        let v = &self.source[i as usize];
        (
            DVec3::from_array(mat_vec(&self.linear, v.tangent_u)),
            DVec3::from_array(mat_vec(&self.linear, v.tangent_v)),
        )
    }

    /// The view mesh's vertex `i` where a triangle keeps the model's vertices, but
    /// for its position (relative to each frame's eye): the outputs in f32 with
    /// the whole UV, and the model's colour and base colour texture coordinates.
    fn shared_vertex(&self, i: u32) -> Vertex {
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
            // The UV above is the whole one (origin included).
            uv_origin: [0.0; 4],
            ..self.source[i as usize]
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
                    if self.bvh.nearest(origin, dir, f64::INFINITY).is_some() {
                        return true;
                    }
                }
            }
        }
        false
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
            bvh: self.bvh.heap_bytes(),
        }
    }

    /// The interpolated vertex outputs of triangle `tri` at barycentrics `w`.
    pub fn point(&self, tri: u32, w: DVec3) -> SurfacePoint {
        let [a, b, c] = self.triangles[tri as usize].map(|i| self.vertex_point(i));
        SurfacePoint {
            world: a.world * w.x + b.world * w.y + c.world * w.z,
            normal: a.normal * w.x + b.normal * w.y + c.normal * w.z,
            uv: a.uv * w.x + b.uv * w.y + c.uv * w.z,
            tangent_u: a.tangent_u * w.x + b.tangent_u * w.y + c.tangent_u * w.z,
            tangent_v: a.tangent_v * w.x + b.tangent_v * w.y + c.tangent_v * w.z,
            color: a.color * w.x + b.color * w.y + c.color * w.z,
        }
    }

    /// The colour and base colour texture coordinates of triangle `tri` at
    /// barycentrics `w`, as the rasterizer interpolates them.
    fn material_at(&self, tri: u32, w: DVec3) -> ([f32; 4], [f32; 3]) {
        let [a, b, c] = self.triangles[tri as usize].map(|i| &self.source[i as usize]);
        let mix = |x: f32, y: f32, z: f32| {
            (f64::from(x) * w.x + f64::from(y) * w.y + f64::from(z) * w.z) as f32
        };
        (
            std::array::from_fn(|k| mix(a.color[k], b.color[k], c.color[k])),
            std::array::from_fn(|k| mix(a.material_uv[k], b.material_uv[k], c.material_uv[k])),
        )
    }

    /// The camera-relative mesh to draw with `camera` and `style` (whose layers'
    /// detail directions and density set the levels of detail), levels clamped to
    /// +-`level_limit` as the shader clamps them.
    pub fn view_mesh(&self, camera: &Camera, style: &Style, level_limit: f64) -> ViewMesh {
        let frame = ViewFrame::new(camera, style, level_limit);
        let mut out = Emitter {
            mesh: Mesh {
                vertices: Vec::with_capacity(self.source.len()),
                indices: Vec::with_capacity(3 * self.triangles.len()),
            },
            shared: vec![u32::MAX; self.source.len()],
            scale: frame.scale,
        };
        let (mut visible, mut clipped) = (0, 0);
        let (outer, inner) = (frame.world_planes(1.0), frame.world_planes(-1.0));
        let rays = frame.camera.rays();
        // Plain loops and indexing below: this runs for every triangle in view, in
        // every frame (the dev profile does not inline iterator adapters away).
        self.bvh.visit_inside(&outer, &inner, |t, known_inside| {
            let tri = self.triangles[t as usize];
            let corners = [
                self.positions[tri[0] as usize] - frame.eye,
                self.positions[tri[1] as usize] - frame.eye,
                self.positions[tri[2] as usize] - frame.eye,
            ];
            // Inside every plane: known from the BVH box, or tested here.
            let inside = known_inside || {
                let (mut all_in, mut any_plane_out) = (true, false);
                for &(n, d) in &frame.planes {
                    let mut out_count = 0;
                    for c in &corners {
                        if n.dot(*c) + d > 0.0 {
                            out_count += 1;
                        }
                    }
                    all_in &= out_count == 0;
                    any_plane_out |= out_count == 3;
                }
                if any_plane_out {
                    return; // wholly outside one plane
                }
                all_in
            };
            visible += 1;
            let depth = [
                frame.depth(corners[0]),
                frame.depth(corners[1]),
                frame.depth(corners[2]),
            ];
            let (lo, hi) = (
                depth[0].min(depth[1]).min(depth[2]),
                depth[0].max(depth[1]).max(depth[2]),
            );
            let whole = inside && hi <= lo * DEPTH_SPLIT;
            if whole && frame.needs_no_origin(self, t, corners[0]) {
                out.shared_triangle(&tri, &corners, self);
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
        });
        let (mut mesh, mut camera, scale) = (out.mesh, frame.camera, frame.scale);
        if scale != 1.0 {
            // Positions were scaled in f64 before rounding to f32; tangents here (a
            // power of two: exact).
            let s = scale as f32;
            for v in &mut mesh.vertices {
                for k in 0..3 {
                    v.tangent_u[k] *= s;
                    v.tangent_v[k] *= s;
                }
            }
            // perspective_rh, depth 0..1: w_axis.z = n f / (n - f) scales with the
            // depths, z_axis.z = f / (n - f) does not.
            camera.proj.w_axis.z *= scale;
        }
        let overdraw = Overdraw::of(&mesh.vertices, &mesh.indices, &camera);
        ViewMesh {
            mesh,
            camera,
            visible,
            clipped,
            bounds: self.bounds,
            overdraw,
        }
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
fn drawn_scale(far: f64) -> f64 {
    let octaves = far.log2();
    if octaves.is_finite() && octaves.abs() > DRAWN_OCTAVES {
        (-octaves.round()).exp2()
    } else {
        1.0
    }
}

/// A corner of a clipped piece: its eye-relative position and its barycentrics
/// in the model's triangle.
#[derive(Clone, Copy, Debug)]
struct Corner {
    rel: DVec3,
    bary: DVec3,
}

/// A piece ready to emit: its corners' vertices (UVs already relative to the
/// piece's origin, which they carry).
struct Piece {
    vertices: Vec<Vertex>,
}

/// The camera of one frame, relative to its eye, and the planes of its band.
struct ViewFrame<'a> {
    eye: DVec3,
    /// The power of two positions are drawn scaled by ([`drawn_scale`]).
    scale: f64,
    camera: Camera,
    /// Towards the scene (unit).
    forward: DVec3,
    near: f64,
    /// The band's half-spaces `n . rel + d <= 0` (eye-relative world space).
    planes: [(DVec3, f64); 6],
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
    fn new(camera: &Camera, style: &'a Style, level_limit: f64) -> Self {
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
        // In view space (z towards the viewer): z <= -near, -z <= far,
        // |x| <= tx (-z), |y| <= ty (-z).
        let view_planes = [
            (DVec3::Z, near),
            (-DVec3::Z, -far),
            (DVec3::new(1.0, 0.0, tx), 0.0),
            (DVec3::new(-1.0, 0.0, tx), 0.0),
            (DVec3::new(0.0, 1.0, ty), 0.0),
            (DVec3::new(0.0, -1.0, ty), 0.0),
        ];
        Self {
            eye,
            scale: drawn_scale(far),
            camera: relative,
            forward: -(to_world * DVec3::Z),
            near,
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
    fn world_planes(&self, side: f64) -> [(DVec3, f64); 6] {
        let slack = self.eye.abs().max_element() * 1e-12;
        self.planes
            .map(|(n, d)| (n, d - n.dot(self.eye) - side * slack * n.length()))
    }

    fn depth(&self, rel: DVec3) -> f64 {
        self.forward.dot(rel)
    }

    /// `polygon` cut at the depths `near * DEPTH_SPLIT^j` inside its depth range,
    /// if that range spans more than `DEPTH_SPLIT`.
    fn cut_by_depth(&self, polygon: Vec<Corner>) -> Vec<Vec<Corner>> {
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
    fn piece(&self, mesh: &WorldMesh, rays: &PixelRays<'_>, tri: u32, corners: &[Corner]) -> Piece {
        let points: Vec<SurfacePoint> = corners
            .iter()
            .map(|c| SurfacePoint {
                world: c.rel,
                ..mesh.point(tri, c.bary)
            })
            .collect();
        let level = self.coarsest_level(mesh, rays, tri, &points);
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
                    position: f3(p.world * self.scale),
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

    /// Whether triangle `tri` (first corner at `rel`, eye-relative) can keep its
    /// UVs as they are, decided cheaply: they are within [`SHARED_UV_BOUND`] times
    /// `2^floor(level)` at the analytic level of the first layer at the first
    /// corner (clamped as the shader clamps it), that is, that footprint is at least
    /// the triangle's `least_shared_footprint`. No square root, division or
    /// logarithm: this runs for every triangle in view, in every frame.
    fn needs_no_origin(&self, mesh: &WorldMesh, tri: u32, rel: DVec3) -> bool {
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
        // The analytic level's footprint is 1 / (gt density), with gt the pixels
        // per unit along the detail direction: |num| / w^2, num the derivative of
        // the normalized position (times w^2) in pixels. The least footprint `q`
        // is reached where q gt density <= 1, squared: (q density |num|)^2 <= w^4.
        let num = DVec2::new(dx * cw - cx * dw, dy * cw - cy * dw) * 0.5 * self.size;
        let w2 = (cw * cw).max(1e-30);
        let q = mesh.least_shared_footprint[tri as usize];
        let qd = q * self.style.density;
        let (lhs, rhs) = (qd * qd * num.length_squared(), w2 * w2);
        if lhs.is_nan() || rhs.is_nan() {
            return false;
        }
        // The footprint is clamped to [1 / limit, limit].
        q <= self.footprint_limit && (q <= 1.0 / self.footprint_limit || lhs <= rhs)
    }

    /// The coarsest level of detail of any layer at the piece's corners, by both
    /// level-of-detail modes (clamped like the shader's): `level_analytic` and
    /// `level_from_derivatives` of [`crate::reference`], with what does not depend
    /// on the layer computed once per corner.
    fn coarsest_level(
        &self,
        mesh: &WorldMesh,
        rays: &PixelRays<'_>,
        tri: u32,
        points: &[SurfacePoint],
    ) -> f64 {
        let [a, b, c] = mesh.triangles[tri as usize].map(|i| mesh.vertex_point(i));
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

/// Sutherland-Hodgman: the part of `polygon` where `side(corner) <= 0`. A new
/// corner on an edge is computed from the edge's ends in a fixed order (by
/// position), so both triangles sharing the edge get the same point.
fn clip(polygon: &[Corner], side: impl Fn(&Corner) -> f64) -> Vec<Corner> {
    let mut out = Vec::with_capacity(polygon.len() + 2);
    for (i, p) in polygon.iter().enumerate() {
        let q = &polygon[(i + 1) % polygon.len()];
        let (sp, sq) = (side(p), side(q));
        if sp <= 0.0 {
            out.push(*p);
        }
        if (sp <= 0.0) != (sq <= 0.0) {
            let ((a, sa), (b, sb)) = if p.rel.to_array() < q.rel.to_array() {
                ((p, sp), (q, sq))
            } else {
                ((q, sq), (p, sp))
            };
            let t = sa / (sa - sb);
            out.push(Corner {
                rel: a.rel + (b.rel - a.rel) * t,
                bary: a.bary + (b.bary - a.bary) * t,
            });
        }
    }
    out
}

/// Collects the output mesh.
struct Emitter {
    mesh: Mesh,
    /// Output index of each model vertex drawn shared, `u32::MAX` if none yet.
    shared: Vec<u32>,
    /// The positions' scale ([`drawn_scale`]).
    scale: f64,
}

impl Emitter {
    fn shared_triangle(&mut self, tri: &[u32; 3], rel: &[DVec3; 3], mesh: &WorldMesh) {
        // Unrolled: this runs for most triangles in view, in every frame.
        self.shared_vertex(tri[0], rel[0], mesh);
        self.shared_vertex(tri[1], rel[1], mesh);
        self.shared_vertex(tri[2], rel[2], mesh);
    }

    fn shared_vertex(&mut self, i: u32, rel: DVec3, mesh: &WorldMesh) {
        let i = i as usize;
        let rel = rel * self.scale;
        if self.shared[i] == u32::MAX {
            self.shared[i] = self.mesh.vertices.len() as u32;
            self.mesh.vertices.push(Vertex {
                position: [rel.x as f32, rel.y as f32, rel.z as f32],
                ..mesh.shared_vertex(i as u32)
            });
        }
        self.mesh.indices.push(self.shared[i]);
    }

    fn piece(&mut self, piece: &Piece) {
        let base = self.mesh.vertices.len() as u32;
        self.mesh.vertices.extend_from_slice(&piece.vertices);
        for k in 1..piece.vertices.len() as u32 - 1 {
            self.mesh.indices.extend([base, base + k, base + k + 1]);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::{power_of_two_at_least, WorldMesh};
    use crate::scene::mesh::Vertex;

    /// The world mesh's bytes, counted: the model's f32 vertices and f64 positions,
    /// 20 bytes a triangle of indices and footprints, and the BVH; at most 280
    /// bytes a triangle on the dense torus (the f64 vertex outputs and the f32
    /// shared vertices it kept before made it 340).
    #[test]
    fn world_mesh_bytes_are_counted_and_bounded() {
        let mesh = crate::scene::model::torus::torus(16).unwrap();
        let world = WorldMesh::new(&mesh, glam::DMat4::IDENTITY).unwrap();
        let (v, t) = (mesh.vertices.len(), mesh.indices.len() / 3);
        let b = world.heap_bytes();
        assert_eq!(b.source, v * std::mem::size_of::<Vertex>());
        assert_eq!(b.positions, v * 24);
        assert_eq!((b.triangles, b.footprints), (t * 12, t * 8));
        // Its triangles alone are 72 bytes each (three f64 corners), its nodes more.
        assert!(b.bvh >= t * 72, "{b:?}");
        let per_triangle = b.total() as f64 / t as f64;
        assert!(
            per_triangle <= 280.0,
            "{per_triangle} bytes a triangle: {b:?}"
        );
        assert_eq!(world.vertex_count(), v);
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
}
