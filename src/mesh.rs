//! Triangle meshes with the attributes the hatching needs: position, normal, UV and
//! the unnormalized tangent frame (dP/du, dP/dv) for the analytic level of detail.

use ash::vk;

use crate::error::Result;
use crate::gpu::pipeline::VertexLayout;
use crate::gpu::{Buffer, Context};
use crate::layout;

/// One vertex, as the vertex shader reads it.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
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
}

impl Vertex {
    /// The vertex input layout matching the `VERTEX_*_LOCATION` constants.
    pub fn layout() -> VertexLayout {
        let f3 = vk::Format::R32G32B32_SFLOAT;
        VertexLayout {
            stride: std::mem::size_of::<Vertex>() as u32,
            attributes: vec![
                (
                    layout::VERTEX_POSITION_LOCATION,
                    f3,
                    std::mem::offset_of!(Vertex, position) as u32,
                ),
                (
                    layout::VERTEX_NORMAL_LOCATION,
                    f3,
                    std::mem::offset_of!(Vertex, normal) as u32,
                ),
                (
                    layout::VERTEX_UV_LOCATION,
                    vk::Format::R32G32_SFLOAT,
                    std::mem::offset_of!(Vertex, uv) as u32,
                ),
                (
                    layout::VERTEX_TANGENT_U_LOCATION,
                    f3,
                    std::mem::offset_of!(Vertex, tangent_u) as u32,
                ),
                (
                    layout::VERTEX_TANGENT_V_LOCATION,
                    f3,
                    std::mem::offset_of!(Vertex, tangent_v) as u32,
                ),
            ],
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

/// A mesh uploaded to the GPU.
pub struct GpuMesh {
    /// Vertex buffer.
    pub vertices: Buffer,
    /// Index buffer (u32).
    pub indices: Buffer,
    /// Number of indices.
    pub index_count: u32,
}

impl GpuMesh {
    /// Uploads `mesh`.
    pub fn new(ctx: &Context, mesh: &Mesh, name: &str) -> Result<Self> {
        if mesh.indices.is_empty() || mesh.vertices.is_empty() {
            return Err(crate::Error::invalid(
                format!("mesh {name:?}"),
                "has no triangles",
            ));
        }
        let vertices = ctx.scoped(Buffer::with_data(
            ctx,
            &mesh.vertices,
            vk::BufferUsageFlags::VERTEX_BUFFER,
            &format!("{name} vertices"),
        )?);
        let indices = Buffer::with_data(
            ctx,
            &mesh.indices,
            vk::BufferUsageFlags::INDEX_BUFFER,
            &format!("{name} indices"),
        )?;
        Ok(Self {
            vertices: crate::gpu::Scoped::into_inner(vertices),
            indices,
            index_count: mesh.indices.len() as u32,
        })
    }

    /// Destroys both buffers.
    pub fn destroy(self, ctx: &Context) {
        self.vertices.destroy(ctx);
        self.indices.destroy(ctx);
    }
}

crate::gpu::scoped::impl_destroy!(GpuMesh);
