//! Vertex formats: where a vertex buffer keeps what the raster passes read, so that
//! a host engine draws its own vertex buffers as they are.
//!
//! A [`VertexFormat`] says, for one interleaved vertex buffer, the stride and the
//! format and offset of each attribute: position, normal, UV, a tangent frame, and
//! optionally rptam's material inputs (vertex colour, base colour texture
//! coordinates, UV origin). rptam's own 100-byte [`Vertex`] is one such format
//! ([`VertexFormat::RPTAM`]); a glTF-style engine vertex of 48 bytes (position,
//! normal, UV, a `vec4` tangent with the bitangent's sign in `w`) is another.
//!
//! # How rptam reads a host's vertices
//!
//! The vertex buffer is read in place: each raster pipeline is built for one
//! vertex format (the hatcher keeps one per format it meets, keyed by the
//! description), and Vulkan's vertex fetch does the rest: it reads each attribute
//! at its offset and converts it to `float` (so a host may keep `R16G16_UNORM`
//! UVs or `R8G8B8A8_SNORM` normals, whatever the device's vertex fetch supports).
//! There is no copy, no conversion pass and no second buffer per mesh to keep in
//! step with the host's, which a compute step that rewrote vertices into rptam's
//! layout would need (and it would run again whenever the host's geometry
//! changes). Attributes the format does not have ([`VertexFormat::color`] and the
//! others that are `None`) are read from a second binding at instance rate from a
//! one-vertex buffer of defaults, the values [`Vertex::default`] has: white, no
//! texture, UV origin zero. The shaders are the same for every format but for the
//! tangent.
//!
//! # The tangent frame
//!
//! The analytic level of detail needs dP/du and dP/dv, with their lengths (world
//! units per UV unit). rptam's own vertex carries them ([`Tangent::Frame`]). A glTF
//! `TANGENT` ([`Tangent::Signed`]) carries only the directions: xyz is the unit
//! tangent along +u, and the bitangent is `w * cross(normal, tangent)`. For it the
//! vertex shader passes on those two directions, and the fragment shader scales
//! them by the lengths of the triangle's own frame, which it solves from the
//! screen derivatives of the world position and the UV: on a triangle P is affine
//! in uv, so `[dP/dx dP/dy] = [dP/du dP/dv] J` holds exactly for the quad's
//! differences, with J the UV Jacobian. On a flat, uniformly mapped surface this is
//! the frame rptam's model loader computes; on a curved one the lengths are the
//! triangle's rather than averaged per vertex. The derivative level of detail
//! (the default) reads no tangent, so there the two forms draw the same image.

use ash::vk;

use super::{MeshIo, Vertex};
use crate::gpu::layout::VertexLocation;
use crate::gpu::pipeline::VertexLayout;
use crate::gpu::{Buffer, Context};
use crate::util::error::{Error, Result};

/// Where one attribute sits in a vertex: its format and its byte offset from the
/// start of the vertex.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Attribute {
    /// A float, UNORM or SNORM format the device's vertex fetch supports, with
    /// enough components for the attribute (see [`VertexFormat::check`]).
    pub format: vk::Format,
    /// Byte offset from the start of the vertex.
    pub offset: u32,
}

impl Attribute {
    /// An attribute of `format` at `offset`.
    pub const fn new(format: vk::Format, offset: u32) -> Self {
        Self { format, offset }
    }
}

/// How a vertex format gives the tangent frame (dP/du, dP/dv) the analytic level
/// of detail needs (see the module documentation).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Tangent {
    /// rptam's frame: dP/du and dP/dv, unnormalized (three components each).
    Frame {
        /// dP/du in object space.
        u: Attribute,
        /// dP/dv in object space.
        v: Attribute,
    },
    /// A glTF `TANGENT` (four components): xyz the unit tangent along +u, w = +-1
    /// the bitangent's sign (bitangent = w * cross(normal, tangent)).
    Signed(Attribute),
}

/// Where the raster passes find each vertex attribute in one interleaved vertex
/// buffer (binding 0).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct VertexFormat {
    /// Bytes from one vertex to the next.
    pub stride: u32,
    /// Object-space position (three components).
    pub position: Attribute,
    /// Object-space normal, any length (three components).
    pub normal: Attribute,
    /// The stroke parameterization (u, v).
    pub uv: Attribute,
    /// The tangent frame.
    pub tangent: Tangent,
    /// Linear RGBA multiplied into the base colour; `None`: white.
    pub color: Option<Attribute>,
    /// Base colour texture coordinates and array layer (three components);
    /// `None`: no texture.
    pub material_uv: Option<Attribute>,
    /// The double-float origin `uv` is relative to (four components, see
    /// [`Vertex`]); `None`: zero (absolute UVs).
    pub uv_origin: Option<Attribute>,
}

const F2: vk::Format = vk::Format::R32G32_SFLOAT;
const F3: vk::Format = vk::Format::R32G32B32_SFLOAT;
const F4: vk::Format = vk::Format::R32G32B32A32_SFLOAT;

/// The attributes read from the defaults binding when a format lacks them, in the
/// layout of [`VertexDefaults`].
const DEFAULTS_BINDING: u32 = 1;

/// The one vertex of defaults the attributes a format lacks are read from: the
/// values of [`Vertex::default`].
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct VertexDefaults {
    color: [f32; 4],
    material_uv: [f32; 3],
    uv_origin: [f32; 4],
}

impl Default for VertexDefaults {
    fn default() -> Self {
        let v = Vertex::default();
        Self {
            color: v.color,
            material_uv: v.material_uv,
            uv_origin: v.uv_origin,
        }
    }
}

/// Components, bytes per component and total bytes of the formats a vertex
/// attribute may have (float, UNORM and SNORM; 8, 16 and 32 bits).
fn format_size(format: vk::Format) -> Option<(u32, u32)> {
    use vk::Format as F;
    Some(match format {
        F::R32_SFLOAT => (1, 4),
        F::R32G32_SFLOAT => (2, 4),
        F::R32G32B32_SFLOAT => (3, 4),
        F::R32G32B32A32_SFLOAT => (4, 4),
        F::R16G16_SFLOAT | F::R16G16_UNORM | F::R16G16_SNORM => (2, 2),
        F::R16G16B16A16_SFLOAT | F::R16G16B16A16_UNORM | F::R16G16B16A16_SNORM => (4, 2),
        F::R8G8_UNORM | F::R8G8_SNORM => (2, 1),
        F::R8G8B8A8_UNORM | F::R8G8B8A8_SNORM => (4, 1),
        _ => return None,
    })
}

impl VertexFormat {
    /// rptam's own [`Vertex`] (100 bytes, every attribute present).
    pub const RPTAM: VertexFormat = VertexFormat {
        stride: std::mem::size_of::<Vertex>() as u32,
        position: Attribute::new(F3, std::mem::offset_of!(Vertex, position) as u32),
        normal: Attribute::new(F3, std::mem::offset_of!(Vertex, normal) as u32),
        uv: Attribute::new(F2, std::mem::offset_of!(Vertex, uv) as u32),
        tangent: Tangent::Frame {
            u: Attribute::new(F3, std::mem::offset_of!(Vertex, tangent_u) as u32),
            v: Attribute::new(F3, std::mem::offset_of!(Vertex, tangent_v) as u32),
        },
        color: Some(Attribute::new(
            F4,
            std::mem::offset_of!(Vertex, color) as u32,
        )),
        material_uv: Some(Attribute::new(
            F3,
            std::mem::offset_of!(Vertex, material_uv) as u32,
        )),
        uv_origin: Some(Attribute::new(
            F4,
            std::mem::offset_of!(Vertex, uv_origin) as u32,
        )),
    };

    /// A vertex of `stride` bytes with 32-bit float position, normal, UV and glTF
    /// tangent at these offsets, and no material inputs (white, untextured,
    /// absolute UVs): the common engine vertex.
    pub const fn gltf(stride: u32, position: u32, normal: u32, uv: u32, tangent: u32) -> Self {
        Self {
            stride,
            position: Attribute::new(F3, position),
            normal: Attribute::new(F3, normal),
            uv: Attribute::new(F2, uv),
            tangent: Tangent::Signed(Attribute::new(F4, tangent)),
            color: None,
            material_uv: None,
            uv_origin: None,
        }
    }

    /// Whether the tangent is a glTF one (the shaders' signed-tangent variant).
    pub fn signed_tangent(&self) -> bool {
        matches!(self.tangent, Tangent::Signed(_))
    }

    /// Every attribute with its name, shader location, the components the shader
    /// needs from it and whether it is present.
    fn attributes(&self) -> [(&'static str, u32, u32, Option<Attribute>); 8] {
        let (tangent_u, tangent_v) = match self.tangent {
            Tangent::Frame { u, v } => (("tangent.u", 3, Some(u)), ("tangent.v", 3, Some(v))),
            Tangent::Signed(t) => (("tangent", 4, Some(t)), ("tangent.v", 3, None)),
        };
        [
            (
                "position",
                VertexLocation::Position.location(),
                3,
                Some(self.position),
            ),
            (
                "normal",
                VertexLocation::Normal.location(),
                3,
                Some(self.normal),
            ),
            ("uv", VertexLocation::Uv.location(), 2, Some(self.uv)),
            (
                tangent_u.0,
                VertexLocation::TangentU.location(),
                tangent_u.1,
                tangent_u.2,
            ),
            (
                tangent_v.0,
                VertexLocation::TangentV.location(),
                tangent_v.1,
                tangent_v.2,
            ),
            ("color", VertexLocation::Color.location(), 3, self.color),
            (
                "material_uv",
                VertexLocation::MaterialUv.location(),
                3,
                self.material_uv,
            ),
            (
                "uv_origin",
                VertexLocation::UvOrigin.location(),
                4,
                self.uv_origin,
            ),
        ]
    }

    /// Checks the description on its own: every attribute has a float, UNORM or
    /// SNORM format (8, 16 or 32 bits) with enough components, lies within the
    /// stride, and is aligned to its component size, as is the stride (Vulkan
    /// reads attributes at aligned addresses only).
    pub fn check(&self) -> Result<()> {
        let what = "vertex format";
        if self.stride == 0 || self.stride > 2048 {
            return Err(Error::invalid(
                what,
                format!("stride {} is outside 1..=2048 bytes", self.stride),
            ));
        }
        for (name, _, needs, attribute) in self.attributes() {
            let Some(a) = attribute else { continue };
            let Some((components, bytes)) = format_size(a.format) else {
                return Err(Error::invalid(
                    format!("{what}: {name}"),
                    format!(
                        "format {:?} is not a float, UNORM or SNORM format of 8, 16 or 32 bits",
                        a.format
                    ),
                ));
            };
            if components < needs {
                return Err(Error::invalid(
                    format!("{what}: {name}"),
                    format!(
                        "format {:?} has {components} components, {needs} expected",
                        a.format
                    ),
                ));
            }
            let size = components * bytes;
            if u64::from(a.offset) + u64::from(size) > u64::from(self.stride) {
                return Err(Error::invalid(
                    format!("{what}: {name}"),
                    format!(
                        "offset {} plus its {size} bytes ({:?}) is past the stride {}",
                        a.offset, a.format, self.stride
                    ),
                ));
            }
            if a.offset % bytes != 0 || !self.stride.is_multiple_of(bytes) {
                return Err(Error::invalid(
                    format!("{what}: {name}"),
                    format!(
                        "offset {} and stride {} must be multiples of its component size, {bytes} bytes ({:?})",
                        a.offset, self.stride, a.format
                    ),
                ));
            }
        }
        Ok(())
    }

    /// Checks that the device's vertex fetch reads every attribute's format.
    pub(crate) fn check_device(&self, ctx: &crate::gpu::Context) -> Result<()> {
        self.check()?;
        for (name, _, _, attribute) in self.attributes() {
            let Some(a) = attribute else { continue };
            // SAFETY: the physical device belongs to the live instance.
            let props = unsafe {
                ctx.instance()
                    .get_physical_device_format_properties(ctx.physical_device(), a.format)
            };
            if !props
                .buffer_features
                .contains(vk::FormatFeatureFlags::VERTEX_BUFFER)
            {
                return Err(Error::invalid(
                    format!("vertex format: {name}"),
                    format!(
                        "the device cannot read {:?} as a vertex attribute",
                        a.format
                    ),
                ));
            }
        }
        Ok(())
    }

    /// Whether some attribute is read from the defaults binding.
    pub(crate) fn needs_defaults(&self) -> bool {
        self.color.is_none() || self.material_uv.is_none() || self.uv_origin.is_none()
    }

    /// The pipeline's vertex input: the present attributes from binding 0, the
    /// absent material inputs from the defaults binding.
    pub(crate) fn layout(&self) -> VertexLayout {
        let mut attributes = Vec::new();
        let mut defaults = Vec::new();
        for (_, location, _, attribute) in self.attributes() {
            if let Some(a) = attribute {
                attributes.push((location, a.format, a.offset));
            }
        }
        let absent = [
            (
                self.color,
                VertexLocation::Color.location(),
                F4,
                std::mem::offset_of!(VertexDefaults, color),
            ),
            (
                self.material_uv,
                VertexLocation::MaterialUv.location(),
                F3,
                std::mem::offset_of!(VertexDefaults, material_uv),
            ),
            (
                self.uv_origin,
                VertexLocation::UvOrigin.location(),
                F4,
                std::mem::offset_of!(VertexDefaults, uv_origin),
            ),
        ];
        for (attribute, location, format, offset) in absent {
            if attribute.is_none() {
                defaults.push((location, format, offset as u32));
            }
        }
        VertexLayout {
            stride: self.stride,
            attributes,
            defaults_binding: (!defaults.is_empty()).then_some((
                DEFAULTS_BINDING,
                std::mem::size_of::<VertexDefaults>() as u32,
                defaults,
            )),
        }
    }
}

impl Default for VertexFormat {
    /// [`VertexFormat::RPTAM`].
    fn default() -> Self {
        Self::RPTAM
    }
}

/// A raster pipeline's vertex input for one [`VertexFormat`]: the format and,
/// where it lacks attributes, the one-vertex buffer of defaults they are read from.
pub struct VertexInput {
    /// The format the pipeline reads.
    pub format: VertexFormat,
    defaults: Option<Buffer>,
}

impl VertexInput {
    /// Checks `format` against the device and uploads its defaults if it needs them.
    pub fn new(ctx: &Context, format: &VertexFormat, name: &str) -> Result<Self> {
        format.check_device(ctx)?;
        let defaults = if format.needs_defaults() {
            Some(Buffer::with_data(
                ctx,
                &[VertexDefaults::default()],
                vk::BufferUsageFlags::VERTEX_BUFFER,
                &format!("{name} vertex defaults"),
            )?)
        } else {
            None
        };
        Ok(Self {
            format: *format,
            defaults,
        })
    }

    /// The pipeline's vertex input state.
    pub fn layout(&self) -> VertexLayout {
        self.format.layout()
    }

    /// Binds `mesh`'s buffers (and the defaults) and records its indexed draw;
    /// refuses a mesh of another vertex format.
    ///
    /// # Safety
    /// `cmd` must be recording inside rendering with a graphics pipeline bound whose
    /// vertex input is [`Self::layout`]; the buffers must be live and hold
    /// `index_count` indices of in-range vertices.
    pub unsafe fn record_draw(
        &self,
        device: &ash::Device,
        cmd: vk::CommandBuffer,
        mesh: &MeshIo,
    ) -> Result<()> {
        // SAFETY: guaranteed by the caller.
        unsafe {
            self.bind(device, cmd, mesh)?;
            device.cmd_draw_indexed(cmd, mesh.index_count, 1, 0, 0, 0);
        }
        Ok(())
    }

    /// Binds `mesh`'s buffers (and the defaults) for indexed draws of ranges of
    /// its indices; refuses a mesh of another vertex format.
    ///
    /// # Safety
    /// As [`Self::record_draw`].
    pub unsafe fn bind(
        &self,
        device: &ash::Device,
        cmd: vk::CommandBuffer,
        mesh: &MeshIo,
    ) -> Result<()> {
        if mesh.format != self.format {
            return Err(Error::invalid(
                "draw",
                format!(
                    "its vertex format {:?} is not the format {:?} the pipeline was made for",
                    mesh.format, self.format
                ),
            ));
        }
        // SAFETY: guaranteed by the caller; the defaults buffer is live while `self` is.
        unsafe {
            device.cmd_bind_vertex_buffers(cmd, 0, &[mesh.vertices], &[mesh.vertex_offset]);
            if let Some(defaults) = &self.defaults {
                device.cmd_bind_vertex_buffers(cmd, DEFAULTS_BINDING, &[defaults.raw], &[0]);
            }
            device.cmd_bind_index_buffer(cmd, mesh.indices, mesh.index_offset, mesh.index_type);
        }
        Ok(())
    }

    /// Destroys the defaults buffer.
    ///
    /// # Safety
    /// No pending GPU work may use it.
    pub unsafe fn destroy(self, ctx: &Context) {
        if let Some(defaults) = self.defaults {
            // SAFETY: guaranteed by the caller.
            unsafe { defaults.destroy(ctx) };
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rptam_vertex_is_a_valid_format_with_no_defaults() {
        VertexFormat::RPTAM.check().unwrap();
        assert!(!VertexFormat::RPTAM.needs_defaults());
        let layout = VertexFormat::RPTAM.layout();
        assert_eq!(layout.stride, 100);
        assert_eq!(layout.attributes.len(), 8);
        assert!(layout.defaults_binding.is_none());
        // Every declared input, at its location in declaration order.
        let locations: Vec<u32> = layout.attributes.iter().map(|a| a.0).collect();
        assert_eq!(locations, (0..8).collect::<Vec<u32>>());
        assert_eq!(VertexLocation::Position.location(), 0);
        assert_eq!(VertexLocation::UvOrigin.location(), 7);
    }

    #[test]
    fn gltf_vertex_reads_material_inputs_from_defaults() {
        let f = VertexFormat::gltf(48, 0, 12, 24, 32);
        f.check().unwrap();
        let layout = f.layout();
        assert_eq!(layout.attributes.len(), 4);
        let (binding, stride, defaults) = layout.defaults_binding.unwrap();
        assert_eq!((binding, stride, defaults.len()), (1, 44, 3));
        // The glTF tangent sits at the frame's first location; the second is unread.
        let tangent = VertexLocation::TangentU.location();
        assert!(layout.attributes.contains(&(tangent, F4, 32)));
        let at = |l: VertexLocation| defaults.iter().filter(|d| d.0 == l.location()).count();
        assert_eq!(at(VertexLocation::Color), 1);
        assert_eq!(at(VertexLocation::TangentV), 0);
    }

    #[test]
    fn bad_descriptions_name_the_attribute() {
        let past = VertexFormat::gltf(48, 0, 40, 24, 32);
        let e = past.check().unwrap_err().to_string();
        assert!(
            e.contains("normal") && e.contains("past the stride 48"),
            "{e}"
        );
        let misaligned = VertexFormat::gltf(48, 2, 12, 24, 32);
        let e = misaligned.check().unwrap_err().to_string();
        assert!(e.contains("position") && e.contains("multiples"), "{e}");
        let mut short = VertexFormat::gltf(48, 0, 12, 24, 32);
        short.tangent = Tangent::Signed(Attribute::new(F3, 32));
        let e = short.check().unwrap_err().to_string();
        assert!(e.contains("tangent") && e.contains("4 expected"), "{e}");
        let mut int = VertexFormat::gltf(48, 0, 12, 24, 32);
        int.uv.format = vk::Format::R32G32_UINT;
        let e = int.check().unwrap_err().to_string();
        assert!(e.contains("uv") && e.contains("R32G32_UINT"), "{e}");
    }
}
