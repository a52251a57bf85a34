//! The hatching raster pass.

use ash::vk;

use crate::gpu::interface::{Descriptor, PassInterface};
use crate::gpu::layout::passes;
use crate::gpu::pipeline::{Blend, GraphicsDesc, GraphicsPipeline};
use crate::gpu::shaders;
use crate::gpu::Context;
use crate::method::settings::ShadingPath;
use crate::scene::material::MaterialIo;
use crate::scene::mesh::{MeshIo, Vertex};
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
    /// (`depth_format` `UNDEFINED`: no depth attachment, no depth test). The
    /// outlined variant renders to a second color attachment of
    /// [`crate::passes::outline::SURFACE_FORMAT`].
    pub fn new(
        ctx: &Context,
        path: ShadingPath,
        outlined: bool,
        color_format: vk::Format,
        depth_format: vk::Format,
    ) -> Result<Self> {
        let desc = GraphicsDesc {
            vertex: shaders::HATCH_VERT,
            fragment: match (path, outlined) {
                (ShadingPath::BruteForce, false) => shaders::HATCH_BRUTE_FRAG,
                (ShadingPath::Coverage, false) => shaders::HATCH_COVERAGE_FRAG,
                (ShadingPath::BruteForce, true) => shaders::HATCH_BRUTE_OUTLINED_FRAG,
                (ShadingPath::Coverage, true) => shaders::HATCH_COVERAGE_OUTLINED_FRAG,
            },
            vertex_layout: Vertex::layout(),
            color_format,
            depth_format,
            depth_test: depth_format != vk::Format::UNDEFINED,
            surface_format: if outlined {
                crate::passes::outline::SURFACE_FORMAT
            } else {
                vk::Format::UNDEFINED
            },
            blend: Blend::Replace,
        };
        Ok(Self {
            path,
            outlined,
            pipeline: GraphicsPipeline::new(ctx, Self::interface(path, outlined), &desc)?,
        })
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
            let bound = self.pipeline.bind(ctx, cmd, descriptors);
            if bound.is_ok() {
                io.mesh.record_draw(ctx.device(), cmd);
            }
            ctx.debug().end_label(cmd);
            bound
        }
    }

    /// Destroys the pipeline and its layout.
    ///
    /// # Safety
    /// No pending GPU work may use it.
    pub unsafe fn destroy(self, ctx: &Context) {
        // SAFETY: guaranteed by the caller.
        unsafe { self.pipeline.destroy(ctx) };
    }
}

/// The hatching of a frame that no layer and no fill reaches
/// ([`super::Reach::is_paper`]): the same geometry, vertex shader, attachments and
/// depth test as [`HatchPass`], writing paper white, which is what the hatching
/// shader would write at every pixel.
pub struct PaperPass {
    pipeline: GraphicsPipeline,
}

impl PaperPass {
    /// Its declaration: the frame parameters, the mesh and the attachments.
    pub const INTERFACE: &'static PassInterface = &passes::HATCH_PAPER;

    /// Creates the pipeline for the given attachment formats (as [`HatchPass::new`]).
    pub fn new(ctx: &Context, color_format: vk::Format, depth_format: vk::Format) -> Result<Self> {
        let desc = GraphicsDesc {
            vertex: shaders::HATCH_VERT,
            fragment: shaders::HATCH_PAPER_FRAG,
            vertex_layout: Vertex::layout(),
            color_format,
            depth_format,
            depth_test: depth_format != vk::Format::UNDEFINED,
            surface_format: vk::Format::UNDEFINED,
            blend: Blend::Replace,
        };
        Ok(Self {
            pipeline: GraphicsPipeline::new(ctx, Self::INTERFACE, &desc)?,
        })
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
            let bound = self
                .pipeline
                .bind(ctx, cmd, &[Descriptor::buffer("frame", frame)]);
            if bound.is_ok() {
                mesh.record_draw(ctx.device(), cmd);
            }
            ctx.debug().end_label(cmd);
            bound
        }
    }

    /// Destroys the pipeline and its layout.
    ///
    /// # Safety
    /// No pending GPU work may use it.
    pub unsafe fn destroy(self, ctx: &Context) {
        // SAFETY: guaranteed by the caller.
        unsafe { self.pipeline.destroy(ctx) };
    }
}

crate::gpu::scoped::impl_destroy!(HatchPass, PaperPass);
