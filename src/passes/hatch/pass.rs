//! The hatching raster pass.

use ash::vk;

use crate::gpu::bindings::{self, HatchBrute, HatchCoverage, HatchPaper};
use crate::gpu::interface::{PassInterface, SampledImage};
use crate::gpu::layout::{HatchDraw, SpecConstant};
use crate::gpu::pipeline::{Blend, GraphicsDesc, GraphicsPipeline};
use crate::gpu::shaders::{self, Module, Vertex};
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

/// One draw of a range of a mesh's indices with a layer limit: its fragments shade
/// at most `layer_limit` entries of the frame's layer list (`HatchFrame::layer_list`,
/// in ascending order of where the layers' tone ranges start). Exact where no
/// pixel of the range has a tone that reaches the entry at `layer_limit`: the
/// shader's loop stops at the first entry a pixel does not reach.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
pub struct LayerDraw {
    /// The first index of the range.
    pub first_index: u32,
    /// Indices in the range (a multiple of 3).
    pub index_count: u32,
    /// The most layer-list entries its fragments shade (`u32::MAX`: all).
    pub layer_limit: u32,
}

impl LayerDraw {
    /// The whole of a mesh of `index_count` indices, every layer.
    pub fn whole(index_count: u32) -> Self {
        Self {
            first_index: 0,
            index_count,
            layer_limit: u32::MAX,
        }
    }
}

/// One variant of the forward raster pass that draws the hatching.
pub struct HatchPass {
    /// Which variant this is.
    pub path: ShadingPath,
    /// Whether it also writes the outline surface (a second color attachment).
    pub outlined: bool,
    /// Whether it samples the draws' base colour textures
    /// ([`SpecConstant::BaseColorTextures`]); without, every draw is shaded as
    /// if it had none (texel 1), at the cost of a draw without a texture.
    pub base_color_textures: bool,
    input: VertexInput,
    pipeline: HatchPipeline,
}

/// The pipeline of a variant: brute force and coverage bind different descriptors
/// (the outlined variants bind the same as the plain ones).
enum HatchPipeline {
    Brute(GraphicsPipeline<HatchBrute, HatchDraw>),
    Coverage(GraphicsPipeline<HatchCoverage, HatchDraw>),
}

impl HatchPipeline {
    /// # Safety
    /// No pending GPU work may use it.
    unsafe fn destroy(&self, ctx: &Context) {
        // SAFETY: guaranteed by the caller.
        unsafe {
            match self {
                Self::Brute(p) => p.destroy(ctx),
                Self::Coverage(p) => p.destroy(ctx),
            }
        }
    }
}

impl HatchPass {
    /// The declaration of a variant: its bindings and every access it makes, in
    /// order (vertex and index reads, storage and sampled reads in the vertex and
    /// fragment stages, depth and color attachment writes of the caller's dynamic
    /// rendering; outlined, also the `surface` attachment's writes).
    /// [`PassInterface::accesses`] is what a host places barriers from.
    pub const fn interface(path: ShadingPath, outlined: bool) -> &'static PassInterface {
        match (path, outlined) {
            (ShadingPath::BruteForce, false) => bindings::HATCH_BRUTE.interface,
            (ShadingPath::Coverage, false) => bindings::HATCH_COVERAGE.interface,
            (ShadingPath::BruteForce, true) => bindings::HATCH_BRUTE_OUTLINED.interface,
            (ShadingPath::Coverage, true) => bindings::HATCH_COVERAGE_OUTLINED.interface,
        }
    }

    /// Creates the pipeline of one variant for the given attachment formats
    /// (`depth_format` `UNDEFINED`: no depth attachment, no depth test), drawing
    /// rptam's [`crate::scene::mesh::Vertex`] with base colour textures (any
    /// draw). The outlined variant renders to a second color attachment of
    /// [`crate::passes::outline::SURFACE_FORMAT`].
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
            true,
            color_format,
            depth_format,
        )
    }

    /// As [`HatchPass::new`], drawing vertices in `format` (a host's own vertex
    /// buffers, see [`crate::scene::mesh::format`]), with the base colour texture
    /// path where `base_color_textures` (a scene whose draws have no base colour
    /// texture draws the same without it, and faster: see
    /// [`SpecConstant::BaseColorTextures`]).
    pub fn with_format(
        ctx: &Context,
        path: ShadingPath,
        outlined: bool,
        format: &VertexFormat,
        base_color_textures: bool,
        color_format: vk::Format,
        depth_format: vk::Format,
    ) -> Result<Self> {
        let input = VertexInput::new(ctx, format, "hatch")?;
        let signed = format.signed_tangent();
        let desc = GraphicsDesc {
            vertex: vertex_shader(format),
            fragment: match (path, outlined, signed) {
                (ShadingPath::BruteForce, false, false) => &shaders::HATCH_BRUTE_FRAG,
                (ShadingPath::Coverage, false, false) => &shaders::HATCH_COVERAGE_FRAG,
                (ShadingPath::BruteForce, true, false) => &shaders::HATCH_BRUTE_OUTLINED_FRAG,
                (ShadingPath::Coverage, true, false) => &shaders::HATCH_COVERAGE_OUTLINED_FRAG,
                (ShadingPath::BruteForce, false, true) => &shaders::HATCH_BRUTE_SIGNED_FRAG,
                (ShadingPath::Coverage, false, true) => &shaders::HATCH_COVERAGE_SIGNED_FRAG,
                (ShadingPath::BruteForce, true, true) => &shaders::HATCH_BRUTE_OUTLINED_SIGNED_FRAG,
                (ShadingPath::Coverage, true, true) => {
                    &shaders::HATCH_COVERAGE_OUTLINED_SIGNED_FRAG
                }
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
            specialization: &[(SpecConstant::BaseColorTextures, base_color_textures)],
        };
        let pipeline = match path {
            ShadingPath::BruteForce => GraphicsPipeline::new(
                ctx,
                if outlined {
                    bindings::HATCH_BRUTE_OUTLINED
                } else {
                    bindings::HATCH_BRUTE
                },
                &desc,
            )
            .map(HatchPipeline::Brute),
            ShadingPath::Coverage => GraphicsPipeline::new(
                ctx,
                if outlined {
                    bindings::HATCH_COVERAGE_OUTLINED
                } else {
                    bindings::HATCH_COVERAGE
                },
                &desc,
            )
            .map(HatchPipeline::Coverage),
        };
        let pipeline = match pipeline {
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
            base_color_textures,
            input,
            pipeline,
        })
    }

    /// The vertex format it draws.
    pub fn format(&self) -> &VertexFormat {
        &self.input.format
    }

    /// Records the draw of the whole mesh, every layer. Allocates nothing.
    ///
    /// # Safety
    /// `cmd` must be recording inside dynamic rendering with the formats given to
    /// [`HatchPass::new`] (outlined: with the surface as the second color
    /// attachment), viewport and scissor set; every handle in `io` must be
    /// live, filled and visible to the accesses of [`Self::interface`].
    pub unsafe fn record(&self, ctx: &Context, cmd: vk::CommandBuffer, io: &HatchIo) -> Result<()> {
        let whole = [LayerDraw::whole(io.mesh.index_count)];
        // SAFETY: guaranteed by the caller.
        unsafe { self.record_draws(ctx, cmd, io, &whole) }
    }

    /// Records one draw per entry of `draws` (ranges of `io.mesh`'s indices, in
    /// their order), each with its layer limit ([`LayerDraw`]). Allocates nothing.
    ///
    /// # Safety
    /// As [`Self::record`]; the ranges must lie within the mesh's indices.
    pub unsafe fn record_draws(
        &self,
        ctx: &Context,
        cmd: vk::CommandBuffer,
        io: &HatchIo,
        draws: &[LayerDraw],
    ) -> Result<()> {
        if let Some(d) = draws.iter().find(|d| {
            u64::from(d.first_index) + u64::from(d.index_count) > u64::from(io.mesh.index_count)
        }) {
            return Err(Error::invalid(
                "hatch draws",
                format!(
                    "indices {}..{} lie beyond the mesh's {}",
                    d.first_index,
                    u64::from(d.first_index) + u64::from(d.index_count),
                    io.mesh.index_count
                ),
            ));
        }
        let strokes = SampledImage::new(io.strokes, io.sampler);
        let base_color_texture = SampledImage::new(io.material.base_color, io.material.sampler);
        let device = ctx.device();
        // Records the label, the binding `bind` makes and the draws, with `push`
        // pushing each draw's limit.
        let record = |bind: &dyn Fn(), push: &dyn Fn(&HatchDraw)| {
            // SAFETY: guaranteed by the caller.
            unsafe {
                ctx.debug().begin_label(cmd, "hatch", [0.2, 0.2, 0.2, 1.0]);
                bind();
                let bound = self.input.bind(device, cmd, &io.mesh);
                if bound.is_ok() {
                    for d in draws {
                        push(&HatchDraw {
                            layer_limit: d.layer_limit,
                            ..HatchDraw::default()
                        });
                        device.cmd_draw_indexed(cmd, d.index_count, 1, d.first_index, 0, 0);
                    }
                }
                ctx.debug().end_label(cmd);
                bound
            }
        };
        match (&self.pipeline, io.coverage) {
            (HatchPipeline::Brute(p), _) => {
                let b = HatchBrute {
                    frame: io.frame,
                    hatch_layers: io.layers,
                    seed_table: io.seed_table,
                    strokes,
                    base_color_texture,
                    calibration: io.calibration,
                };
                // SAFETY (both): guaranteed by the caller; the pipeline is bound first.
                record(
                    &|| unsafe { p.bind(ctx, cmd, &b, &HatchDraw::default()) },
                    &|d| unsafe { p.push(ctx, cmd, d) },
                )
            }
            (HatchPipeline::Coverage(p), Some(c)) => {
                let b = HatchCoverage {
                    frame: io.frame,
                    hatch_layers: io.layers,
                    seed_table: io.seed_table,
                    strokes,
                    base_color_texture,
                    calibration: io.calibration,
                    coverage_layers: c.layers,
                    masks: c.masks,
                    lists: c.lists,
                };
                // SAFETY (both): guaranteed by the caller; the pipeline is bound first.
                record(
                    &|| unsafe { p.bind(ctx, cmd, &b, &HatchDraw::default()) },
                    &|d| unsafe { p.push(ctx, cmd, d) },
                )
            }
            (HatchPipeline::Coverage(_), None) => Err(Error::invalid(
                "hatch io",
                "the coverage variant needs the coverage buffers",
            )),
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
pub(crate) fn vertex_shader(format: &VertexFormat) -> &'static Module<Vertex> {
    if format.signed_tangent() {
        &shaders::HATCH_SIGNED_VERT
    } else {
        &shaders::HATCH_VERT
    }
}

/// The hatching of a frame that no layer and no fill reaches
/// ([`crate::method::reach::Reach::is_paper`]): the same geometry, vertex shader, attachments and
/// depth test as [`HatchPass`], writing paper white, which is what the hatching
/// shader would write at every pixel.
pub struct PaperPass {
    input: VertexInput,
    pipeline: GraphicsPipeline<HatchPaper>,
}

impl PaperPass {
    /// Its declaration: the frame parameters, the mesh and the attachments.
    pub const INTERFACE: &'static PassInterface = bindings::HATCH_PAPER.interface;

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
            fragment: &shaders::HATCH_PAPER_FRAG,
            vertex_layout: input.layout(),
            color_format,
            depth_format,
            depth_test: depth_format != vk::Format::UNDEFINED,
            depth_bias: true,
            surface_format: vk::Format::UNDEFINED,
            blend: Blend::Replace,
            specialization: &[],
        };
        let pipeline = match GraphicsPipeline::new(ctx, bindings::HATCH_PAPER, &desc) {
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
            self.pipeline.bind(ctx, cmd, &HatchPaper { frame }, &());
            let drawn = self.input.record_draw(ctx.device(), cmd, &mesh);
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
