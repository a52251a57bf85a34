//! Pass interfaces: the one declaration of what a pass binds and accesses.
//!
//! Every pass is declared once, in `src/gpu/layout/passes.rs`, as a [`PassInterface`].
//! From it come the descriptor set layout ([`PassInterface::set_layout_bindings`]),
//! the access list a host engine places its barriers from
//! ([`PassInterface::accesses`]), and, in build.rs, the GLSL declarations the
//! shaders include and the typed descriptor structs ([`Bindings`], in
//! [`crate::gpu::bindings`]) the passes fill at record time. Nothing about
//! a binding is written twice, and no binding is named by a string.

use ash::vk;

use super::barrier::{Access, ResourceAccess};
use super::Context;
use crate::util::error::{Error, Result};

/// Most descriptors one pass binds.
pub const MAX_DESCRIPTORS: usize = 12;

pub use super::layout::decl::{
    PassInterface, PassKind, PassResource, PushConstants, ResourceKind, Stages, Usage,
};
use super::layout::decl::{COMPUTE, FRAGMENT, VERTEX};

impl Stages {
    /// As Vulkan flags.
    pub const fn flags(self) -> vk::ShaderStageFlags {
        vk::ShaderStageFlags::from_raw(self.0)
    }
}

impl ResourceKind {
    /// The descriptor type, for descriptors.
    pub const fn descriptor_type(self) -> Option<vk::DescriptorType> {
        match self {
            Self::Storage(..) => Some(vk::DescriptorType::STORAGE_BUFFER),
            Self::Sampled(_) => Some(vk::DescriptorType::COMBINED_IMAGE_SAMPLER),
            Self::Uniform(_) => Some(vk::DescriptorType::UNIFORM_BUFFER),
            Self::Texel(_) => Some(vk::DescriptorType::UNIFORM_TEXEL_BUFFER),
            _ => None,
        }
    }

    /// The stages and memory accesses the pass makes.
    pub fn access(self) -> Access {
        use vk::AccessFlags2 as A;
        use vk::PipelineStageFlags2 as P;
        let shader_stages = |s: Stages| {
            let mut p = P::NONE;
            if s.contains(VERTEX) {
                p |= P::VERTEX_SHADER;
            }
            if s.contains(FRAGMENT) {
                p |= P::FRAGMENT_SHADER;
            }
            if s.contains(COMPUTE) {
                p |= P::COMPUTE_SHADER;
            }
            p
        };
        match self {
            Self::Storage(s, usage) => Access {
                stage: shader_stages(s),
                access: match usage {
                    Usage::Read => A::SHADER_STORAGE_READ,
                    Usage::Write => A::SHADER_STORAGE_WRITE,
                    Usage::ReadWrite => A::SHADER_STORAGE_READ | A::SHADER_STORAGE_WRITE,
                },
            },
            Self::Sampled(s) | Self::Texel(s) => Access {
                stage: shader_stages(s),
                access: A::SHADER_SAMPLED_READ,
            },
            Self::Uniform(s) => Access {
                stage: shader_stages(s),
                access: A::UNIFORM_READ,
            },
            Self::Fill => Access::TRANSFER_WRITE,
            Self::Vertex => Access {
                stage: P::VERTEX_ATTRIBUTE_INPUT,
                access: A::VERTEX_ATTRIBUTE_READ,
            },
            Self::Index => Access {
                stage: P::INDEX_INPUT,
                access: A::INDEX_READ,
            },
            Self::ColorAttachment => Access::COLOR_ATTACHMENT,
            Self::DepthAttachment => Access::DEPTH_ATTACHMENT,
        }
    }

    /// True if the pass writes the resource.
    pub const fn writes(self) -> bool {
        matches!(
            self,
            Self::Storage(_, Usage::Write | Usage::ReadWrite)
                | Self::Fill
                | Self::ColorAttachment
                | Self::DepthAttachment
        )
    }

    /// The layout an image must be in, for images.
    pub const fn image_layout(self) -> Option<vk::ImageLayout> {
        match self {
            Self::Sampled(_) => Some(vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL),
            Self::ColorAttachment => Some(vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL),
            Self::DepthAttachment => Some(vk::ImageLayout::DEPTH_ATTACHMENT_OPTIMAL),
            _ => None,
        }
    }
}

impl PassInterface {
    /// The resources bound through descriptors, in declaration order.
    pub fn descriptors(&self) -> impl Iterator<Item = (&'static PassResource, u32)> + '_ {
        self.resources
            .iter()
            .filter_map(|r| r.binding.map(|b| (r, b)))
    }

    /// The set layout bindings (one push-descriptor set).
    pub fn set_layout_bindings(&self) -> Vec<vk::DescriptorSetLayoutBinding<'static>> {
        self.descriptors()
            .filter_map(|(r, binding)| {
                let (ty, stages) = (r.kind.descriptor_type()?, r.kind.stages()?.flags());
                Some(
                    vk::DescriptorSetLayoutBinding::default()
                        .binding(binding)
                        .descriptor_type(ty)
                        .descriptor_count(1)
                        .stage_flags(stages),
                )
            })
            .collect()
    }

    /// Stages that see the push constants.
    pub fn push_stages(&self) -> vk::ShaderStageFlags {
        if let Some(stages) = self.push.and_then(|p| p.stages) {
            return stages.flags();
        }
        match self.kind {
            PassKind::Compute => vk::ShaderStageFlags::COMPUTE,
            PassKind::Raster => vk::ShaderStageFlags::VERTEX | vk::ShaderStageFlags::FRAGMENT,
        }
    }

    /// Every access the pass makes, in order, for a host's barriers: before the
    /// pass, order each resource's earlier accesses before its first access here;
    /// after it, its last access here is the one later work must wait for.
    pub fn accesses(&self) -> impl Iterator<Item = ResourceAccess> + '_ {
        self.resources.iter().map(|r| ResourceAccess {
            resource: r.name,
            access: r.kind.access(),
            layout: r.kind.image_layout(),
            writes: r.kind.writes(),
        })
    }
}

/// An image view with its sampler, bound to a combined image sampler descriptor;
/// the image is in `SHADER_READ_ONLY_OPTIMAL`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct SampledImage {
    /// The view.
    pub view: vk::ImageView,
    /// Its sampler.
    pub sampler: vk::Sampler,
}

impl SampledImage {
    /// `view` sampled with `sampler`.
    pub const fn new(view: vk::ImageView, sampler: vk::Sampler) -> Self {
        Self { view, sampler }
    }
}

/// One descriptor write: a binding number and what is bound there. Made only by
/// the generated [`Bindings`] structs ([`crate::gpu::bindings`]), so the
/// binding number and the descriptor type are the declaration's.
#[derive(Clone, Copy, Debug)]
pub struct Descriptor {
    binding: u32,
    handle: Handle,
}

#[derive(Clone, Copy, Debug)]
enum Handle {
    Storage(vk::Buffer),
    Uniform(vk::Buffer),
    Texel(vk::BufferView),
    Sampled(SampledImage),
}

impl Descriptor {
    /// A whole storage buffer at `binding`.
    pub(crate) const fn storage(binding: u32, buffer: vk::Buffer) -> Self {
        Self {
            binding,
            handle: Handle::Storage(buffer),
        }
    }

    /// A whole uniform buffer at `binding`.
    pub(crate) const fn uniform(binding: u32, buffer: vk::Buffer) -> Self {
        Self {
            binding,
            handle: Handle::Uniform(buffer),
        }
    }

    /// A buffer's texel view ([`crate::gpu::Buffer::view`]) at `binding`.
    pub(crate) const fn texel(binding: u32, view: vk::BufferView) -> Self {
        Self {
            binding,
            handle: Handle::Texel(view),
        }
    }

    /// A sampled image at `binding`.
    pub(crate) const fn sampled(binding: u32, image: SampledImage) -> Self {
        Self {
            binding,
            handle: Handle::Sampled(image),
        }
    }

    /// Its binding number and descriptor type.
    pub fn binding(&self) -> (u32, vk::DescriptorType) {
        let ty = match self.handle {
            Handle::Storage(_) => vk::DescriptorType::STORAGE_BUFFER,
            Handle::Uniform(_) => vk::DescriptorType::UNIFORM_BUFFER,
            Handle::Texel(_) => vk::DescriptorType::UNIFORM_TEXEL_BUFFER,
            Handle::Sampled(_) => vk::DescriptorType::COMBINED_IMAGE_SAMPLER,
        };
        (self.binding, ty)
    }
}

/// The descriptors of a pass as a struct, one field per descriptor of its
/// declaration, typed by its kind (`vk::Buffer` for storage and uniform buffers,
/// `vk::BufferView` for texel buffers, [`SampledImage`] for sampled images).
/// build.rs generates one per pass from `src/gpu/layout/passes.rs`
/// ([`crate::gpu::bindings`]), so a misspelt, missing or wrongly typed
/// binding does not compile.
pub trait Bindings: Copy {
    /// Calls `f` with the descriptor writes, in binding order (allocates nothing).
    fn with_descriptors<R>(&self, f: impl FnOnce(&[Descriptor]) -> R) -> R;
}

/// A pass's declaration with the types of its descriptors (`B`, a [`Bindings`]
/// struct) and of its push constants (`P`; `()` for none): what a pipeline is made
/// from, so that it binds only those. Generated per pass
/// ([`crate::gpu::bindings`]).
pub struct Pass<B, P = ()> {
    /// The declaration.
    pub interface: &'static PassInterface,
    /// The shader modules compiled against it.
    pub modules: &'static [crate::gpu::shaders::ModuleId],
    types: std::marker::PhantomData<fn(B, P)>,
}

impl<B, P> Clone for Pass<B, P> {
    fn clone(&self) -> Self {
        *self
    }
}
impl<B, P> Copy for Pass<B, P> {}

impl<B: Bindings, P: bytemuck::Pod> Pass<B, P> {
    /// The typed pass of `interface`, whose modules are `modules`.
    pub(crate) const fn new(
        interface: &'static PassInterface,
        modules: &'static [crate::gpu::shaders::ModuleId],
    ) -> Self {
        Self {
            interface,
            modules,
            types: std::marker::PhantomData,
        }
    }

    /// Refuses a shader module that was not compiled against this pass.
    pub(crate) fn check_module<S>(&self, module: &crate::gpu::shaders::Module<S>) -> Result<()> {
        if self.modules.contains(&module.id) {
            Ok(())
        } else {
            Err(Error::invalid(
                format!("pipeline of pass {}", self.interface.name),
                format!(
                    "shader module {:?} is not compiled against it (src/gpu/layout/passes.rs)",
                    module.id
                ),
            ))
        }
    }
}

/// Pushes `descriptors` as set 0 of `layout`. Nothing is allocated.
///
/// # Safety
/// `cmd` must be recording with a pipeline of `layout` bound at `bind_point`, the
/// descriptors must be those of the layout's pass (its [`Bindings`]), and every
/// handle must be live.
pub(crate) unsafe fn push_descriptors(
    ctx: &Context,
    cmd: vk::CommandBuffer,
    bind_point: vk::PipelineBindPoint,
    layout: vk::PipelineLayout,
    descriptors: &[Descriptor],
) {
    let mut buffers = [[vk::DescriptorBufferInfo::default()]; MAX_DESCRIPTORS];
    let mut images = [[vk::DescriptorImageInfo::default()]; MAX_DESCRIPTORS];
    let mut views = [[vk::BufferView::null()]; MAX_DESCRIPTORS];
    let count = descriptors.len();
    debug_assert!(
        count <= MAX_DESCRIPTORS,
        "at most {MAX_DESCRIPTORS} descriptors"
    );
    for (i, d) in descriptors.iter().enumerate() {
        match d.handle {
            Handle::Storage(buffer) | Handle::Uniform(buffer) => {
                buffers[i][0] = vk::DescriptorBufferInfo {
                    buffer,
                    offset: 0,
                    range: vk::WHOLE_SIZE,
                };
            }
            Handle::Texel(view) => views[i][0] = view,
            Handle::Sampled(image) => {
                images[i][0] = vk::DescriptorImageInfo {
                    sampler: image.sampler,
                    image_view: image.view,
                    image_layout: vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL,
                };
            }
        }
    }
    let mut writes = [vk::WriteDescriptorSet::default(); MAX_DESCRIPTORS];
    for (i, d) in descriptors.iter().enumerate() {
        let (binding, ty) = d.binding();
        let w = vk::WriteDescriptorSet::default()
            .dst_binding(binding)
            .descriptor_type(ty);
        writes[i] = match d.handle {
            Handle::Sampled(_) => w.image_info(&images[i]),
            Handle::Texel(_) => w.texel_buffer_view(&views[i]),
            Handle::Storage(_) | Handle::Uniform(_) => w.buffer_info(&buffers[i]),
        };
    }
    // SAFETY: guaranteed by the caller; the infos outlive the call.
    unsafe {
        ctx.push_descriptor()
            .cmd_push_descriptor_set(cmd, bind_point, layout, 0, &writes[..count]);
    }
}
