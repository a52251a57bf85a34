//! An owning headless renderer: target, passes, style resources and the coverage
//! texture, with the "skip what the scene does not need" rules.

use ash::vk;
use glam::DMat4;

use super::{
    layer_params, FrameBuffer, HatchCoverageIo, HatchIo, HatchPass, HatchSettings, ShadingPath,
};
use crate::camera::Camera;
use crate::coverage::{
    CoverageBuildPass, CoverageCompactPass, CoverageDesc, CoveragePlan, CoverageTexture,
};
use crate::error::{Error, Result};
use crate::gpu::{barrier, target, target::Headless, Access, Buffer, Context, GpuTimer};
use crate::layout::HatchLayer;
use crate::mesh::GpuMesh;
use crate::seed_gpu::{PackedSeeds, SeedBuffers};
use crate::stroke::{StrokeArray, StrokeTexture};
use crate::style::Style;

/// GPU times of one frame, from timestamps (milliseconds).
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct FrameTimings {
    /// Coverage build pass, if it ran this frame.
    pub coverage_build_ms: Option<f64>,
    /// Coverage compaction pass, if it ran this frame.
    pub coverage_compact_ms: Option<f64>,
    /// The hatching pass (clear and draw).
    pub hatch_ms: f64,
}

/// One rendered frame.
pub struct Frame {
    /// The image (RGBA8, linear).
    pub image: image::RgbaImage,
    /// GPU times.
    pub timings: FrameTimings,
    /// True if the coverage passes were recorded for this frame.
    pub coverage_rebuilt: bool,
}

/// A mesh placed in the world.
#[derive(Clone, Copy)]
pub struct Draw<'a> {
    /// The mesh.
    pub mesh: &'a GpuMesh,
    /// Object to world.
    pub model: DMat4,
    /// Added to the mesh's UVs in seed space (zero for absolute UVs; see
    /// [`crate::plane`] for camera-relative UVs).
    pub uv_origin: [f64; 2],
}

/// Resources derived from a style: rebuilt only when the style changes.
struct StyleResources {
    style: Style,
    seeds: SeedBuffers,
    strokes: StrokeArray,
    layers: Buffer,
}

/// Everything needed to hatch meshes, for any target: style resources, the
/// coverage texture and the pipelines, with the "skip what the scene does not need"
/// rules. It records into the caller's command buffer; [`Renderer`] wraps it with a
/// headless target, and the viewer with a swapchain.
pub struct Hatcher {
    frame: FrameBuffer,
    passes: Vec<(vk::Format, HatchPass)>,
    coverage_passes: Option<(CoverageBuildPass, CoverageCompactPass)>,
    style: Option<StyleResources>,
    coverage: Option<(CoverageDesc, CoverageTexture)>,
    coverage_builds: std::cell::Cell<u64>,
    stroke_textures: Vec<StrokeTexture>,
}

/// What [`Hatcher::prepare`] decided for one frame.
#[derive(Clone, Copy, Debug)]
pub struct Prepared {
    /// The coverage passes must be recorded this frame.
    pub rebuild_coverage: bool,
    path: ShadingPath,
    pass: usize,
}

impl Hatcher {
    /// Creates the per-frame parameter buffer; everything else is made on demand.
    pub fn new(ctx: &Context) -> Result<Self> {
        let frame = FrameBuffer::new(ctx, "hatch frame")?;
        Ok(Self {
            frame,
            passes: Vec::new(),
            coverage_passes: None,
            style: None,
            coverage: None,
            coverage_builds: std::cell::Cell::new(0),
            stroke_textures: Vec::new(),
        })
    }

    /// How many times the coverage passes have been recorded.
    pub fn coverage_builds(&self) -> u64 {
        self.coverage_builds.get()
    }

    /// The stroke textures of the current style (what the GPU samples).
    pub fn stroke_textures(&self) -> &[StrokeTexture] {
        &self.stroke_textures
    }

    fn prepare_style(&mut self, ctx: &Context, style: &Style) -> Result<()> {
        if self.style.as_ref().is_some_and(|s| s.style == *style) {
            return Ok(());
        }
        style.validate()?;
        let textures = style
            .layers
            .iter()
            .map(|l| StrokeTexture::load(&l.stroke))
            .collect::<Result<Vec<_>>>()?;
        let sets: Vec<_> = style.layers.iter().map(|l| l.seeds.clone()).collect();
        let seeds = ctx.scoped(SeedBuffers::new(ctx, &PackedSeeds::new(&sets))?);
        let strokes = ctx.scoped(StrokeArray::new(ctx, &textures)?);
        let layers: Vec<HatchLayer> = layer_params(style);
        let layers = Buffer::with_data(
            ctx,
            &layers,
            vk::BufferUsageFlags::STORAGE_BUFFER,
            "hatch layers",
        )?;
        if let Some(old) = self.style.take() {
            old.seeds.destroy(ctx);
            old.strokes.destroy(ctx);
            old.layers.destroy(ctx);
        }
        // A new style invalidates the coverage texture.
        if let Some((_, tex)) = self.coverage.take() {
            tex.destroy(ctx);
        }
        self.style = Some(StyleResources {
            style: style.clone(),
            seeds: crate::gpu::Scoped::into_inner(seeds),
            strokes: crate::gpu::Scoped::into_inner(strokes),
            layers,
        });
        self.stroke_textures = textures;
        Ok(())
    }

    /// Returns true if the coverage texture must be (re)built this frame.
    fn prepare_coverage(
        &mut self,
        ctx: &Context,
        style: &Style,
        desc: &CoverageDesc,
    ) -> Result<bool> {
        if self.coverage_passes.is_none() {
            let build = ctx.scoped(CoverageBuildPass::new(ctx)?);
            let compact = CoverageCompactPass::new(ctx)?;
            self.coverage_passes = Some((crate::gpu::Scoped::into_inner(build), compact));
        }
        if self.coverage.as_ref().is_some_and(|(d, _)| d == desc) {
            return Ok(false);
        }
        let plan = CoveragePlan::new(style, desc)?;
        let texture = CoverageTexture::new(ctx, plan)?;
        if let Some((_, old)) = self.coverage.replace((*desc, texture)) {
            old.destroy(ctx);
        }
        Ok(true)
    }

    /// Gets ready to record a frame: (re)builds the style resources if the style
    /// changed, plans a coverage rebuild if the style or its parameters changed (never
    /// on the brute-force path), makes the pipeline for `color_format`, and writes
    /// the frame parameters. The GPU must be done with the previous frame.
    pub fn prepare(
        &mut self,
        ctx: &Context,
        draw: &Draw<'_>,
        style: &Style,
        camera: &Camera,
        settings: &HatchSettings,
        color_format: vk::Format,
    ) -> Result<Prepared> {
        self.prepare_style(ctx, style)?;
        let rebuild_coverage = match settings.path {
            ShadingPath::Coverage => self.prepare_coverage(ctx, style, &settings.coverage)?,
            ShadingPath::BruteForce => false,
        };
        let pass = match self
            .passes
            .iter()
            .position(|(f, p)| *f == color_format && p.path == settings.path)
        {
            Some(i) => i,
            None => {
                let pass = HatchPass::new(ctx, settings.path, color_format, target::DEPTH_FORMAT)?;
                self.passes.push((color_format, pass));
                self.passes.len() - 1
            }
        };
        self.frame.write(draw, style, camera, settings)?;
        Ok(Prepared {
            rebuild_coverage,
            path: settings.path,
            pass,
        })
    }

    /// Records the coverage passes if `prepared` asks for them (regions 0 and 1 of
    /// `timer`), with the barriers before and after.
    ///
    /// # Safety
    /// `cmd` must be recording outside a render pass; `prepared` must come from the
    /// last [`Hatcher::prepare`] on this hatcher.
    pub unsafe fn record_coverage(
        &self,
        ctx: &Context,
        cmd: vk::CommandBuffer,
        prepared: &Prepared,
        timer: Option<&GpuTimer>,
    ) {
        let (Some(res), Some((_, tex)), Some((build, compact))) =
            (&self.style, &self.coverage, &self.coverage_passes)
        else {
            return;
        };
        if !prepared.rebuild_coverage {
            return;
        }
        let device = ctx.device();
        // SAFETY: guaranteed by the caller; earlier frames' fragment reads of the
        // coverage finish before the build overwrites it.
        unsafe {
            barrier::memory_barrier(
                device,
                cmd,
                Access::FRAGMENT_READ,
                Access {
                    stage: vk::PipelineStageFlags2::ALL_TRANSFER,
                    access: vk::AccessFlags2::NONE,
                },
            );
            tex.record(ctx, cmd, &res.seeds, build, compact, timer);
        }
        self.coverage_builds.set(self.coverage_builds.get() + 1);
    }

    /// Records the hatching draw.
    ///
    /// # Safety
    /// `cmd` must be recording inside dynamic rendering to a color attachment of
    /// the format given to [`Hatcher::prepare`] and a `DEPTH_FORMAT` depth
    /// attachment, viewport and scissor set; `draw.mesh` must be live.
    pub unsafe fn record_draw(
        &self,
        ctx: &Context,
        cmd: vk::CommandBuffer,
        prepared: &Prepared,
        draw: &Draw<'_>,
    ) -> Result<()> {
        let res = self
            .style
            .as_ref()
            .ok_or_else(|| Error::invalid("hatcher", "prepare was not called"))?;
        let coverage = match prepared.path {
            ShadingPath::Coverage => self.coverage.as_ref().map(|(_, t)| t),
            ShadingPath::BruteForce => None,
        };
        let io = HatchIo {
            frame: self.frame.buffer.raw,
            layers: res.layers.raw,
            seed_table: res.seeds.table.raw,
            seed_strings: res.seeds.strings.raw,
            strokes: res.strokes.image.view,
            sampler: res.strokes.sampler,
            coverage: coverage.map(|t| HatchCoverageIo {
                layers: t.layers.raw,
                masks: t.masks.raw,
                lists: t.lists.raw,
            }),
            vertices: draw.mesh.vertices.raw,
            indices: draw.mesh.indices.raw,
            index_count: draw.mesh.index_count,
        };
        // SAFETY: guaranteed by the caller.
        unsafe { self.passes[prepared.pass].1.record(ctx, cmd, &io) }
    }

    /// Destroys everything.
    pub fn destroy(self, ctx: &Context) {
        for (_, p) in self.passes {
            p.destroy(ctx);
        }
        if let Some((b, c)) = self.coverage_passes {
            b.destroy(ctx);
            c.destroy(ctx);
        }
        if let Some((_, t)) = self.coverage {
            t.destroy(ctx);
        }
        if let Some(s) = self.style {
            s.seeds.destroy(ctx);
            s.strokes.destroy(ctx);
            s.layers.destroy(ctx);
        }
        self.frame.destroy(ctx);
    }
}

/// A headless [`Hatcher`]: renders into its own target and reads the image back.
pub struct Renderer {
    headless: Headless,
    hatcher: Hatcher,
}

const REGION_BUILD: u32 = 0;
const REGION_COMPACT: u32 = 1;
const REGION_HATCH: u32 = 2;

impl Renderer {
    /// A renderer for `width` x `height` images.
    pub fn new(ctx: &Context, width: u32, height: u32) -> Result<Self> {
        let headless = ctx.scoped(Headless::new(ctx, width, height, 3, "hatch target")?);
        let hatcher = Hatcher::new(ctx)?;
        Ok(Self {
            headless: crate::gpu::Scoped::into_inner(headless),
            hatcher,
        })
    }

    /// How many times the coverage passes have been recorded.
    pub fn coverage_builds(&self) -> u64 {
        self.hatcher.coverage_builds()
    }

    /// The stroke textures of the current style (what the GPU samples).
    pub fn stroke_textures(&self) -> &[StrokeTexture] {
        self.hatcher.stroke_textures()
    }

    /// Renders `draw` with `style` (see [`Hatcher::prepare`] for what is rebuilt
    /// when) and reads the image back.
    pub fn render(
        &mut self,
        ctx: &Context,
        draw: &Draw<'_>,
        style: &Style,
        camera: &Camera,
        settings: &HatchSettings,
    ) -> Result<Frame> {
        let extent = self.headless.target.extent();
        if (camera.width, camera.height) != (extent.width, extent.height) {
            return Err(Error::invalid(
                "camera viewport",
                format!(
                    "{}x{} differs from the target's {}x{}",
                    camera.width, camera.height, extent.width, extent.height
                ),
            ));
        }
        let prepared =
            self.hatcher
                .prepare(ctx, draw, style, camera, settings, target::COLOR_FORMAT)?;
        let (hatcher, timer) = (&self.hatcher, &self.headless.timer);
        let (image, hatch_ms) = self.headless.run(
            ctx,
            REGION_HATCH,
            // SAFETY (both closures): `cmd` is recording outside / inside the
            // headless target's rendering; the coverage passes end with a barrier to
            // fragment reads; every resource is live.
            |cmd| unsafe { hatcher.record_coverage(ctx, cmd, &prepared, Some(timer)) },
            |cmd| unsafe { hatcher.record_draw(ctx, cmd, &prepared, draw) },
        )?;
        let rebuild = prepared.rebuild_coverage;
        let coverage_ms = if rebuild {
            Some(self.headless.timer.read_ms(ctx, REGION_BUILD, 2)?)
        } else {
            None
        };
        Ok(Frame {
            image,
            timings: FrameTimings {
                coverage_build_ms: coverage_ms.as_ref().map(|t| t[REGION_BUILD as usize]),
                coverage_compact_ms: coverage_ms.as_ref().map(|t| t[REGION_COMPACT as usize]),
                hatch_ms,
            },
            coverage_rebuilt: rebuild,
        })
    }

    /// Destroys everything.
    pub fn destroy(self, ctx: &Context) {
        self.hatcher.destroy(ctx);
        self.headless.destroy(ctx);
    }
}

crate::gpu::scoped::impl_destroy!(Renderer, Hatcher);
