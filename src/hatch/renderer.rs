//! An owning headless renderer: target, passes, style resources and the coverage
//! texture, with the "skip what the scene does not need" rules.

use ash::vk;
use glam::DMat4;

use super::{
    frame_params, layer_params, HatchCoverageIo, HatchIo, HatchPass, HatchSettings, ShadingPath,
};
use crate::camera::Camera;
use crate::coverage::{
    CoverageBuildPass, CoverageCompactPass, CoverageDesc, CoveragePlan, CoverageTexture,
};
use crate::error::{Error, Result};
use crate::gpu::{
    barrier, target, Access, Buffer, BufferDesc, Context, GpuTimer, RenderTarget, Submitter,
};
use crate::layout::{HatchFrame, HatchLayer};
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

/// Owns a headless target and everything needed to hatch a mesh into it.
pub struct Renderer {
    target: RenderTarget,
    submitter: Submitter,
    timer: GpuTimer,
    frame: Buffer,
    passes: Vec<HatchPass>,
    coverage_passes: Option<(CoverageBuildPass, CoverageCompactPass)>,
    style: Option<StyleResources>,
    coverage: Option<(CoverageDesc, CoverageTexture)>,
    coverage_builds: u64,
    stroke_textures: Vec<StrokeTexture>,
}

const REGION_BUILD: u32 = 0;
const REGION_COMPACT: u32 = 1;
const REGION_HATCH: u32 = 2;

impl Renderer {
    /// A renderer for `width` x `height` images.
    pub fn new(ctx: &Context, width: u32, height: u32) -> Result<Self> {
        let target = ctx.scoped(RenderTarget::new(ctx, width, height, "hatch target")?);
        let submitter = ctx.scoped(Submitter::new(ctx, "renderer")?);
        let timer = ctx.scoped(GpuTimer::new(ctx, 3, "renderer timer")?);
        let frame = Buffer::new(
            ctx,
            &BufferDesc::upload(
                std::mem::size_of::<HatchFrame>() as u64,
                vk::BufferUsageFlags::STORAGE_BUFFER,
            ),
            "hatch frame",
        )?;
        Ok(Self {
            target: crate::gpu::Scoped::into_inner(target),
            submitter: crate::gpu::Scoped::into_inner(submitter),
            timer: crate::gpu::Scoped::into_inner(timer),
            frame,
            passes: Vec::new(),
            coverage_passes: None,
            style: None,
            coverage: None,
            coverage_builds: 0,
            stroke_textures: Vec::new(),
        })
    }

    /// How many times the coverage passes have been recorded.
    pub fn coverage_builds(&self) -> u64 {
        self.coverage_builds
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

    fn pass(&mut self, ctx: &Context, path: ShadingPath) -> Result<usize> {
        if let Some(i) = self.passes.iter().position(|p| p.path == path) {
            return Ok(i);
        }
        self.passes.push(HatchPass::new(
            ctx,
            path,
            target::COLOR_FORMAT,
            target::DEPTH_FORMAT,
        )?);
        Ok(self.passes.len() - 1)
    }

    /// Renders `draw` with `style`. Style resources are rebuilt only when the style
    /// changed; the coverage texture only when the style or its parameters changed,
    /// and never on the brute-force path.
    pub fn render(
        &mut self,
        ctx: &Context,
        draw: &Draw<'_>,
        style: &Style,
        camera: &Camera,
        settings: &HatchSettings,
    ) -> Result<Frame> {
        let extent = self.target.extent();
        if (camera.width, camera.height) != (extent.width, extent.height) {
            return Err(Error::invalid(
                "camera viewport",
                format!(
                    "{}x{} differs from the target's {}x{}",
                    camera.width, camera.height, extent.width, extent.height
                ),
            ));
        }
        self.prepare_style(ctx, style)?;
        let rebuild = match settings.path {
            ShadingPath::Coverage => self.prepare_coverage(ctx, style, &settings.coverage)?,
            ShadingPath::BruteForce => false,
        };
        let pass_index = self.pass(ctx, settings.path)?;
        self.frame.write(
            0,
            bytemuck::bytes_of(&frame_params(
                camera,
                draw.model,
                draw.uv_origin,
                style,
                settings,
            )),
        )?;

        let res = self.style.as_ref().expect("prepared above");
        let coverage = match settings.path {
            ShadingPath::Coverage => self.coverage.as_ref().map(|(_, t)| t),
            ShadingPath::BruteForce => None,
        };
        let io = HatchIo {
            frame: self.frame.raw,
            layers: res.layers.raw,
            seed_words: res.seeds.words.raw,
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
        let pass = &self.passes[pass_index];
        let (timer, target) = (&self.timer, &self.target);
        let passes = self.coverage_passes.as_ref();
        self.submitter.run(ctx, |cmd| {
            let device = ctx.device();
            // SAFETY: `cmd` is recording; every resource is live and owned by this
            // renderer or the caller's mesh; the barriers order coverage writes
            // before the fragment reads and the attachments before the readback.
            unsafe {
                timer.reset(device, cmd);
                if let (true, Some(tex), Some((build, compact))) = (rebuild, coverage, passes) {
                    // Earlier frames' fragment reads of the coverage must finish
                    // before the build overwrites it.
                    barrier::memory_barrier(
                        device,
                        cmd,
                        Access::FRAGMENT_READ,
                        Access {
                            stage: vk::PipelineStageFlags2::ALL_TRANSFER,
                            access: vk::AccessFlags2::NONE,
                        },
                    );
                    tex.record(ctx, cmd, &res.seeds, build, compact, Some(timer));
                }
                timer.begin(device, cmd, REGION_HATCH);
                target.begin_rendering(ctx, cmd, [1.0; 4]);
                pass.record(ctx, cmd, &io)?;
                device.cmd_end_rendering(cmd);
                timer.end(device, cmd, REGION_HATCH);
                target.record_readback(ctx, cmd);
            }
            Ok(())
        })?;
        if rebuild {
            self.coverage_builds += 1;
        }
        let hatch_ms = self.timer.read_ms(ctx, REGION_HATCH, 1)?[0];
        let coverage_ms = if rebuild {
            Some(self.timer.read_ms(ctx, REGION_BUILD, 2)?)
        } else {
            None
        };
        Ok(Frame {
            image: self.target.read_image()?,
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
        for p in self.passes {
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
        self.timer.destroy(ctx);
        self.submitter.destroy(ctx);
        self.target.destroy(ctx);
    }
}

crate::gpu::scoped::impl_destroy!(Renderer);
