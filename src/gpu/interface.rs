//! Pass interfaces: the one declaration of what a pass binds and accesses.
//!
//! Every pass is declared once, in `src/gpu/layout/passes.rs`, as a [`PassInterface`].
//! From it come the descriptor set layout ([`PassInterface::set_layout_bindings`]),
//! the descriptor writes at record time ([`push_descriptors`]), the access list a
//! host engine places its barriers from ([`PassInterface::accesses`]), and, in
//! build.rs, the GLSL declarations the shaders include. Nothing about a binding is
//! written twice.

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

/// A resource handed to the descriptor of a pass that has its name.
#[derive(Clone, Copy, Debug)]
pub struct Descriptor {
    name: &'static str,
    handle: Handle,
}

#[derive(Clone, Copy, Debug)]
enum Handle {
    Buffer(vk::Buffer),
    Sampled(vk::ImageView, vk::Sampler),
    Texel(vk::BufferView),
}

impl Descriptor {
    /// A whole storage buffer for the resource `name`.
    pub const fn buffer(name: &'static str, buffer: vk::Buffer) -> Self {
        Self {
            name,
            handle: Handle::Buffer(buffer),
        }
    }

    /// A buffer's texel view ([`crate::gpu::Buffer::view`]) for the resource
    /// `name`.
    pub const fn texel(name: &'static str, view: vk::BufferView) -> Self {
        Self {
            name,
            handle: Handle::Texel(view),
        }
    }

    /// An image view with its sampler, in `SHADER_READ_ONLY_OPTIMAL`, for the
    /// resource `name`.
    pub const fn sampled(name: &'static str, view: vk::ImageView, sampler: vk::Sampler) -> Self {
        Self {
            name,
            handle: Handle::Sampled(view, sampler),
        }
    }
}

/// Pushes `descriptors` (one per descriptor of `interface`, in declaration order,
/// each naming its resource) as set 0 of `layout`. A name, kind or count that does
/// not match the declaration is an error. Nothing is allocated.
///
/// # Safety
/// `cmd` must be recording with a pipeline of `layout` bound at `bind_point`, and
/// every handle must be live.
pub unsafe fn push_descriptors(
    ctx: &Context,
    cmd: vk::CommandBuffer,
    bind_point: vk::PipelineBindPoint,
    layout: vk::PipelineLayout,
    interface: &PassInterface,
    descriptors: &[Descriptor],
) -> Result<()> {
    let mismatch = |what: String| Error::invalid(format!("{} descriptors", interface.name), what);
    let declared = interface.descriptors().count();
    if declared > MAX_DESCRIPTORS || descriptors.len() != declared {
        return Err(mismatch(format!(
            "{} given for {declared} declared (at most {MAX_DESCRIPTORS})",
            descriptors.len()
        )));
    }
    let mut buffers = [[vk::DescriptorBufferInfo::default()]; MAX_DESCRIPTORS];
    let mut images = [[vk::DescriptorImageInfo::default()]; MAX_DESCRIPTORS];
    let mut views = [[vk::BufferView::null()]; MAX_DESCRIPTORS];
    let mut count = 0;
    for ((r, _), d) in interface.descriptors().zip(descriptors) {
        if r.name != d.name {
            return Err(mismatch(format!(
                "descriptor {count} is `{}`, declared `{}`",
                d.name, r.name
            )));
        }
        match (r.kind, d.handle) {
            (ResourceKind::Storage(..) | ResourceKind::Uniform(_), Handle::Buffer(buffer)) => {
                buffers[count][0] = vk::DescriptorBufferInfo {
                    buffer,
                    offset: 0,
                    range: vk::WHOLE_SIZE,
                };
            }
            (ResourceKind::Texel(_), Handle::Texel(view)) => {
                views[count][0] = view;
            }
            (ResourceKind::Sampled(_), Handle::Sampled(view, sampler)) => {
                images[count][0] = vk::DescriptorImageInfo {
                    sampler,
                    image_view: view,
                    image_layout: vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL,
                };
            }
            (kind, given) => {
                return Err(mismatch(format!(
                    "`{}` is declared {kind:?} but was given {given:?}",
                    r.name
                )))
            }
        }
        count += 1;
    }
    let mut writes = [vk::WriteDescriptorSet::default(); MAX_DESCRIPTORS];
    for (i, (r, binding)) in interface.descriptors().enumerate() {
        let w = vk::WriteDescriptorSet::default().dst_binding(binding);
        writes[i] = match r.kind {
            ResourceKind::Sampled(_) => w
                .descriptor_type(vk::DescriptorType::COMBINED_IMAGE_SAMPLER)
                .image_info(&images[i]),
            ResourceKind::Uniform(_) => w
                .descriptor_type(vk::DescriptorType::UNIFORM_BUFFER)
                .buffer_info(&buffers[i]),
            ResourceKind::Texel(_) => w
                .descriptor_type(vk::DescriptorType::UNIFORM_TEXEL_BUFFER)
                .texel_buffer_view(&views[i]),
            _ => w
                .descriptor_type(vk::DescriptorType::STORAGE_BUFFER)
                .buffer_info(&buffers[i]),
        };
    }
    // SAFETY: guaranteed by the caller; the infos outlive the call.
    unsafe {
        ctx.push_descriptor()
            .cmd_push_descriptor_set(cmd, bind_point, layout, 0, &writes[..count]);
    }
    Ok(())
}
