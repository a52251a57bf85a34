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

use crate::gpu::layout::{CoverageLayer, CoverageStats};
use crate::gpu::{barrier, Access, Buffer, BufferDesc, Context, GpuTimer, Scoped};
use crate::method::coverage::{CoverageData, CoveragePlan};
use crate::passes::seed_gpu::SeedBuffers;
use crate::util::error::Result;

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
    pub data: CoverageData,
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
        data: CoverageData {
            masks: readbacks[0].read()?,
            lists: readbacks[1].read()?,
            stats: readbacks[2].read()?,
        },
        build_ms: times[0],
        compact_ms: times[1],
    })
}
