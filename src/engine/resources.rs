//! The GPU resources of one style, shared by every frame that draws it.

use ash::vk;

use std::sync::Arc;

use crate::gpu::layout::HatchLayer;
use crate::gpu::{Buffer, Context, GpuTimer, Scoped};
use crate::method::calibration::{Calibration, CalibrationSource};
use crate::method::coverage::{CoverageDesc, CoveragePlan};
use crate::method::seeds::PackedSeeds;
use crate::method::settings::{HatchSettings, ShadingPath};
use crate::method::stroke::{StrokeArray, StrokeTexture};
use crate::method::style::Style;
use crate::passes::coverage::{CoverageBuildPass, CoverageCompactPass, CoverageTexture};
use crate::passes::hatch::{layer_params, HatchCoverageIo, HatchIo};
use crate::passes::seed_gpu::SeedBuffers;
use crate::scene::material::MaterialIo;
use crate::scene::mesh::MeshIo;
use crate::util::error::Result;

/// What [`StyleResources::set_coverage`] did.
pub enum CoverageUpdate {
    /// The texture for these parameters already existed.
    Unchanged,
    /// A new (unbuilt) texture was made.
    Created {
        /// The texture it replaced, to destroy once no pending work reads it.
        replaced: Option<Box<CoverageTexture>>,
    },
}

/// Everything on the GPU that a style determines: the seed buffers (bit strings and
/// seed table), the stroke texture array, the per-layer table, the tone calibration
/// table (which also depends on the fading settings) and, for the coverage path,
/// the coverage texture.
///
/// # Lifetime
///
/// Create it outside any recording (it uploads with its own short submissions and
/// waits for them). Every command buffer that records a pass reading it (through
/// [`StyleResources::hatch_io`] or [`StyleResources::record_coverage`]) must have
/// finished executing before it is destroyed, which is why
/// [`StyleResources::destroy`] is `unsafe`; [`super::Hatcher`] keeps retired
/// resources until the frames that used them are done. The coverage texture is
/// built on the GPU by [`StyleResources::record_coverage`], once: it stays valid
/// until the style or the coverage parameters change.
pub struct StyleResources {
    style: Style,
    /// Seed bit strings and the seed table.
    pub seeds: SeedBuffers,
    /// Stroke textures, one array layer per style layer.
    pub strokes: StrokeArray,
    /// Per-layer `HatchLayer` table.
    pub layers: Buffer,
    /// The stroke textures as the GPU samples them (for CPU references).
    pub stroke_textures: Vec<StrokeTexture>,
    calibration: CalibrationTable,
    coverage: Option<(CoverageDesc, CoverageTexture)>,
}

/// The calibration on the GPU, and the style's entry in the calibration cache.
struct CalibrationTable {
    source: CalibrationSource,
    calibration: Arc<Calibration>,
    buffer: Buffer,
}

impl StyleResources {
    /// Validates `style` and uploads its seeds, strokes, layer table and its tone
    /// calibration for the fading of `settings`.
    pub fn new(ctx: &Context, style: &Style, settings: &HatchSettings) -> Result<Self> {
        style.validate()?;
        let textures = style
            .layers
            .iter()
            .map(|l| StrokeTexture::load(&l.stroke))
            .collect::<Result<Vec<_>>>()?;
        let sets: Vec<_> = style.layers.iter().map(|l| l.seeds.clone()).collect();
        let seeds = ctx.scoped(SeedBuffers::new(ctx, &PackedSeeds::new(&sets))?);
        let strokes = ctx.scoped(StrokeArray::new(ctx, &textures)?);
        // The pass declares a uniform array of MAX_LAYERS entries: the buffer
        // holds them all (unused ones zero).
        let mut layers: Vec<HatchLayer> = layer_params(style);
        layers.resize(
            crate::gpu::layout::MAX_LAYERS as usize,
            HatchLayer::default(),
        );
        let layers = Buffer::with_data(
            ctx,
            &layers,
            vk::BufferUsageFlags::UNIFORM_BUFFER,
            "hatch layers",
        )?;
        let layers = ctx.scoped(layers);
        let source = CalibrationSource::of(style, &textures);
        let calibration = source.get(settings);
        let buffer = calibration_buffer(ctx, &calibration)?;
        Ok(Self {
            style: style.clone(),
            seeds: Scoped::into_inner(seeds),
            strokes: Scoped::into_inner(strokes),
            layers: Scoped::into_inner(layers),
            stroke_textures: textures,
            calibration: CalibrationTable {
                source,
                calibration,
                buffer,
            },
            coverage: None,
        })
    }

    /// The tone calibration the hatching pass reads.
    pub fn calibration(&self) -> &Calibration {
        &self.calibration.calibration
    }

    /// Makes the calibration table for the fading of `settings` unless the current
    /// one is the same. The table it replaces is handed back for the caller to
    /// destroy once no pending work reads it. Called every frame: a calibration
    /// made before costs a look-up among the style's few in the cache.
    pub fn set_calibration(
        &mut self,
        ctx: &Context,
        settings: &HatchSettings,
    ) -> Result<Option<Buffer>> {
        let calibration = self.calibration.source.get(settings);
        if Arc::ptr_eq(&calibration, &self.calibration.calibration) {
            return Ok(None);
        }
        if calibration.table() == self.calibration.calibration.table() {
            // Other settings, the same table (e.g. fading modes of the raw curve).
            self.calibration.calibration = calibration;
            return Ok(None);
        }
        let buffer = calibration_buffer(ctx, &calibration)?;
        self.calibration.calibration = calibration;
        Ok(Some(std::mem::replace(
            &mut self.calibration.buffer,
            buffer,
        )))
    }

    /// The style these resources were made from.
    pub fn style(&self) -> &Style {
        &self.style
    }

    /// The coverage texture and its parameters, once [`Self::set_coverage`] made one.
    pub fn coverage(&self) -> Option<(&CoverageDesc, &CoverageTexture)> {
        self.coverage.as_ref().map(|(d, t)| (d, t))
    }

    /// Makes the coverage texture for `desc` unless it already exists. A new
    /// texture is empty until [`Self::record_coverage`] builds it; the one it
    /// replaces is handed back for the caller to destroy once no pending work
    /// reads it.
    pub fn set_coverage(&mut self, ctx: &Context, desc: &CoverageDesc) -> Result<CoverageUpdate> {
        if self.coverage.as_ref().is_some_and(|(d, _)| d == desc) {
            return Ok(CoverageUpdate::Unchanged);
        }
        let plan = CoveragePlan::new(&self.style, desc)?;
        let texture = CoverageTexture::new(ctx, plan)?;
        Ok(CoverageUpdate::Created {
            replaced: self
                .coverage
                .replace((*desc, texture))
                .map(|(_, t)| Box::new(t)),
        })
    }

    /// Records both coverage passes for the layers of `layers` (bit `l`: layer `l`;
    /// the others are left as they are): a barrier ordering earlier fragment reads
    /// of the coverage before the rebuild, the build, the compaction, and a barrier
    /// to fragment-shader and transfer reads. With `timer`, region 0 times the build
    /// and region 1 the compaction. Does nothing without a coverage texture.
    ///
    /// # Safety
    /// `cmd` must be recording outside a render pass; the resources must outlive
    /// its execution.
    pub unsafe fn record_coverage(
        &self,
        ctx: &Context,
        cmd: vk::CommandBuffer,
        build: &CoverageBuildPass,
        compact: &CoverageCompactPass,
        timer: Option<&GpuTimer>,
        layers: u32,
    ) -> Result<()> {
        let Some((_, texture)) = &self.coverage else {
            return Ok(());
        };
        // SAFETY: guaranteed by the caller; earlier frames' fragment reads of the
        // coverage finish before the build overwrites it.
        unsafe {
            crate::gpu::barrier::memory_barrier(
                ctx.device(),
                cmd,
                crate::gpu::Access::FRAGMENT_READ,
                crate::gpu::Access {
                    stage: vk::PipelineStageFlags2::ALL_TRANSFER,
                    access: vk::AccessFlags2::NONE,
                },
            );
            texture.record(ctx, cmd, &self.seeds, build, compact, timer, layers)
        }
    }

    /// What the hatching pass of `path` reads, for one frame's parameter buffer and
    /// one draw with its base colour texture. The coverage variant needs
    /// [`Self::set_coverage`] first.
    pub fn hatch_io(
        &self,
        frame: vk::Buffer,
        mesh: MeshIo,
        material: MaterialIo,
        path: ShadingPath,
    ) -> HatchIo {
        let coverage = match path {
            ShadingPath::Coverage => self.coverage.as_ref().map(|(_, t)| HatchCoverageIo {
                layers: t.layers.raw,
                masks: t.masks.view,
                lists: t.lists.view,
            }),
            ShadingPath::BruteForce => None,
        };
        HatchIo {
            frame,
            layers: self.layers.raw,
            calibration: self.calibration.buffer.raw,
            seed_table: self.seeds.table.view,
            strokes: self.strokes.image.view,
            sampler: self.strokes.sampler,
            coverage,
            mesh,
            material,
        }
    }

    /// Destroys every buffer and image.
    ///
    /// # Safety
    /// No pending GPU work may read them.
    pub unsafe fn destroy(self, ctx: &Context) {
        if let Some((_, t)) = self.coverage {
            // SAFETY: guaranteed by the caller.
            unsafe { t.destroy(ctx) };
        }
        // SAFETY: guaranteed by the caller.
        unsafe { self.seeds.destroy(ctx) };
        // SAFETY: guaranteed by the caller.
        unsafe { self.strokes.destroy(ctx) };
        // SAFETY: guaranteed by the caller.
        unsafe { self.layers.destroy(ctx) };
        // SAFETY: guaranteed by the caller.
        unsafe { self.calibration.buffer.destroy(ctx) };
    }
}

/// Uploads a calibration table as the storage buffer the hatching pass reads.
fn calibration_buffer(ctx: &Context, calibration: &Calibration) -> Result<Buffer> {
    Buffer::with_data(
        ctx,
        calibration.table(),
        vk::BufferUsageFlags::STORAGE_BUFFER,
        "tone calibration",
    )
}
