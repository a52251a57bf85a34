//! The hatching raster pass.

use ash::vk;

use super::ShadingPath;
use crate::error::{Error, Result};
use crate::gpu::barrier::{Access, ResourceAccess};
use crate::gpu::pipeline::{self, Binding, GraphicsDesc, GraphicsPipeline, Layout};
use crate::gpu::Context;
use crate::layout;
use crate::mesh::Vertex;
use crate::shaders;

/// The coverage buffers the coverage variant reads.
#[derive(Clone, Copy, Debug)]
pub struct HatchCoverageIo {
    /// Per-layer `CoverageLayer`.
    pub layers: vk::Buffer,
    /// Bitmasks (read for overflowing texels).
    pub masks: vk::Buffer,
    /// ID lists.
    pub lists: vk::Buffer,
}

/// What [`HatchPass::record`] needs.
#[derive(Clone, Copy, Debug)]
pub struct HatchIo {
    /// One `HatchFrame`.
    pub frame: vk::Buffer,
    /// `HatchLayer` per layer.
    pub layers: vk::Buffer,
    /// The seed table ([`crate::seed_gpu::PackedSeeds::table`]).
    pub seed_table: vk::Buffer,
    /// `SeedStrings` per layer.
    pub seed_strings: vk::Buffer,
    /// Stroke texture array view, in `SHADER_READ_ONLY_OPTIMAL`.
    pub strokes: vk::ImageView,
    /// Its sampler.
    pub sampler: vk::Sampler,
    /// Coverage buffers: required by the coverage variant, ignored by brute force.
    pub coverage: Option<HatchCoverageIo>,
    /// Vertex buffer of [`Vertex`].
    pub vertices: vk::Buffer,
    /// u32 index buffer.
    pub indices: vk::Buffer,
    /// Indices to draw.
    pub index_count: u32,
}

/// One variant of the forward raster pass that draws the hatching.
pub struct HatchPass {
    /// Which variant this is.
    pub path: ShadingPath,
    pipeline: GraphicsPipeline,
}

impl HatchPass {
    /// What the pass reads (all in the vertex and fragment stages) and writes
    /// (the color and depth attachments of the caller's dynamic rendering).
    pub const ACCESSES: &'static [ResourceAccess] = &[
        ResourceAccess {
            resource: "frame",
            access: Access::FRAGMENT_READ,
            layout: None,
            writes: false,
        },
        ResourceAccess {
            resource: "layers",
            access: Access::FRAGMENT_READ,
            layout: None,
            writes: false,
        },
        ResourceAccess {
            resource: "seed_words",
            access: Access::FRAGMENT_READ,
            layout: None,
            writes: false,
        },
        ResourceAccess {
            resource: "seed_strings",
            access: Access::FRAGMENT_READ,
            layout: None,
            writes: false,
        },
        ResourceAccess {
            resource: "strokes",
            access: Access::FRAGMENT_SAMPLED,
            layout: Some(vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL),
            writes: false,
        },
        ResourceAccess {
            resource: "coverage",
            access: Access::FRAGMENT_READ,
            layout: None,
            writes: false,
        },
        ResourceAccess {
            resource: "color attachment",
            access: Access::COLOR_ATTACHMENT,
            layout: Some(vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL),
            writes: true,
        },
        ResourceAccess {
            resource: "depth attachment",
            access: Access::DEPTH_ATTACHMENT,
            layout: Some(vk::ImageLayout::DEPTH_ATTACHMENT_OPTIMAL),
            writes: true,
        },
    ];

    fn bindings(path: ShadingPath) -> Vec<Binding> {
        let fs = vk::ShaderStageFlags::FRAGMENT;
        let mut b = vec![
            Binding::storage(
                layout::HATCH_FRAME_BINDING,
                vk::ShaderStageFlags::VERTEX | fs,
            ),
            Binding::storage(layout::HATCH_LAYERS_BINDING, fs),
            Binding::storage(layout::SEED_TABLE_BINDING, fs),
            Binding::storage(layout::SEED_STRINGS_BINDING, fs),
            Binding::sampled(layout::HATCH_STROKES_BINDING, fs),
        ];
        if path == ShadingPath::Coverage {
            b.push(Binding::storage(layout::COVERAGE_LAYERS_BINDING, fs));
            b.push(Binding::storage(layout::COVERAGE_MASK_BINDING, fs));
            b.push(Binding::storage(layout::COVERAGE_LISTS_BINDING, fs));
        }
        b
    }

    /// Creates the pipeline of one variant for the given attachment formats.
    pub fn new(
        ctx: &Context,
        path: ShadingPath,
        color_format: vk::Format,
        depth_format: vk::Format,
    ) -> Result<Self> {
        let name = match path {
            ShadingPath::BruteForce => "hatch (brute force)",
            ShadingPath::Coverage => "hatch (coverage)",
        };
        let layout = Layout::new(
            ctx,
            &Self::bindings(path),
            0,
            vk::ShaderStageFlags::empty(),
            name,
        )?;
        let desc = GraphicsDesc {
            vertex: shaders::HATCH_VERT,
            fragment: match path {
                ShadingPath::BruteForce => shaders::HATCH_BRUTE_FRAG,
                ShadingPath::Coverage => shaders::HATCH_COVERAGE_FRAG,
            },
            vertex_layout: Vertex::layout(),
            color_format,
            depth_format,
            depth_test: true,
        };
        Ok(Self {
            path,
            pipeline: GraphicsPipeline::new(ctx, layout, &desc, name)?,
        })
    }

    /// Records the draw.
    ///
    /// # Safety
    /// `cmd` must be recording inside dynamic rendering with the formats given to
    /// [`HatchPass::new`], viewport and scissor set; every handle in `io` must be
    /// live, filled and visible to the accesses in [`Self::ACCESSES`].
    pub unsafe fn record(&self, ctx: &Context, cmd: vk::CommandBuffer, io: &HatchIo) -> Result<()> {
        let cov = match (self.path, io.coverage) {
            (ShadingPath::Coverage, None) => {
                return Err(Error::invalid(
                    "hatch io",
                    "the coverage variant needs the coverage buffers",
                ))
            }
            (_, c) => c,
        };
        let mut buffers = vec![io.frame, io.layers, io.seed_table, io.seed_strings];
        let mut binding_numbers = vec![
            layout::HATCH_FRAME_BINDING,
            layout::HATCH_LAYERS_BINDING,
            layout::SEED_TABLE_BINDING,
            layout::SEED_STRINGS_BINDING,
        ];
        if let (ShadingPath::Coverage, Some(c)) = (self.path, cov) {
            buffers.extend([c.layers, c.masks, c.lists]);
            binding_numbers.extend([
                layout::COVERAGE_LAYERS_BINDING,
                layout::COVERAGE_MASK_BINDING,
                layout::COVERAGE_LISTS_BINDING,
            ]);
        }
        let infos = pipeline::storage_infos(&buffers);
        let mut writes = pipeline::storage_writes(&binding_numbers, &infos);
        let image_info = [vk::DescriptorImageInfo {
            sampler: io.sampler,
            image_view: io.strokes,
            image_layout: vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL,
        }];
        writes.push(
            vk::WriteDescriptorSet::default()
                .dst_binding(layout::HATCH_STROKES_BINDING)
                .descriptor_type(vk::DescriptorType::COMBINED_IMAGE_SAMPLER)
                .image_info(&image_info),
        );
        let device = ctx.device();
        // SAFETY: guaranteed by the caller.
        unsafe {
            ctx.debug().begin_label(cmd, "hatch", [0.2, 0.2, 0.2, 1.0]);
            device.cmd_bind_pipeline(cmd, vk::PipelineBindPoint::GRAPHICS, self.pipeline.raw);
            ctx.push_descriptor().cmd_push_descriptor_set(
                cmd,
                vk::PipelineBindPoint::GRAPHICS,
                self.pipeline.layout.raw,
                0,
                &writes,
            );
            device.cmd_bind_vertex_buffers(cmd, 0, &[io.vertices], &[0]);
            device.cmd_bind_index_buffer(cmd, io.indices, 0, vk::IndexType::UINT32);
            device.cmd_draw_indexed(cmd, io.index_count, 1, 0, 0, 0);
            ctx.debug().end_label(cmd);
        }
        Ok(())
    }

    /// Destroys the pipeline and its layout.
    pub fn destroy(self, ctx: &Context) {
        self.pipeline.destroy(ctx);
    }
}

crate::gpu::scoped::impl_destroy!(HatchPass);
