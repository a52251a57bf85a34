//! The coverage texture (docs/method.md section 5, the paper's section 6.1).
//!
//! For every layer, a `resolution x resolution` grid over the seed-space unit tile
//! (toroidal) lists the seeds whose maximal stroke footprint overlaps each texel, so
//! that shading evaluates only those instead of all N seeds.
//!
//! - Pass 1, [`CoverageBuildPass`]: one bit per seed and texel, set with `atomicOr`.
//! - Pass 2, [`CoverageCompactPass`]: the bitmasks become ID lists of fixed
//!   capacity; a texel whose list would overflow keeps only its count, and shading
//!   reads its bitmask instead, so nothing is ever dropped. Overflows are counted.
//!
//! The footprint of a seed is the rectangle of its stroke at its largest, `2 F e`
//! (the m = 0 size doubled), rotated by the layer angle, around the seed and its
//! periodic instances. Strokes whose maximal footprint does not fit in the tile
//! would be cut by the nearest-instance rule of the shading; they are refused with
//! an error naming the layer and the parameters to change.
//!
//! [`reference`](mod@reference) mirrors both passes on the CPU, operation for operation, so tests
//! compare the GPU results exactly.

mod passes;

use ash::vk;

pub use passes::{CoverageBuildIo, CoverageBuildPass, CoverageCompactIo, CoverageCompactPass};

use crate::gpu::layout::{CoverageLayer, CoverageParams, CoverageStats};
use crate::gpu::{barrier, Access, Buffer, BufferDesc, Context, GpuTimer, Scoped};
use crate::method::style::Style;
use crate::passes::seed_gpu::{PackedSeeds, SeedBuffers};
use crate::util::error::{Error, Result};

/// Margin (seed-space units) added to footprints so that f32 rounding in the build
/// and in the shading can never make the coverage miss a stroke. Texels are at
/// least 1/1024 wide, so the margin adds far less than a texel.
pub const FOOTPRINT_MARGIN: f64 = 1.0 / (1u64 << 20) as f64;

/// How to build a coverage texture.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct CoverageDesc {
    /// Texels per side, a power of two in 8..=1024.
    pub resolution: u32,
    /// Words per texel of the ID lists (one count word, then two IDs per word), >= 2.
    pub list_words: u32,
}

impl Default for CoverageDesc {
    /// 128 x 128 texels with lists of 14 IDs (8 words), chosen by measurement:
    /// see BENCHMARKS.md.
    fn default() -> Self {
        Self {
            resolution: 128,
            list_words: 8,
        }
    }
}

impl CoverageDesc {
    /// IDs that fit in one list.
    pub fn list_capacity(&self) -> u32 {
        2 * (self.list_words - 1)
    }

    /// Checks the values.
    pub fn validate(&self) -> Result<()> {
        let max = crate::gpu::layout::COVERAGE_MAX_RESOLUTION;
        if !self.resolution.is_power_of_two() || !(8..=max).contains(&self.resolution) {
            return Err(Error::invalid(
                "coverage resolution",
                format!("{} is not a power of two in 8..={max}", self.resolution),
            ));
        }
        if !(2..=513).contains(&self.list_words) {
            return Err(Error::invalid(
                "coverage list words",
                format!(
                    "{} is outside 2..=513 (one count word plus two IDs per word)",
                    self.list_words
                ),
            ));
        }
        Ok(())
    }
}

/// Where everything of a coverage texture lives, derived from a style.
#[derive(Clone, Debug, PartialEq)]
pub struct CoveragePlan {
    /// Build parameters.
    pub desc: CoverageDesc,
    /// Per-layer footprint geometry and buffer offsets.
    pub layers: Vec<CoverageLayer>,
    /// Seed strings of all layers.
    pub seeds: PackedSeeds,
    /// Total mask words (all layers).
    pub mask_words: u64,
    /// Total list words (all layers).
    pub list_words: u64,
}

impl CoveragePlan {
    /// Computes footprints and offsets; refuses strokes that do not fit in a tile.
    pub fn new(style: &Style, desc: &CoverageDesc) -> Result<Self> {
        style.validate()?;
        desc.validate()?;
        let texels = u64::from(desc.resolution) * u64::from(desc.resolution);
        let mut layers = Vec::with_capacity(style.layers.len());
        let (mut mask_words, mut list_words) = (0u64, 0u64);
        for (i, layer) in style.layers.iter().enumerate() {
            let theta = layer.angle_deg.to_radians();
            let dir = [theta.cos(), theta.sin()];
            let half = [
                style.density * layer.stroke_px[0],
                style.density * layer.stroke_px[1],
            ];
            let aabb = [
                half[0] * dir[0].abs() + half[1] * dir[1].abs() + FOOTPRINT_MARGIN,
                half[0] * dir[1].abs() + half[1] * dir[0].abs() + FOOTPRINT_MARGIN,
            ];
            if aabb[0] > 0.5 || aabb[1] > 0.5 {
                return Err(Error::invalid(
                    format!("layer {i} stroke size"),
                    format!(
                        "the largest stroke (2 F e = {:.3} x {:.3} of a seed tile at {} degrees) does not fit in the \
                         seed tile, so the nearest-instance rule would cut it: lower the density F ({}) or the \
                         stroke size {:?} px so that F * length stays below about 0.5",
                        2.0 * half[0],
                        2.0 * half[1],
                        layer.angle_deg,
                        style.density,
                        layer.stroke_px
                    ),
                ));
            }
            let words_per_texel = (layer.seeds.len() as u32 / 32).max(1);
            layers.push(CoverageLayer {
                dir: [dir[0] as f32, dir[1] as f32],
                half_size: [
                    (half[0] + FOOTPRINT_MARGIN) as f32,
                    (half[1] + FOOTPRINT_MARGIN) as f32,
                ],
                aabb_half: [aabb[0] as f32, aabb[1] as f32],
                mask_offset: u32::try_from(mask_words)
                    .map_err(|_| Error::invalid("coverage size", "masks exceed 2^32 words"))?,
                words_per_texel,
                list_offset: u32::try_from(list_words)
                    .map_err(|_| Error::invalid("coverage size", "lists exceed 2^32 words"))?,
                ..Default::default()
            });
            mask_words += texels * u64::from(words_per_texel);
            list_words += texels * u64::from(desc.list_words);
        }
        if mask_words > u64::from(u32::MAX) || list_words > u64::from(u32::MAX) {
            return Err(Error::invalid(
                "coverage size",
                "buffers exceed 2^32 words; lower the resolution",
            ));
        }
        let sets: Vec<_> = style.layers.iter().map(|l| l.seeds.clone()).collect();
        Ok(Self {
            desc: *desc,
            layers,
            seeds: PackedSeeds::new(&sets),
            mask_words,
            list_words,
        })
    }

    /// Push constants of both passes.
    pub fn params(&self) -> CoverageParams {
        CoverageParams {
            resolution: self.desc.resolution,
            list_words: self.desc.list_words,
            layer_count: self.layers.len() as u32,
            _pad0: 0,
        }
    }

    /// Largest seed count of any layer.
    pub fn max_seeds(&self) -> u32 {
        self.seeds
            .layers
            .iter()
            .map(|s| s.seed_count)
            .max()
            .unwrap_or(0)
    }

    /// Bytes of GPU memory for masks and lists.
    pub fn memory_bytes(&self) -> u64 {
        4 * (self.mask_words + self.list_words)
    }
}

/// The GPU resources of one coverage texture: footprints, bitmasks, lists and
/// statistics. The seed strings it is built from live in [`SeedBuffers`], shared
/// with the hatching pass.
pub struct CoverageTexture {
    /// What it was planned from.
    pub plan: CoveragePlan,
    /// Per-layer [`CoverageLayer`].
    pub layers: Buffer,
    /// Bitmasks, all layers.
    pub masks: Buffer,
    /// ID lists, all layers.
    pub lists: Buffer,
    /// Per-layer [`CoverageStats`].
    pub stats: Buffer,
}

impl CoverageTexture {
    /// Uploads the footprints and creates the outputs of `plan`.
    pub fn new(ctx: &Context, plan: CoveragePlan) -> Result<Self> {
        // Read as a storage buffer by the coverage passes and as a uniform array
        // of MAX_LAYERS entries by the hatching pass: the buffer holds them all.
        let mut table = plan.layers.clone();
        table.resize(
            crate::gpu::layout::MAX_LAYERS as usize,
            CoverageLayer::default(),
        );
        let layers = ctx.scoped(Buffer::with_data(
            ctx,
            &table,
            vk::BufferUsageFlags::STORAGE_BUFFER | vk::BufferUsageFlags::UNIFORM_BUFFER,
            "coverage layers",
        )?);
        let masks = ctx.scoped(Buffer::new(
            ctx,
            &BufferDesc::gpu_storage(4 * plan.mask_words).texel_view(vk::Format::R32_UINT),
            "coverage masks",
        )?);
        let lists = ctx.scoped(Buffer::new(
            ctx,
            &BufferDesc::gpu_storage(4 * plan.list_words).texel_view(vk::Format::R32_UINT),
            "coverage lists",
        )?);
        let stats_bytes = (std::mem::size_of::<CoverageStats>() * plan.layers.len()) as u64;
        let stats = Buffer::new(ctx, &BufferDesc::gpu_storage(stats_bytes), "coverage stats")?;
        Ok(Self {
            plan,
            layers: Scoped::into_inner(layers),
            masks: Scoped::into_inner(masks),
            lists: Scoped::into_inner(lists),
            stats,
        })
    }

    /// The build pass's inputs and outputs, for the layers of `layers` (bit `l`:
    /// layer `l`).
    pub fn build_io(&self, seeds: &SeedBuffers, layers: u32) -> CoverageBuildIo {
        let texels = u64::from(self.plan.desc.resolution).pow(2);
        let mut mask_ranges = [(0, 0); crate::gpu::layout::MAX_LAYERS as usize];
        for (range, l) in mask_ranges.iter_mut().zip(&self.plan.layers) {
            *range = (
                u64::from(l.mask_offset),
                texels * u64::from(l.words_per_texel),
            );
        }
        CoverageBuildIo {
            seed_words: seeds.words.raw,
            seed_strings: seeds.strings.raw,
            layers: self.layers.raw,
            masks: self.masks.raw,
            params: self.plan.params(),
            max_seeds: self.plan.max_seeds(),
            layers_built: layers,
            mask_ranges,
        }
    }

    /// The compaction pass's inputs and outputs, for the layers of `layers`.
    pub fn compact_io(&self, layers: u32) -> CoverageCompactIo {
        CoverageCompactIo {
            layers: self.layers.raw,
            masks: self.masks.raw,
            lists: self.lists.raw,
            stats: self.stats.raw,
            params: self.plan.params(),
            layers_built: layers,
        }
    }

    /// Every layer of the texture, as a mask for [`Self::record`].
    pub fn all_layers(&self) -> u32 {
        crate::method::reach::layer_mask(self.plan.layers.len())
    }

    /// Records both passes for the layers of `layers` (bit `l`: layer `l`; the
    /// other layers' data is left as it is) with the barrier between them and a
    /// final barrier that makes masks and lists visible to fragment shaders (the
    /// hatching pass) and to transfers (readback). With `timer`, region 0 times the
    /// build and region 1 the compaction.
    ///
    /// # Safety
    /// `cmd` must be recording outside a render pass; `seeds` must hold the plan's
    /// seed strings; earlier readers of the masks, lists and stats must be ordered
    /// before this by the caller.
    #[allow(clippy::too_many_arguments)]
    pub unsafe fn record(
        &self,
        ctx: &Context,
        cmd: vk::CommandBuffer,
        seeds: &SeedBuffers,
        build: &CoverageBuildPass,
        compact: &CoverageCompactPass,
        timer: Option<&GpuTimer>,
        layers: u32,
    ) -> Result<()> {
        let device = ctx.device();
        // SAFETY: guaranteed by the caller; the io structs name this texture's live
        // buffers, sized by its plan.
        unsafe {
            if let Some(t) = timer {
                t.begin(device, cmd, 0);
            }
            build.record(ctx, cmd, &self.build_io(seeds, layers))?;
            if let Some(t) = timer {
                t.end(device, cmd, 0);
            }
            barrier::memory_barrier(
                device,
                cmd,
                Access::COMPUTE_READ_WRITE,
                Access::COMPUTE_READ,
            );
            if let Some(t) = timer {
                t.begin(device, cmd, 1);
            }
            compact.record(ctx, cmd, &self.compact_io(layers))?;
            if let Some(t) = timer {
                t.end(device, cmd, 1);
            }
            let after = Access {
                stage: vk::PipelineStageFlags2::FRAGMENT_SHADER
                    | vk::PipelineStageFlags2::ALL_TRANSFER,
                access: vk::AccessFlags2::SHADER_SAMPLED_READ | vk::AccessFlags2::TRANSFER_READ,
            };
            barrier::memory_barrier(device, cmd, Access::COMPUTE_READ_WRITE, after);
        }
        Ok(())
    }

    /// Destroys every buffer.
    ///
    /// # Safety
    /// No pending GPU work may use it.
    pub unsafe fn destroy(self, ctx: &Context) {
        for b in [self.layers, self.masks, self.lists, self.stats] {
            // SAFETY: guaranteed by the caller.
            unsafe { b.destroy(ctx) };
        }
    }
}

crate::gpu::scoped::impl_destroy!(CoverageTexture);

/// Statistics of one layer's coverage.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct LayerStats {
    /// Mean list length over all texels.
    pub mean_ids: f64,
    /// Longest list.
    pub max_ids: u32,
    /// Texels no stroke touches.
    pub empty_texels: u32,
    /// Texels whose list overflowed (shaded from the bitmask).
    pub overflow_texels: u32,
}

impl LayerStats {
    /// From the GPU's (or the reference's) raw counters.
    pub fn from_raw(raw: &CoverageStats, resolution: u32) -> Self {
        Self {
            mean_ids: f64::from(raw.total_ids) / f64::from(resolution * resolution),
            max_ids: raw.max_ids,
            empty_texels: raw.empty_texels,
            overflow_texels: raw.overflow_texels,
        }
    }
}

/// One texel's seed IDs from a list (or, on overflow, from its bitmask).
pub fn texel_ids(
    plan: &CoveragePlan,
    layer: usize,
    texel: usize,
    masks: &[u32],
    lists: &[u32],
) -> Vec<u32> {
    let l = &plan.layers[layer];
    let base = l.list_offset as usize + texel * plan.desc.list_words as usize;
    let count = lists[base];
    if count <= plan.desc.list_capacity() {
        (0..count as usize)
            .map(|k| (lists[base + 1 + k / 2] >> (16 * (k % 2))) & 0xFFFF)
            .collect()
    } else {
        let m = l.mask_offset as usize + texel * l.words_per_texel as usize;
        (0..l.words_per_texel as usize)
            .flat_map(|w| {
                (0..32)
                    .filter(move |b| masks[m + w] >> b & 1 == 1)
                    .map(move |b| (w * 32 + b) as u32)
            })
            .collect()
    }
}

/// A coverage texture built on the GPU and read back, with its GPU timings.
pub struct GpuCoverage {
    /// Masks, lists and statistics as the GPU wrote them.
    pub data: crate::reference::coverage::CoverageData,
    /// Build pass time (GPU timestamps), milliseconds.
    pub build_ms: f64,
    /// Compaction pass time, milliseconds.
    pub compact_ms: f64,
}

/// Builds the coverage of `plan` on the GPU and reads everything back (for tests,
/// statistics and the CLI; a renderer keeps the texture on the GPU instead).
pub fn build_on_gpu(ctx: &Context, plan: CoveragePlan) -> Result<GpuCoverage> {
    let build = ctx.scoped(CoverageBuildPass::new(ctx)?);
    let compact = ctx.scoped(CoverageCompactPass::new(ctx)?);
    let seeds = ctx.scoped(SeedBuffers::new(ctx, &plan.seeds)?);
    let texture = ctx.scoped(CoverageTexture::new(ctx, plan)?);
    let timer = ctx.scoped(GpuTimer::new(ctx, 2, "coverage timer")?);
    let sources = [&texture.masks, &texture.lists, &texture.stats];
    let mut readbacks = ctx.scoped(Vec::new());
    for (src, name) in sources.iter().zip(["masks", "lists", "stats"]) {
        readbacks.push(Buffer::new(
            ctx,
            &BufferDesc::readback(src.desc.size),
            &format!("coverage {name} readback"),
        )?);
    }
    let submitter = ctx.scoped(crate::gpu::Submitter::new(ctx, "coverage")?);
    submitter.run(ctx, |cmd| {
        let device = ctx.device();
        // SAFETY: `cmd` is recording outside a render pass; all buffers are live and
        // the readbacks are as large as their sources.
        unsafe {
            timer.reset(device, cmd);
            let all = texture.all_layers();
            texture.record(ctx, cmd, &seeds, &build, &compact, Some(&timer), all)?;
            for (src, dst) in sources.iter().zip(readbacks.iter()) {
                let region = [vk::BufferCopy {
                    src_offset: 0,
                    dst_offset: 0,
                    size: src.desc.size,
                }];
                device.cmd_copy_buffer(cmd, src.raw, dst.raw, &region);
            }
            barrier::memory_barrier(device, cmd, Access::TRANSFER_WRITE, Access::HOST_READ);
        }
        Ok(())
    })?;
    let times = timer.read_ms(ctx, 0, 2)?;
    Ok(GpuCoverage {
        data: crate::reference::coverage::CoverageData {
            masks: readbacks[0].read()?,
            lists: readbacks[1].read()?,
            stats: readbacks[2].read()?,
        },
        build_ms: times[0],
        compact_ms: times[1],
    })
}
