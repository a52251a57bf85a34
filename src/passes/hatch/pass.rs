//! The hatching raster pass.

use ash::vk;

use crate::gpu::interface::{Descriptor, PassInterface};
use crate::gpu::layout::passes;
use crate::gpu::pipeline::{Blend, GraphicsDesc, GraphicsPipeline};
use crate::gpu::shaders;
use crate::gpu::Context;
use crate::method::settings::ShadingPath;
use crate::scene::material::MaterialIo;
use crate::scene::mesh::{MeshIo, VertexFormat, VertexInput};
use crate::util::error::{Error, Result};

/// The coverage buffers the coverage variant reads.
#[derive(Clone, Copy, Debug)]
pub struct HatchCoverageIo {
    /// Per-layer `CoverageLayer` (`coverage_layers`).
    pub layers: vk::Buffer,
    /// The bitmasks' texel view (read for overflowing texels).
    pub masks: vk::BufferView,
    /// The ID lists' texel view.
    pub lists: vk::BufferView,
}

/// What [`HatchPass::record`] needs.
#[derive(Clone, Copy, Debug)]
pub struct HatchIo {
    /// One `HatchFrame`, in a buffer with `UNIFORM_BUFFER` usage.
    pub frame: vk::Buffer,
    /// `HatchLayer` per layer (`hatch_layers`, a uniform buffer of
    /// [`crate::gpu::layout::MAX_LAYERS`] entries).
    pub layers: vk::Buffer,
    /// The tone calibration table (`calibration`, [`crate::method::calibration::Calibration::table`]).
    pub calibration: vk::Buffer,
    /// The seed table's texel view ([`crate::method::seeds::PackedSeeds::table`]).
    pub seed_table: vk::BufferView,
    /// Stroke texture array view, in `SHADER_READ_ONLY_OPTIMAL`.
    pub strokes: vk::ImageView,
    /// Its sampler.
    pub sampler: vk::Sampler,
    /// Coverage buffers: required by the coverage variant, ignored by brute force.
    pub coverage: Option<HatchCoverageIo>,
    /// The draw: vertex and index buffers (`vertices`, `indices`).
    pub mesh: MeshIo,
    /// The draw's base colour texture (`base_color_texture`; a 1x1 white one when
    /// it has none).
    pub material: MaterialIo,
}

/// One variant of the forward raster pass that draws the hatching.
pub struct HatchPass {
    /// Which variant this is.
    pub path: ShadingPath,
    /// Whether it also writes the outline surface (a second color attachment).
    pub outlined: bool,
    input: VertexInput,
    pipeline: GraphicsPipeline,
}

impl HatchPass {
    /// The declaration of a variant: its bindings and every access it makes, in
    /// order (vertex and index reads, storage and sampled reads in the vertex and
    /// fragment stages, depth and color attachment writes of the caller's dynamic
    /// rendering; outlined, also the `surface` attachment's writes).
    /// [`PassInterface::accesses`] is what a host places barriers from.
    pub const fn interface(path: ShadingPath, outlined: bool) -> &'static PassInterface {
        match (path, outlined) {
            (ShadingPath::BruteForce, false) => &passes::HATCH_BRUTE,
            (ShadingPath::Coverage, false) => &passes::HATCH_COVERAGE,
            (ShadingPath::BruteForce, true) => &passes::HATCH_BRUTE_OUTLINED,
            (ShadingPath::Coverage, true) => &passes::HATCH_COVERAGE_OUTLINED,
        }
    }

    /// Creates the pipeline of one variant for the given attachment formats
    /// (`depth_format` `UNDEFINED`: no depth attachment, no depth test), drawing
    /// rptam's [`crate::scene::mesh::Vertex`]. The outlined variant renders to a
    /// second color attachment of [`crate::passes::outline::SURFACE_FORMAT`].
    pub fn new(
        ctx: &Context,
        path: ShadingPath,
        outlined: bool,
        color_format: vk::Format,
        depth_format: vk::Format,
    ) -> Result<Self> {
        Self::with_format(
            ctx,
            path,
            outlined,
            &VertexFormat::RPTAM,
            color_format,
            depth_format,
        )
    }

    /// As [`HatchPass::new`], drawing vertices in `format` (a host's own vertex
    /// buffers, see [`crate::scene::mesh::format`]).
    pub fn with_format(
        ctx: &Context,
        path: ShadingPath,
        outlined: bool,
        format: &VertexFormat,
        color_format: vk::Format,
        depth_format: vk::Format,
    ) -> Result<Self> {
        let input = VertexInput::new(ctx, format, "hatch")?;
        let signed = format.signed_tangent();
        let desc = GraphicsDesc {
            vertex: vertex_shader(format),
            fragment: match (path, outlined, signed) {
                (ShadingPath::BruteForce, false, false) => shaders::HATCH_BRUTE_FRAG,
                (ShadingPath::Coverage, false, false) => shaders::HATCH_COVERAGE_FRAG,
                (ShadingPath::BruteForce, true, false) => shaders::HATCH_BRUTE_OUTLINED_FRAG,
                (ShadingPath::Coverage, true, false) => shaders::HATCH_COVERAGE_OUTLINED_FRAG,
                (ShadingPath::BruteForce, false, true) => shaders::HATCH_BRUTE_SIGNED_FRAG,
                (ShadingPath::Coverage, false, true) => shaders::HATCH_COVERAGE_SIGNED_FRAG,
                (ShadingPath::BruteForce, true, true) => shaders::HATCH_BRUTE_OUTLINED_SIGNED_FRAG,
                (ShadingPath::Coverage, true, true) => shaders::HATCH_COVERAGE_OUTLINED_SIGNED_FRAG,
            },
            vertex_layout: input.layout(),
            color_format,
            depth_format,
            depth_test: depth_format != vk::Format::UNDEFINED,
            depth_bias: false,
            surface_format: if outlined {
                crate::passes::outline::SURFACE_FORMAT
            } else {
                vk::Format::UNDEFINED
            },
            blend: Blend::Replace,
        };
        let pipeline = match GraphicsPipeline::new(ctx, Self::interface(path, outlined), &desc) {
            Ok(p) => p,
            Err(e) => {
                // SAFETY: nothing used it.
                unsafe { input.destroy(ctx) };
                return Err(e);
            }
        };
        Ok(Self {
            path,
            outlined,
            input,
            pipeline,
        })
    }

    /// The vertex format it draws.
    pub fn format(&self) -> &VertexFormat {
        &self.input.format
    }

    /// Records the draw. Allocates nothing.
    ///
    /// # Safety
    /// `cmd` must be recording inside dynamic rendering with the formats given to
    /// [`HatchPass::new`] (outlined: with the surface as the second color
    /// attachment), viewport and scissor set; every handle in `io` must be
    /// live, filled and visible to the accesses of [`Self::interface`].
    pub unsafe fn record(&self, ctx: &Context, cmd: vk::CommandBuffer, io: &HatchIo) -> Result<()> {
        let base = [
            Descriptor::buffer("frame", io.frame),
            Descriptor::buffer("hatch_layers", io.layers),
            Descriptor::texel("seed_table", io.seed_table),
            Descriptor::sampled("strokes", io.strokes, io.sampler),
            Descriptor::sampled(
                "base_color_texture",
                io.material.base_color,
                io.material.sampler,
            ),
            Descriptor::buffer("calibration", io.calibration),
        ];
        let coverage;
        let descriptors: &[Descriptor] = match (self.path, io.coverage) {
            (ShadingPath::BruteForce, _) => &base,
            (ShadingPath::Coverage, Some(c)) => {
                coverage = [
                    base[0],
                    base[1],
                    base[2],
                    base[3],
                    base[4],
                    base[5],
                    Descriptor::buffer("coverage_layers", c.layers),
                    Descriptor::texel("masks", c.masks),
                    Descriptor::texel("lists", c.lists),
                ];
                &coverage
            }
            (ShadingPath::Coverage, None) => {
                return Err(Error::invalid(
                    "hatch io",
                    "the coverage variant needs the coverage buffers",
                ))
            }
        };
        // SAFETY: guaranteed by the caller.
        unsafe {
            ctx.debug().begin_label(cmd, "hatch", [0.2, 0.2, 0.2, 1.0]);
            let drawn = self
                .pipeline
                .bind(ctx, cmd, descriptors)
                .and_then(|()| self.input.record_draw(ctx.device(), cmd, &io.mesh));
            ctx.debug().end_label(cmd);
            drawn
        }
    }

    /// Destroys the pipeline, its layout and the vertex defaults.
    ///
    /// # Safety
    /// No pending GPU work may use it.
    pub unsafe fn destroy(self, ctx: &Context) {
        // SAFETY: guaranteed by the caller.
        unsafe { self.pipeline.destroy(ctx) };
        // SAFETY: guaranteed by the caller.
        unsafe { self.input.destroy(ctx) };
    }
}

/// The raster passes' vertex shader for `format`'s tangent.
pub(crate) fn vertex_shader(format: &VertexFormat) -> &'static [u32] {
    if format.signed_tangent() {
        shaders::HATCH_SIGNED_VERT
    } else {
        shaders::HATCH_VERT
    }
}

/// The hatching of a frame that no layer and no fill reaches
/// ([`crate::method::reach::Reach::is_paper`]): the same geometry, vertex shader, attachments and
/// depth test as [`HatchPass`], writing paper white, which is what the hatching
/// shader would write at every pixel.
pub struct PaperPass {
    input: VertexInput,
    pipeline: GraphicsPipeline,
}

impl PaperPass {
    /// Its declaration: the frame parameters, the mesh and the attachments.
    pub const INTERFACE: &'static PassInterface = &passes::HATCH_PAPER;

    /// Creates the pipeline for the given attachment formats (as [`HatchPass::new`]).
    pub fn new(ctx: &Context, color_format: vk::Format, depth_format: vk::Format) -> Result<Self> {
        Self::with_format(ctx, &VertexFormat::RPTAM, color_format, depth_format)
    }

    /// As [`PaperPass::new`], drawing vertices in `format`.
    pub fn with_format(
        ctx: &Context,
        format: &VertexFormat,
        color_format: vk::Format,
        depth_format: vk::Format,
    ) -> Result<Self> {
        let input = VertexInput::new(ctx, format, "paper")?;
        let desc = GraphicsDesc {
            vertex: vertex_shader(format),
            fragment: shaders::HATCH_PAPER_FRAG,
            vertex_layout: input.layout(),
            color_format,
            depth_format,
            depth_test: depth_format != vk::Format::UNDEFINED,
            depth_bias: true,
            surface_format: vk::Format::UNDEFINED,
            blend: Blend::Replace,
        };
        let pipeline = match GraphicsPipeline::new(ctx, Self::INTERFACE, &desc) {
            Ok(p) => p,
            Err(e) => {
                // SAFETY: nothing used it.
                unsafe { input.destroy(ctx) };
                return Err(e);
            }
        };
        Ok(Self { input, pipeline })
    }

    /// The vertex format it draws.
    pub fn format(&self) -> &VertexFormat {
        &self.input.format
    }

    /// Records the draw. Allocates nothing.
    ///
    /// # Safety
    /// As [`HatchPass::record`]: `frame` holds a `HatchFrame`, `mesh` is live.
    pub unsafe fn record(
        &self,
        ctx: &Context,
        cmd: vk::CommandBuffer,
        frame: vk::Buffer,
        mesh: MeshIo,
    ) -> Result<()> {
        // SAFETY: guaranteed by the caller.
        unsafe {
            ctx.debug()
                .begin_label(cmd, "hatch (paper white)", [0.9, 0.9, 0.9, 1.0]);
            let drawn = self
                .pipeline
                .bind(ctx, cmd, &[Descriptor::buffer("frame", frame)])
                .and_then(|()| self.input.record_draw(ctx.device(), cmd, &mesh));
            ctx.debug().end_label(cmd);
            drawn
        }
    }

    /// Destroys the pipeline, its layout and the vertex defaults.
    ///
    /// # Safety
    /// No pending GPU work may use it.
    pub unsafe fn destroy(self, ctx: &Context) {
        // SAFETY: guaranteed by the caller.
        unsafe { self.pipeline.destroy(ctx) };
        // SAFETY: guaranteed by the caller.
        unsafe { self.input.destroy(ctx) };
    }
}

crate::gpu::scoped::impl_destroy!(HatchPass, PaperPass);
