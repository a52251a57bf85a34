//! The one draw path of every mesh: a camera-relative mesh built in f64 for each
//! frame, so that zooming towards a surface never runs out of f32 precision.
//!
//! A mesh is kept in f64 world space ([`WorldMesh`], with a BVH over its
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
//!    or, where the bound of the shaders' f32 error then stays within
//!    [`ANCHORED_ERROR_PX`] ([`ViewMesh::anchored`]: the model's reach from its
//!    anchor and the eye's distance from it against the pixel size at the
//!    nearest depth in view, from the clusters' spheres), relative to a fixed
//!    anchor of the model (the centre of its box), for the camera moved by the
//!    anchor (its eye relative to it, computed in f64): the same image to far
//!    below the rasterizer's subpixel grid, and the shared vertices' positions
//!    are then the same for every camera;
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
//! (`SHARED_UV_PIXELS`) keep their shared vertices, so at the framing view the
//! mesh drawn is the model's own (moved to the eye).
//!
//! Every view mesh of a world mesh has the model's layout (module `moving`):
//! the model's shared vertices at fixed slots, then the pieces clipped or cut
//! in that view. A moving camera's view mesh differs from the last one in the
//! shared vertices' positions (not even those where both are anchored), its
//! pieces and its indices alone:
//! [`WorldMesh::moved_view`] computes those, and the renderer writes them into
//! the buffers it holds ([`crate::hatch::Renderer::view_moves`]). The build
//! decides each cluster by its bounding sphere where it can (wholly inside the
//! band, within the depth split and sharing: its triangles are emitted with
//! the model's vertices untested) and tests the others' triangles one by one.

mod build;
mod clip;
mod clusters;
mod emit;
mod frame;
mod layer_draws;
mod moving;
mod world;

pub use build::ANCHORED_ERROR_PX;
pub use clusters::ClusterCounts;
pub use layer_draws::{ClusterRuns, LayerDraws};
pub use moving::{ModelLayout, MovedView};
pub use world::{WorldMesh, WorldMeshBytes};

use glam::DMat4;

use crate::gpu::Context;
use crate::method::style::Style;
use crate::scene::camera::Camera;
use crate::scene::material::MaterialIo;
use crate::scene::mesh::Draw;
use crate::scene::mesh::Overdraw;
use crate::scene::mesh::{GpuMesh, Mesh, Vertex, VertexBounds};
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
/// A triangle keeps the model's vertices (absolute f32 UVs, shared with its
/// neighbours) while its largest UV coordinate `U` is within this many of its
/// pixels' footprint `F` (UV units a pixel, `density 2^level` at the first
/// layer's analytic level at its first corner, clamped as the shader clamps it;
/// the least power of two at least `U / SHARED_UV_PIXELS` is compared with it).
///
/// What the f32 UVs feed, and their error at `U = R F`, relative to a pixel:
/// - the vertex's UV is rounded to f32 once (at most 2^-24 U, an affine error
///   over the triangle: strokes move by at most `2^-24 R` px);
/// - the rasterizer interpolates it in f32 (lavapipe: a plane equation in
///   `x`, `y` and `1/w`, a few roundings of about 2^-24 U each per pixel), so a
///   fragment's UV is off by a few times `2^-24 R` px and the stroke positions
///   with it;
/// - `dFdxFine`/`dFdyFine` subtract two neighbours' interpolated UVs, each
///   rounded to f32's spacing 2^-23 U at most, so the derivatives' relative
///   error is up to about `2^-22 R` and the derivative level of detail's up to
///   `2^-22 R / ln 2` octaves; a level error moves the level fraction, which
///   fades the strokes in transition (a smoothstep over `1 / (seeds + 1)` of an
///   octave: a stroke's ink changes by up to `1.5 (seeds + 1)` times the level
///   error), so this is the strictest use;
/// - the shader's reduction to seed space, `uv 2^-n mod 2`, is exact (a power
///   of two, then a remainder) and so adds nothing; the stroke positions in seed
///   space inherit the UV's error (a pixel there is `F 2^-n`).
///
/// At `R = 2^13` the worst case is `2^-9` px for stroke positions and 0.003
/// octave for the derivative level at the first corner. Measured
/// (tests/shared_uvs.rs, `--nocapture`: a plane facing the camera drawn with its
/// f32 UVs offset by `R F`, against the same view with small UVs, lavapipe Mesa
/// 22.3.6, 160x120, densities 1/96, 1/80 and 1/128 at level fractions 0.60,
/// 0.34 and 0.01, both level-of-detail modes; pixels within 2/255 and the
/// largest difference): at 2^13 every pixel within 2/255 (largest 2/255); 2^14,
/// 99.98-100% (largest 3/255); 2^15, 99.35-100% (largest 7/255, the derivative
/// level); 2^16, 96.3-99.6%; 2^17, 89.8-97.5%. The reference tolerance asks
/// for 99.9%. So a footprint down to half the first corner's elsewhere in the
/// triangle keeps it. A triangle's depths are within [`DEPTH_SPLIT`] (4): where
/// its footprint near one corner is a quarter of the first corner's, the pixels
/// there may take f32 errors of `2^-7` px and 0.011 octave (at worst 99.35% of
/// them within 2/255): only large triangles across steep depth ranges, and the
/// zoom ladders (grazing views included) hold the tolerance. The next power of
/// two down, 2^12, would keep even those within 1/256 px and 0.006 octave, but
/// share few more triangles than before (the 1M torus 3 octaves in: 350k piece
/// vertices against 59k at 2^13 and 445k at 3072 pixels; BENCHMARKS.md, "The
/// view mesh per frame"). tests/shared_uvs.rs checks a plane at the bound keeps
/// its shared vertices and its image, and that 16 times further out the image
/// leaves the tolerance.
///
/// It was 32 footprints `2^level` before (`R = 32 / density`, 3072 at the
/// default density), and in footprints it grew for finer densities: in pixels
/// the bound is the same for every style.
const SHARED_UV_PIXELS: f64 = 8192.0;

/// Scales a view mesh vertex's tangents by `s`, the power of two its position was
/// scaled by in f64 before rounding (so exact): lighting and the analytic level of
/// detail compare them with the positions.
fn scale_tangents(v: &mut Vertex, s: f32) {
    for k in 0..3 {
        v.tangent_u[k] *= s;
        v.tangent_v[k] *= s;
    }
}

/// What [`WorldMesh::view_mesh`] built for one camera.
#[derive(Clone, Debug)]
pub struct ViewMesh {
    /// Positions relative to the eye or, where `anchored`, to the model's
    /// anchor (world axes), UVs relative to per-piece origins; drawn with the
    /// identity model matrix and a zero UV origin.
    pub mesh: Mesh,
    /// The camera to draw it with: [`Camera::relative`] (or, where `anchored`,
    /// the camera moved by the anchor: its eye relative to the anchor), its
    /// depth range scaled as the positions are where the view is beyond 2^50
    /// or below 2^-50 units deep (then `mesh`'s positions and tangents are
    /// scaled by a power of two: the same image, within f32's range for the
    /// shaders' squares).
    pub camera: Camera,
    /// Whether the positions are relative to the model's anchor, a fixed
    /// point (the centre of its box), rather than to the eye: where the f32
    /// arithmetic of that puts no vertex more than
    /// [`ANCHORED_ERROR_PX`] off its place on screen. Then the shared
    /// vertices' positions are the same for every camera, and a moving
    /// camera need not write them again.
    pub anchored: bool,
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
    /// Where each cluster's triangles start in `mesh`'s index list: its hatching
    /// draws by the layers each cluster reaches ([`WorldMesh::layer_draws`]).
    pub runs: ClusterRuns,
    /// Its layout (`None` where it draws nothing): a view mesh of another
    /// camera with the same layout has the same shared vertices but for their
    /// positions ([`WorldMesh::moved_view`]).
    pub model_layout: Option<ModelLayout>,
    /// Clusters of the world mesh decided by their bounding spheres (drawn
    /// whole with the model's vertices, their triangles untested).
    pub sphere_clusters: usize,
    /// Clusters in view whose triangles were tested one by one.
    pub tested_clusters: usize,
}

/// What a view mesh is built from: the world mesh ([`WorldMesh::id`]), the camera,
/// the style and the level limit, each to the bit. [`WorldMesh::view_mesh`] is a
/// function of these alone, so a view mesh built for an equal key is the same
/// mesh, and a renderer may draw the one it has instead of building it again
/// ([`crate::hatch::Renderer::render_world`] does). A moved camera, another pose (a
/// new world mesh), style or level limit gives another key.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ViewKey {
    world: u64,
    /// The camera, style and level limit as `Debug` writes them: every f64 in its
    /// shortest round-trip form, which tells apart any two values that differ
    /// (even a signed zero from its opposite), so equal text is equal bits.
    inputs: String,
}

impl ViewKey {
    /// The key of `world`'s view mesh for `camera`, `style` and `level_limit`.
    pub fn new(world: &WorldMesh, camera: &Camera, style: &Style, level_limit: f64) -> Self {
        Self {
            world: world.id(),
            inputs: format!("{camera:?} {style:?} {:x}", level_limit.to_bits()),
        }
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
    /// Vertices of the pieces (after the model's shared vertices): the clipped
    /// and cut triangles' and those of the triangles given their own UV origins
    /// (3 each).
    pub piece_vertices: usize,
    /// Clusters of the world mesh decided by their bounding spheres: their
    /// triangles drawn with the model's vertices without per-triangle tests.
    pub sphere_clusters: usize,
    /// Clusters in view whose triangles were tested one by one (clipped, cut or
    /// given their own UV origins where they need it).
    pub tested_clusters: usize,
    /// Whether its positions are relative to the model's anchor
    /// ([`ViewMesh::anchored`]).
    pub anchored: bool,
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
            None => {
                let mut gpu = GpuMesh::with_room(ctx, self.drawn(), self.bounds, "view mesh")?;
                gpu.overdraw = Some(self.overdraw);
                Ok(slot.insert(gpu))
            }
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
