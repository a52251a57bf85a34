//! Triangle meshes with the attributes the hatching needs: position, normal, UV, the
//! unnormalized tangent frame (dP/du, dP/dv) for the analytic level of detail, and
//! the material inputs of the tone (vertex colour, base colour texture coordinates).
//! [`Vertex`] is rptam's own vertex; a host's vertex buffers are drawn in their own
//! layout, described by a [`VertexFormat`] ([`format`](mod@format)).

pub mod format;
pub mod overdraw;

use ash::vk;

use glam::{DMat3, DMat4, DVec3};

use crate::gpu::{Buffer, BufferDesc, Context};
use crate::scene::material::MaterialIo;
use crate::util::error::{Error, Result};
pub use format::{Attribute, Tangent, VertexFormat, VertexInput};
pub use overdraw::Overdraw;
pub(crate) use overdraw::OverdrawCounter;

/// One vertex, as the vertex shader reads it: rptam's own vertex layout
/// ([`VertexFormat::RPTAM`]). 100 bytes, tightly packed, one binding:
///
/// | field | format | offset |
/// |---|---|---|
/// | `position` | `R32G32B32_SFLOAT` | 0 |
/// | `normal` | `R32G32B32_SFLOAT` | 12 |
/// | `uv` | `R32G32_SFLOAT` | 24 |
/// | `tangent_u` (dP/du) | `R32G32B32_SFLOAT` | 32 |
/// | `tangent_v` (dP/dv) | `R32G32B32_SFLOAT` | 44 |
/// | `color` (linear RGBA) | `R32G32B32A32_SFLOAT` | 56 |
/// | `material_uv` (u, v, image) | `R32G32B32_SFLOAT` | 72 |
/// | `uv_origin` (hi u, hi v, lo u, lo v) | `R32G32B32A32_SFLOAT` | 84 |
///
/// The shader locations they are read at are [`crate::gpu::layout::VertexLocation`]'s,
/// declared once with the shader's inputs (`shader_vertex_inputs!`).
///
/// `uv` is the stroke parameterization, relative to `uv_origin` (a double-float,
/// hi + lo; zero for absolute UVs), which the fragment shader adds back in seed
/// space exactly, as the frame's `uv_origin`. The shader takes it from a triangle's
/// first vertex (`flat`): the vertices of a triangle must carry the same origin.
/// Small UVs next to an origin keep their f32 bits, so that their screen
/// derivatives and their position in seed space stay precise at any zoom
/// ([`crate::engine::view_mesh`] writes them). `material_uv` addresses the base colour
/// texture ([`crate::scene::material`]), a negative image index meaning none (white). The tone
/// uses the luminance of frame base colour x `color` x texture.
/// [`Vertex::default`] is white with no texture. [`crate::scene::model`] fills tangents and
/// materials for loaded models. It is one [`VertexFormat`] ([`VertexFormat::RPTAM`]);
/// a host draws its own vertex buffers in their own format ([`format`](mod@format)).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct Vertex {
    /// Object-space position.
    pub position: [f32; 3],
    /// Object-space normal (need not be unit length).
    pub normal: [f32; 3],
    /// Surface parameter (u, v).
    pub uv: [f32; 2],
    /// dP/du in object space.
    pub tangent_u: [f32; 3],
    /// dP/dv in object space.
    pub tangent_v: [f32; 3],
    /// Linear RGBA multiplied into the base colour (a glTF primitive's base colour
    /// factor times its `COLOR_0`); alpha is not used.
    pub color: [f32; 4],
    /// Base colour texture coordinates and image index (negative: no texture).
    pub material_uv: [f32; 3],
    /// The origin `uv` is relative to, as a double-float: (hi u, hi v, lo u, lo v).
    pub uv_origin: [f32; 4],
}

impl Vertex {
    /// The vertex's UV in f64: `uv_origin` (hi + lo) plus `uv`.
    pub fn uv_f64(&self) -> glam::DVec2 {
        let [hu, hv, lu, lv] = self.uv_origin.map(f64::from);
        glam::DVec2::new(
            hu + lu + f64::from(self.uv[0]),
            hv + lv + f64::from(self.uv[1]),
        )
    }
}

impl Default for Vertex {
    /// All zero but the colour (white) and the texture image (-1: none).
    fn default() -> Self {
        Self {
            position: [0.0; 3],
            normal: [0.0; 3],
            uv: [0.0; 2],
            tangent_u: [0.0; 3],
            tangent_v: [0.0; 3],
            color: [1.0; 4],
            material_uv: [0.0, 0.0, -1.0],
            uv_origin: [0.0; 4],
        }
    }
}

/// An indexed triangle list.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Mesh {
    /// The vertices.
    pub vertices: Vec<Vertex>,
    /// Three indices per triangle.
    pub indices: Vec<u32>,
}

impl Mesh {
    /// The vertices' positions in f64 (exactly: every f32 is a double).
    pub fn positions_f64(&self) -> Vec<DVec3> {
        self.vertices
            .iter()
            .map(|v| DVec3::from_array(v.position.map(f64::from)))
            .collect()
    }

    /// Checks what a triangle mesh drawn from `positions` (one per vertex, in f64)
    /// needs: as many positions as vertices, whole triangles and every index
    /// naming a vertex. The camera-relative mesh and the f64 reference take their
    /// positions this way.
    pub fn check_triangles(&self, positions: usize) -> Result<()> {
        if positions != self.vertices.len() {
            return Err(Error::invalid(
                "mesh",
                format!(
                    "{positions} f64 positions for {} vertices",
                    self.vertices.len()
                ),
            ));
        }
        if !self.indices.len().is_multiple_of(3) {
            return Err(Error::invalid(
                "mesh",
                format!("{} indices: not a multiple of 3", self.indices.len()),
            ));
        }
        if let Some(i) = self
            .indices
            .iter()
            .find(|&&i| i as usize >= self.vertices.len())
        {
            return Err(Error::invalid(
                "mesh",
                format!("index {i} is past the vertex count {}", self.vertices.len()),
            ));
        }
        Ok(())
    }

    /// The bytes its two lists hold on the heap (their capacity, counted).
    pub fn heap_bytes(&self) -> usize {
        std::mem::size_of_val(self.vertices.as_slice())
            + (self.vertices.capacity() - self.vertices.len()) * std::mem::size_of::<Vertex>()
            + self.indices.capacity() * std::mem::size_of::<u32>()
    }
}

/// What a mesh's vertices say about the tone of its pixels: a cone holding the
/// direction of every vertex normal and the range of the vertex colours. The
/// hatcher bounds the tone any pixel can have from it and skips the layers no
/// pixel reaches ([`crate::method::reach::Reach`]).
///
/// Interpolated normals are positive combinations of the vertex normals, so they
/// stay inside a cone narrower than a half space; a wider cone is recorded as no
/// cone (any direction). Interpolated colours stay inside the vertex colours' range.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VertexBounds {
    /// Unit axis (object space) and cosine of the half angle of a cone holding every
    /// normal direction; `None`: any direction.
    pub normal_cone: Option<([f64; 3], f64)>,
    /// Least vertex colour per channel (rgb).
    pub color_min: [f64; 3],
    /// Largest vertex colour per channel (rgb).
    pub color_max: [f64; 3],
    /// Whether some vertex samples the base colour texture (`material_uv` image >= 0).
    pub textured: bool,
}

impl VertexBounds {
    /// The bounds of `vertices`; `None` without vertices or with a value that is not
    /// finite (then nothing is skipped).
    pub fn of(vertices: &[Vertex]) -> Option<Self> {
        if vertices.is_empty() {
            return None;
        }
        // Plain loops: the dev profile does not inline iterator adapters away
        // (4.5x faster on a 9240-vertex mesh).
        let unit = |n: [f32; 3]| {
            let n = [f64::from(n[0]), f64::from(n[1]), f64::from(n[2])];
            let len = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
            // The shader's fallback for a zero normal is a world direction: no cone.
            (len > 1e-20).then(|| [n[0] / len, n[1] / len, n[2] / len])
        };
        let mut color_min = [f64::INFINITY; 3];
        let mut color_max = [f64::NEG_INFINITY; 3];
        let (mut sum, mut any_zero, mut textured) = ([0.0f64; 3], false, false);
        for v in vertices {
            let [r, g, b, a] = v.color;
            let [mu, mv, layer] = v.material_uv;
            let [nx, ny, nz] = v.normal;
            let finite = nx.is_finite()
                && ny.is_finite()
                && nz.is_finite()
                && r.is_finite()
                && g.is_finite()
                && b.is_finite()
                && a.is_finite()
                && mu.is_finite()
                && mv.is_finite()
                && layer.is_finite();
            if !finite {
                return None;
            }
            match unit(v.normal) {
                Some(n) => {
                    sum[0] += n[0];
                    sum[1] += n[1];
                    sum[2] += n[2];
                }
                None => any_zero = true,
            }
            let rgb = [f64::from(r), f64::from(g), f64::from(b)];
            color_min = [
                color_min[0].min(rgb[0]),
                color_min[1].min(rgb[1]),
                color_min[2].min(rgb[2]),
            ];
            color_max = [
                color_max[0].max(rgb[0]),
                color_max[1].max(rgb[1]),
                color_max[2].max(rgb[2]),
            ];
            textured |= layer >= 0.0;
        }
        let len = (sum[0] * sum[0] + sum[1] * sum[1] + sum[2] * sum[2]).sqrt();
        let normal_cone = if any_zero || len < 1e-9 * vertices.len() as f64 {
            None
        } else {
            let axis = [sum[0] / len, sum[1] / len, sum[2] / len];
            let mut cos = 1.0f64;
            for v in vertices {
                if let Some(n) = unit(v.normal) {
                    cos = cos.min(n[0] * axis[0] + n[1] * axis[1] + n[2] * axis[2]);
                }
            }
            // Rounding margin; a cone of half angle 90 degrees or more is not convex.
            let cos = cos - 1e-9;
            (cos > 0.0).then_some((axis, cos))
        };
        Some(Self {
            normal_cone,
            color_min,
            color_max,
            textured,
        })
    }
}

/// The buffers of one indexed draw, owned by whoever made them (a host engine or a
/// [`GpuMesh`]): vertices in the layout its [`VertexFormat`] describes (rptam's
/// [`Vertex`] or the host's own), `u16` or `u32` indices, and optionally what the
/// vertices say about the tone ([`VertexBounds`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MeshIo {
    /// Vertex buffer (usage `VERTEX_BUFFER`).
    pub vertices: vk::Buffer,
    /// Where each attribute sits in a vertex ([`VertexFormat::RPTAM`] for
    /// [`Vertex`]s).
    pub format: VertexFormat,
    /// Byte offset of vertex 0.
    pub vertex_offset: vk::DeviceSize,
    /// Index buffer (usage `INDEX_BUFFER`).
    pub indices: vk::Buffer,
    /// Byte offset of the first index.
    pub index_offset: vk::DeviceSize,
    /// `UINT16` or `UINT32`.
    pub index_type: vk::IndexType,
    /// Indices to draw (a multiple of 3).
    pub index_count: u32,
    /// Bounds of the drawn vertices ([`VertexBounds::of`]): with them the hatcher
    /// skips the layers no pixel can reach; `None`: every layer is drawn.
    pub bounds: Option<VertexBounds>,
    /// What its geometry costs against the pixels it covers, for this frame's
    /// camera ([`overdraw`]): with it the hatcher runs the depth pre-pass
    /// only where that pays; `None`: as the settings say.
    pub overdraw: Option<Overdraw>,
}

/// The vertex shader's transform of a vertex in f64: world = model * p, normal =
/// cofactor(linear) * n, tangents = linear * t, with `linear` the upper 3x3 of
/// `model`. Returns (linear, cofactor).
pub fn vertex_transform(model: DMat4) -> (DMat3, DMat3) {
    let linear = DMat3::from_mat4(model);
    let cofactor = DMat3::from_cols(
        linear.y_axis.cross(linear.z_axis),
        linear.z_axis.cross(linear.x_axis),
        linear.x_axis.cross(linear.y_axis),
    );
    (linear, cofactor)
}

impl MeshIo {
    /// A draw of `index_count` `u32` indices from the start of both buffers, the
    /// vertices being [`Vertex`]s.
    pub fn u32(vertices: vk::Buffer, indices: vk::Buffer, index_count: u32) -> Self {
        Self {
            vertices,
            format: VertexFormat::RPTAM,
            vertex_offset: 0,
            indices,
            index_offset: 0,
            index_type: vk::IndexType::UINT32,
            index_count,
            bounds: None,
            overdraw: None,
        }
    }

    /// The same draw with the bounds of its vertices.
    pub fn with_bounds(self, bounds: Option<VertexBounds>) -> Self {
        Self { bounds, ..self }
    }

    /// The same draw of vertices in `format`.
    pub fn with_format(self, format: VertexFormat) -> Self {
        Self { format, ..self }
    }

    /// The same draw with the estimate of its overdraw for this frame.
    pub fn with_overdraw(self, overdraw: Option<Overdraw>) -> Self {
        Self { overdraw, ..self }
    }
}

/// A mesh placed in the world.
#[derive(Clone, Copy, Debug)]
pub struct Draw {
    /// The mesh's buffers (rptam's [`crate::scene::mesh::GpuMesh::io`] or a host's own,
    /// in the layout its [`MeshIo::format`] describes).
    pub mesh: MeshIo,
    /// Object to world.
    pub model: DMat4,
    /// Added to the mesh's UVs in seed space (zero for absolute UVs; see
    /// [`crate::scene::plane`] for camera-relative UVs).
    pub uv_origin: [f64; 2],
    /// The base colour texture the vertices' `material_uv` address
    /// ([`crate::scene::material::GpuBaseColor::io`]); `None`: none, drawn with
    /// pipelines without the texture path (`SpecConstant::BaseColorTextures`
    /// false: every vertex is shaded as if its `material_uv` addressed no image).
    pub material: Option<MaterialIo>,
}

/// A mesh uploaded to the GPU.
pub struct GpuMesh {
    /// Vertex buffer.
    pub vertices: Buffer,
    /// Index buffer (u32).
    pub indices: Buffer,
    /// Number of indices.
    pub index_count: u32,
    /// What its vertices say about the tone.
    pub bounds: Option<VertexBounds>,
    /// The overdraw estimate of the view it was built for (a view mesh's), given
    /// to its draws.
    pub overdraw: Option<Overdraw>,
}

impl GpuMesh {
    /// Uploads `mesh`.
    pub fn new(ctx: &Context, mesh: &Mesh, name: &str) -> Result<Self> {
        Self::with_bounds(ctx, mesh, VertexBounds::of(&mesh.vertices), name)
    }

    /// Uploads `mesh`, whose vertices lie within `bounds` (known already, as for a
    /// view mesh, whose model's bounds hold for it).
    pub fn with_bounds(
        ctx: &Context,
        mesh: &Mesh,
        bounds: Option<VertexBounds>,
        name: &str,
    ) -> Result<Self> {
        Self::upload(ctx, mesh, bounds, name, |bytes| bytes.max(4) as u64)
    }

    /// [`GpuMesh::with_bounds`] into buffers with room to grow (an eighth more
    /// than it needs), for a mesh rewritten in every frame whose size changes a
    /// little, like a view mesh's clipped pieces ([`GpuMesh::rewrite_moved`]).
    pub fn with_room(
        ctx: &Context,
        mesh: &Mesh,
        bounds: Option<VertexBounds>,
        name: &str,
    ) -> Result<Self> {
        Self::upload(ctx, mesh, bounds, name, room_for)
    }

    /// Uploads `mesh` into buffers of `size(bytes)` bytes each.
    fn upload(
        ctx: &Context,
        mesh: &Mesh,
        bounds: Option<VertexBounds>,
        name: &str,
        size: impl Fn(usize) -> u64,
    ) -> Result<Self> {
        if mesh.indices.is_empty() || mesh.vertices.is_empty() {
            return Err(crate::Error::invalid(
                format!("mesh {name:?}"),
                "has no triangles",
            ));
        }
        let buffer = |bytes: &[u8], usage, what: &str| -> Result<Buffer> {
            let desc = BufferDesc::upload(size(bytes.len()), usage);
            let mut buffer = ctx.scoped(Buffer::new(ctx, &desc, &format!("{name} {what}"))?);
            buffer.write(0, bytes)?;
            Ok(crate::gpu::Scoped::into_inner(buffer))
        };
        let vertices = ctx.scoped(buffer(
            bytemuck::cast_slice(&mesh.vertices),
            vk::BufferUsageFlags::VERTEX_BUFFER,
            "vertices",
        )?);
        let indices = buffer(
            bytemuck::cast_slice(&mesh.indices),
            vk::BufferUsageFlags::INDEX_BUFFER,
            "indices",
        )?;
        Ok(Self {
            vertices: crate::gpu::Scoped::into_inner(vertices),
            indices,
            index_count: mesh.indices.len() as u32,
            bounds,
            overdraw: None,
        })
    }

    /// Writes `mesh`, whose vertices lie within `bounds`, into these buffers where
    /// it fits, else into new ones with room to grow (an eighth more), so
    /// that a mesh rebuilt in every frame, like a view mesh, is not reallocated in
    /// every frame.
    ///
    /// # Safety
    /// No pending GPU work may use it.
    pub unsafe fn rewrite(
        &mut self,
        ctx: &Context,
        mesh: &Mesh,
        bounds: Option<VertexBounds>,
        name: &str,
    ) -> Result<()> {
        // Nothing drawn from it until both buffers hold the new mesh.
        self.index_count = 0;
        if mesh.indices.is_empty() || mesh.vertices.is_empty() {
            return Err(crate::Error::invalid(
                format!("mesh {name:?}"),
                "has no triangles",
            ));
        }
        let vertices: &[u8] = bytemuck::cast_slice(&mesh.vertices);
        let indices: &[u8] = bytemuck::cast_slice(&mesh.indices);
        for (buffer, bytes, usage, what) in [
            (
                &mut self.vertices,
                vertices,
                vk::BufferUsageFlags::VERTEX_BUFFER,
                "vertices",
            ),
            (
                &mut self.indices,
                indices,
                vk::BufferUsageFlags::INDEX_BUFFER,
                "indices",
            ),
        ] {
            if bytes.len() as u64 > buffer.desc.size {
                let size = room_for(bytes.len());
                let grown = Buffer::new(
                    ctx,
                    &BufferDesc::upload(size, usage),
                    &format!("{name} {what}"),
                )?;
                let old = std::mem::replace(buffer, grown);
                // SAFETY: guaranteed by the caller.
                unsafe { old.destroy(ctx) };
            }
            buffer.write(0, bytes)?;
        }
        self.index_count = mesh.indices.len() as u32;
        self.bounds = bounds;
        Ok(())
    }

    /// Whether its buffers hold `vertices` vertices and `indices` indices.
    pub fn fits(&self, vertices: usize, indices: usize) -> bool {
        let stride = std::mem::size_of::<Vertex>() as u64;
        vertices as u64 * stride <= self.vertices.desc.size
            && indices as u64 * 4 <= self.indices.desc.size
    }

    /// Writes `positions` over the positions of its first `block` vertices
    /// (leaving their other bytes as they are; `None`: the positions they hold
    /// are the ones), `tail` as the vertices after those and `indices` as its
    /// index list (`None`: the list it holds is the one): the mesh drawn is the
    /// one it held but for those (a view mesh of a moving camera whose layout is
    /// the one these buffers hold). Fails if they do not fit ([`GpuMesh::fits`])
    /// or `positions` are not `block`.
    ///
    /// # Safety
    /// No pending GPU work may use it.
    pub unsafe fn rewrite_moved(
        &mut self,
        block: usize,
        positions: Option<&[[f32; 3]]>,
        tail: &[Vertex],
        indices: Option<&[u32]>,
    ) -> Result<()> {
        const STRIDE: usize = std::mem::size_of::<Vertex>();
        const AT: usize = std::mem::offset_of!(Vertex, position);
        let index_count = indices.map_or(self.index_count as usize, <[u32]>::len);
        // Nothing drawn from it until both buffers hold the new mesh.
        self.index_count = 0;
        let given = positions.map_or(block, <[[f32; 3]]>::len);
        if !self.fits(block + tail.len(), index_count) || given != block {
            return Err(Error::invalid(
                "view mesh",
                format!(
                    "{} + {} vertices ({given} positions) and {} indices for buffers of {} and {} bytes",
                    block,
                    tail.len(),
                    index_count,
                    self.vertices.desc.size,
                    self.indices.desc.size
                ),
            ));
        }
        if let Some(positions) = positions {
            let bytes = self.vertices.mapped_mut()?;
            for (vertex, p) in bytes.chunks_exact_mut(STRIDE).zip(positions) {
                vertex[AT..AT + 12].copy_from_slice(bytemuck::bytes_of(p));
            }
        }
        self.vertices
            .write(block * STRIDE, bytemuck::cast_slice(tail))?;
        if let Some(indices) = indices {
            self.indices.write(0, bytemuck::cast_slice(indices))?;
        }
        self.index_count = index_count as u32;
        Ok(())
    }

    /// Its buffers for a draw, with the bounds of its vertices.
    pub fn io(&self) -> MeshIo {
        MeshIo::u32(self.vertices.raw, self.indices.raw, self.index_count)
            .with_bounds(self.bounds)
            .with_overdraw(self.overdraw)
    }

    /// Destroys both buffers.
    ///
    /// # Safety
    /// No pending GPU work may use it.
    pub unsafe fn destroy(self, ctx: &Context) {
        // SAFETY: guaranteed by the caller.
        unsafe { self.vertices.destroy(ctx) };
        // SAFETY: guaranteed by the caller.
        unsafe { self.indices.destroy(ctx) };
    }
}

crate::gpu::scoped::impl_destroy!(GpuMesh);

/// The size of a buffer for `bytes` with room to grow: an eighth more.
fn room_for(bytes: usize) -> u64 {
    (bytes + bytes / 8) as u64
}
