//! Shader modules, push-descriptor set layouts and compute pipelines.
//!
//! Passes bind their resources with push descriptors (`VK_KHR_push_descriptor`), so
//! recording takes raw handles and never allocates descriptor sets. Layouts are
//! made from a pass's declaration ([`PassInterface`]), never from a hand-written
//! binding list, and a pipeline is typed by its pass ([`Pass`]): it binds only
//! that pass's descriptor struct and push constants, and is made only from shader
//! modules compiled against that pass.

use ash::vk;

use super::interface::{self, Bindings, Pass, PassInterface};
use super::layout::SpecConstant;
use super::shaders::{Compute, Fragment, Module, Vertex};
use super::Context;
use crate::util::error::{Error, Result, VkResultExt};

/// A pipeline layout with one push-descriptor set and a push-constant range.
pub struct Layout {
    /// The pipeline layout.
    pub raw: vk::PipelineLayout,
    /// Its one descriptor set layout (push descriptors).
    pub set_layout: vk::DescriptorSetLayout,
}

impl Layout {
    /// Creates the set layout and the pipeline layout of `pass`.
    pub fn new(ctx: &Context, pass: &PassInterface) -> Result<Self> {
        let device = ctx.device();
        let name = pass.name;
        let push_constant_bytes = pass.push_constant_bytes;
        let raw_bindings = pass.set_layout_bindings();
        let set_info = vk::DescriptorSetLayoutCreateInfo::default()
            .flags(vk::DescriptorSetLayoutCreateFlags::PUSH_DESCRIPTOR_KHR)
            .bindings(&raw_bindings);
        // SAFETY: valid create infos; both objects are destroyed in `destroy`.
        unsafe {
            let set_layout = device
                .create_descriptor_set_layout(&set_info, None)
                .vk("vkCreateDescriptorSetLayout")?;
            let ranges = [vk::PushConstantRange::default()
                .stage_flags(pass.push_stages())
                .offset(0)
                .size(push_constant_bytes)];
            let set_layouts = [set_layout];
            let mut info = vk::PipelineLayoutCreateInfo::default().set_layouts(&set_layouts);
            if push_constant_bytes > 0 {
                info = info.push_constant_ranges(&ranges);
            }
            let raw = match device.create_pipeline_layout(&info, None) {
                Ok(l) => l,
                Err(result) => {
                    device.destroy_descriptor_set_layout(set_layout, None);
                    return Err(Error::Vk {
                        call: "vkCreatePipelineLayout",
                        result,
                    });
                }
            };
            ctx.debug().name(set_layout, &format!("{name} set layout"));
            ctx.debug().name(raw, &format!("{name} layout"));
            Ok(Self { raw, set_layout })
        }
    }

    /// Destroys both layouts.
    ///
    /// # Safety
    /// No pending GPU work may use it.
    pub unsafe fn destroy(&self, ctx: &Context) {
        // SAFETY: no pipeline created from them is in use any more.
        unsafe {
            ctx.device().destroy_pipeline_layout(self.raw, None);
            ctx.device()
                .destroy_descriptor_set_layout(self.set_layout, None);
        }
    }
}

/// Creates a shader module from SPIR-V words.
pub fn shader_module(ctx: &Context, spirv: &[u32], name: &str) -> Result<vk::ShaderModule> {
    let info = vk::ShaderModuleCreateInfo::default().code(spirv);
    // SAFETY: `spirv` is a complete module produced by build.rs.
    let module =
        unsafe { ctx.device().create_shader_module(&info, None) }.vk("vkCreateShaderModule")?;
    ctx.debug().name(module, name);
    Ok(module)
}

/// A compute pipeline and its layout, for a pass with descriptors `B` and push
/// constants `P`.
pub struct ComputePipeline<B, P = ()> {
    /// The pipeline.
    pub raw: vk::Pipeline,
    /// Its layout.
    pub layout: Layout,
    /// The pass it was made for.
    pub pass: Pass<B, P>,
}

impl<B: Bindings, P: bytemuck::Pod> ComputePipeline<B, P> {
    /// Creates the compute pipeline of `pass` from `module` (entry point `main`),
    /// which must be one of the pass's modules.
    pub fn new(ctx: &Context, pass: Pass<B, P>, module: &Module<Compute>) -> Result<Self> {
        pass.check_module(module)?;
        let name = pass.interface.name;
        let layout = Layout::new(ctx, pass.interface)?;
        let module = match shader_module(ctx, module.spirv, name) {
            Ok(m) => m,
            Err(e) => {
                // SAFETY: no pending GPU work uses it (never submitted, or waited for).
                unsafe { layout.destroy(ctx) };
                return Err(e);
            }
        };
        let stage = vk::PipelineShaderStageCreateInfo::default()
            .stage(vk::ShaderStageFlags::COMPUTE)
            .module(module)
            .name(c"main");
        // DISPATCH_BASE: passes may dispatch a part of their grid (vkCmdDispatchBase).
        let info = [vk::ComputePipelineCreateInfo::default()
            .flags(vk::PipelineCreateFlags::DISPATCH_BASE)
            .stage(stage)
            .layout(layout.raw)];
        // SAFETY: the module and layout are live; the module may be destroyed right
        // after pipeline creation.
        let created = unsafe {
            let r = ctx
                .device()
                .create_compute_pipelines(vk::PipelineCache::null(), &info, None);
            ctx.device().destroy_shader_module(module, None);
            r
        };
        match created {
            Ok(p) => {
                ctx.debug().name(p[0], name);
                Ok(Self {
                    raw: p[0],
                    layout,
                    pass,
                })
            }
            Err((_, result)) => {
                // SAFETY: no pending GPU work uses it (never submitted, or waited for).
                unsafe { layout.destroy(ctx) };
                Err(Error::Vk {
                    call: "vkCreateComputePipelines",
                    result,
                })
            }
        }
    }

    /// Binds the pipeline, pushes `bindings` as its descriptors and `push` as its
    /// push constants.
    ///
    /// # Safety
    /// `cmd` must be recording outside a render pass; the bindings must name live
    /// resources.
    pub unsafe fn bind(&self, ctx: &Context, cmd: vk::CommandBuffer, bindings: &B, push: &P) {
        // SAFETY: guaranteed by the caller.
        unsafe {
            bind(
                ctx,
                cmd,
                vk::PipelineBindPoint::COMPUTE,
                self.raw,
                &self.layout,
                self.pass,
                bindings,
                push,
            )
        }
    }

    /// Destroys the pipeline and its layout.
    ///
    /// # Safety
    /// No pending GPU work may use it.
    pub unsafe fn destroy(&self, ctx: &Context) {
        // SAFETY: no submission using the pipeline is pending.
        unsafe { ctx.device().destroy_pipeline(self.raw, None) };
        // SAFETY: guaranteed by the caller.
        unsafe { self.layout.destroy(ctx) };
    }
}

/// Vertex input of a graphics pipeline: one interleaved binding (0), and
/// optionally a second one read at instance rate (one value for the whole draw).
#[derive(Clone, Debug, Default)]
pub struct VertexLayout {
    /// Bytes per vertex (0: no vertex buffer, positions come from `gl_VertexIndex`).
    pub stride: u32,
    /// `(location, format, offset)` of each attribute of binding 0.
    pub attributes: Vec<VertexAttribute>,
    /// `(binding, stride, attributes)` of a binding read at instance rate.
    pub defaults_binding: Option<(u32, u32, Vec<VertexAttribute>)>,
}

/// `(location, format, offset)` of one vertex attribute.
pub type VertexAttribute = (u32, vk::Format, u32);

/// Creation parameters of a graphics pipeline for dynamic rendering into a
/// headless or host target.
pub struct GraphicsDesc<'a> {
    /// The vertex shader (one of the pass's modules).
    pub vertex: &'a Module<Vertex>,
    /// The fragment shader (one of the pass's modules).
    pub fragment: &'a Module<Fragment>,
    /// Vertex input.
    pub vertex_layout: VertexLayout,
    /// Color attachment format.
    pub color_format: vk::Format,
    /// Depth attachment format (`UNDEFINED` for none).
    pub depth_format: vk::Format,
    /// Enable depth test and write (LESS: of fragments at equal depth the first
    /// drawn wins).
    pub depth_test: bool,
    /// A depth pre-pass: depth is written two resolvable steps behind the surface
    /// (a constant depth bias), so that in the next pass the first fragment at the
    /// surface's own depth passes LESS, writes that depth, and every later one at
    /// the same depth (coincident triangles) fails before it is shaded.
    pub depth_bias: bool,
    /// Format of a second color attachment (`UNDEFINED` for none), written as is.
    pub surface_format: vk::Format,
    /// How the fragment color meets the first color attachment.
    pub blend: Blend,
    /// The specialization constants both shaders are compiled with (each at most
    /// once); one not listed keeps its default ([`SpecConstant::default_value`]).
    pub specialization: &'a [(SpecConstant, bool)],
}

/// How a pipeline's output meets its (first) color attachment.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Blend {
    /// The output replaces the attachment.
    Replace,
    /// The output's color multiplies the attachment's; alpha is kept.
    Multiply,
}

/// A graphics pipeline and its layout (the raster twin of [`ComputePipeline`]).
pub struct GraphicsPipeline<B, P = ()> {
    /// The pipeline.
    pub raw: vk::Pipeline,
    /// Its layout.
    pub layout: Layout,
    /// The pass it was made for.
    pub pass: Pass<B, P>,
}

impl<B: Bindings, P: bytemuck::Pod> GraphicsPipeline<B, P> {
    /// Creates the pipeline of `pass`; `desc`'s shaders must be modules of it.
    pub fn new(ctx: &Context, pass: Pass<B, P>, desc: &GraphicsDesc<'_>) -> Result<Self> {
        pass.check_module(desc.vertex)?;
        pass.check_module(desc.fragment)?;
        let layout = Layout::new(ctx, pass.interface)?;
        match create_graphics(ctx, &layout, desc, pass.interface.name) {
            Ok(raw) => Ok(Self { raw, layout, pass }),
            Err(e) => {
                // SAFETY: no pending GPU work uses it (never submitted, or waited for).
                unsafe { layout.destroy(ctx) };
                Err(e)
            }
        }
    }

    /// Binds the pipeline, pushes `bindings` as its descriptors and `push` as its
    /// push constants.
    ///
    /// # Safety
    /// `cmd` must be recording inside dynamic rendering with the pipeline's
    /// formats; the bindings must name live resources.
    pub unsafe fn bind(&self, ctx: &Context, cmd: vk::CommandBuffer, bindings: &B, push: &P) {
        // SAFETY: guaranteed by the caller.
        unsafe {
            bind(
                ctx,
                cmd,
                vk::PipelineBindPoint::GRAPHICS,
                self.raw,
                &self.layout,
                self.pass,
                bindings,
                push,
            )
        }
    }

    /// Pushes `push` as its push constants for the draws that follow (between
    /// draws of one binding: each draw with its own values).
    ///
    /// # Safety
    /// `cmd` must be recording with this pipeline bound ([`Self::bind`]).
    pub unsafe fn push(&self, ctx: &Context, cmd: vk::CommandBuffer, push: &P) {
        let bytes = bytemuck::bytes_of(push);
        if !bytes.is_empty() {
            // SAFETY: guaranteed by the caller; the layout is the pass's.
            unsafe {
                ctx.device().cmd_push_constants(
                    cmd,
                    self.layout.raw,
                    self.pass.interface.push_stages(),
                    0,
                    bytes,
                )
            };
        }
    }

    /// Destroys the pipeline and its layout.
    ///
    /// # Safety
    /// No pending GPU work may use it.
    pub unsafe fn destroy(&self, ctx: &Context) {
        // SAFETY: no pending submission uses the pipeline.
        unsafe { ctx.device().destroy_pipeline(self.raw, None) };
        // SAFETY: guaranteed by the caller.
        unsafe { self.layout.destroy(ctx) };
    }
}

/// Binds `pipeline`, pushes `bindings` (when the pass has descriptors) and `push`
/// (when it has push constants).
///
/// # Safety
/// As the pipelines' `bind`.
#[allow(clippy::too_many_arguments)]
unsafe fn bind<B: Bindings, P: bytemuck::Pod>(
    ctx: &Context,
    cmd: vk::CommandBuffer,
    bind_point: vk::PipelineBindPoint,
    pipeline: vk::Pipeline,
    layout: &Layout,
    pass: Pass<B, P>,
    bindings: &B,
    push: &P,
) {
    // SAFETY: guaranteed by the caller; the layout is the pass's, the bindings its
    // generated struct's.
    unsafe {
        ctx.device().cmd_bind_pipeline(cmd, bind_point, pipeline);
        bindings.with_descriptors(|descriptors| {
            if !descriptors.is_empty() {
                interface::push_descriptors(ctx, cmd, bind_point, layout.raw, descriptors);
            }
        });
        let bytes = bytemuck::bytes_of(push);
        if !bytes.is_empty() {
            ctx.device().cmd_push_constants(
                cmd,
                layout.raw,
                pass.interface.push_stages(),
                0,
                bytes,
            );
        }
    }
}

/// Creates a graphics pipeline with dynamic viewport and scissor.
fn create_graphics(
    ctx: &Context,
    layout: &Layout,
    desc: &GraphicsDesc<'_>,
    name: &str,
) -> Result<vk::Pipeline> {
    let device = ctx.device();
    let vs = shader_module(ctx, desc.vertex.spirv, &format!("{name} vs"))?;
    let fs = match shader_module(ctx, desc.fragment.spirv, &format!("{name} fs")) {
        Ok(m) => m,
        Err(e) => {
            // SAFETY: unused module.
            unsafe { device.destroy_shader_module(vs, None) };
            return Err(e);
        }
    };
    // One VkBool32 per constant, in the order given.
    let spec_data: Vec<u32> = desc
        .specialization
        .iter()
        .map(|&(_, v)| vk::Bool32::from(v))
        .collect();
    let spec_entries: Vec<vk::SpecializationMapEntry> = desc
        .specialization
        .iter()
        .enumerate()
        .map(|(i, &(c, _))| vk::SpecializationMapEntry {
            constant_id: c.id(),
            offset: (i * std::mem::size_of::<vk::Bool32>()) as u32,
            size: std::mem::size_of::<vk::Bool32>(),
        })
        .collect();
    let spec = vk::SpecializationInfo::default()
        .map_entries(&spec_entries)
        .data(bytemuck::cast_slice(&spec_data));
    let stages = [
        vk::PipelineShaderStageCreateInfo::default()
            .stage(vk::ShaderStageFlags::VERTEX)
            .module(vs)
            .name(c"main")
            .specialization_info(&spec),
        vk::PipelineShaderStageCreateInfo::default()
            .stage(vk::ShaderStageFlags::FRAGMENT)
            .module(fs)
            .name(c"main")
            .specialization_info(&spec),
    ];
    let vl = &desc.vertex_layout;
    let mut bindings = vec![vk::VertexInputBindingDescription {
        binding: 0,
        stride: vl.stride,
        input_rate: vk::VertexInputRate::VERTEX,
    }];
    let attribute = |binding: u32| {
        move |&(location, format, offset): &(u32, vk::Format, u32)| {
            vk::VertexInputAttributeDescription {
                location,
                binding,
                format,
                offset,
            }
        }
    };
    let mut attributes: Vec<_> = vl.attributes.iter().map(attribute(0)).collect();
    if let Some((binding, stride, defaults)) = &vl.defaults_binding {
        bindings.push(vk::VertexInputBindingDescription {
            binding: *binding,
            stride: *stride,
            input_rate: vk::VertexInputRate::INSTANCE,
        });
        attributes.extend(defaults.iter().map(attribute(*binding)));
    }
    let mut vertex_input = vk::PipelineVertexInputStateCreateInfo::default();
    if vl.stride > 0 {
        vertex_input = vertex_input
            .vertex_binding_descriptions(&bindings)
            .vertex_attribute_descriptions(&attributes);
    }
    let assembly = vk::PipelineInputAssemblyStateCreateInfo::default()
        .topology(vk::PrimitiveTopology::TRIANGLE_LIST);
    let viewport = vk::PipelineViewportStateCreateInfo::default()
        .viewport_count(1)
        .scissor_count(1);
    let raster = vk::PipelineRasterizationStateCreateInfo::default()
        .polygon_mode(vk::PolygonMode::FILL)
        .cull_mode(vk::CullModeFlags::NONE)
        .front_face(vk::FrontFace::COUNTER_CLOCKWISE)
        .line_width(1.0)
        .depth_bias_enable(desc.depth_bias)
        .depth_bias_constant_factor(if desc.depth_bias { 2.0 } else { 0.0 });
    let multisample = vk::PipelineMultisampleStateCreateInfo::default()
        .rasterization_samples(vk::SampleCountFlags::TYPE_1);
    let depth = vk::PipelineDepthStencilStateCreateInfo::default()
        .depth_test_enable(desc.depth_test)
        .depth_write_enable(desc.depth_test)
        .depth_compare_op(vk::CompareOp::LESS);
    let replace = vk::PipelineColorBlendAttachmentState::default()
        .color_write_mask(vk::ColorComponentFlags::RGBA);
    let first = match desc.blend {
        Blend::Replace => replace,
        Blend::Multiply => replace
            .blend_enable(true)
            .src_color_blend_factor(vk::BlendFactor::DST_COLOR)
            .dst_color_blend_factor(vk::BlendFactor::ZERO)
            .color_blend_op(vk::BlendOp::ADD)
            .src_alpha_blend_factor(vk::BlendFactor::ZERO)
            .dst_alpha_blend_factor(vk::BlendFactor::ONE)
            .alpha_blend_op(vk::BlendOp::ADD),
    };
    let blend_attachments = [first, replace];
    let with_surface = desc.surface_format != vk::Format::UNDEFINED;
    let blend = vk::PipelineColorBlendStateCreateInfo::default()
        .attachments(&blend_attachments[..if with_surface { 2 } else { 1 }]);
    let dynamic_states = [vk::DynamicState::VIEWPORT, vk::DynamicState::SCISSOR];
    let dynamic = vk::PipelineDynamicStateCreateInfo::default().dynamic_states(&dynamic_states);
    let color_formats = [desc.color_format, desc.surface_format];
    let mut rendering = vk::PipelineRenderingCreateInfo::default()
        .color_attachment_formats(&color_formats[..if with_surface { 2 } else { 1 }])
        .depth_attachment_format(desc.depth_format);
    let info = [vk::GraphicsPipelineCreateInfo::default()
        .stages(&stages)
        .vertex_input_state(&vertex_input)
        .input_assembly_state(&assembly)
        .viewport_state(&viewport)
        .rasterization_state(&raster)
        .multisample_state(&multisample)
        .depth_stencil_state(&depth)
        .color_blend_state(&blend)
        .dynamic_state(&dynamic)
        .layout(layout.raw)
        .push_next(&mut rendering)];
    // SAFETY: every state struct lives for the call; modules are destroyed after.
    let created = unsafe {
        let r = device.create_graphics_pipelines(vk::PipelineCache::null(), &info, None);
        device.destroy_shader_module(vs, None);
        device.destroy_shader_module(fs, None);
        r
    };
    match created {
        Ok(p) => {
            ctx.debug().name(p[0], name);
            Ok(p[0])
        }
        Err((_, result)) => Err(Error::Vk {
            call: "vkCreateGraphicsPipelines",
            result,
        }),
    }
}
