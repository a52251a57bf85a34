//! The two compute passes that build a coverage texture.

use ash::vk;

use crate::error::Result;
use crate::gpu::barrier::{self, Access, ResourceAccess};
use crate::gpu::pipeline::{self, Binding, ComputePipeline};
use crate::gpu::Context;
use crate::layout::{self, CoverageParams};
use crate::shaders;

const fn read(resource: &'static str, access: Access) -> ResourceAccess {
    ResourceAccess {
        resource,
        access,
        layout: None,
        writes: false,
    }
}
const fn write(resource: &'static str, access: Access) -> ResourceAccess {
    ResourceAccess {
        resource,
        access,
        layout: None,
        writes: true,
    }
}

/// What [`CoverageBuildPass::record`] needs: raw buffers and parameters.
#[derive(Clone, Copy, Debug)]
pub struct CoverageBuildIo {
    /// Packed seed strings of all layers.
    pub seed_words: vk::Buffer,
    /// Per-layer `SeedStrings`.
    pub seed_strings: vk::Buffer,
    /// Per-layer `CoverageLayer`.
    pub layers: vk::Buffer,
    /// The bitmasks (cleared and written by the pass).
    pub masks: vk::Buffer,
    /// Push constants.
    pub params: CoverageParams,
    /// Largest seed count of any layer (workgroups along x).
    pub max_seeds: u32,
}

/// Pass 1: clears the bitmasks, then ORs each seed's bit into every texel its
/// maximal footprint overlaps (`atomicOr`).
pub struct CoverageBuildPass {
    pipeline: ComputePipeline,
}

impl CoverageBuildPass {
    /// What the pass reads and writes, in order: the masks are first cleared by a
    /// transfer, then read and written by compute-shader atomics.
    pub const ACCESSES: &'static [ResourceAccess] = &[
        read("seed_words", Access::COMPUTE_READ),
        read("seed_strings", Access::COMPUTE_READ),
        read("layers", Access::COMPUTE_READ),
        write("masks", Access::TRANSFER_WRITE),
        write("masks", Access::COMPUTE_READ_WRITE),
    ];

    /// Creates the pipeline.
    pub fn new(ctx: &Context) -> Result<Self> {
        let stage = vk::ShaderStageFlags::COMPUTE;
        let bindings = [
            Binding::storage(layout::SEED_WORDS_BINDING, stage),
            Binding::storage(layout::SEED_STRINGS_BINDING, stage),
            Binding::storage(layout::COVERAGE_LAYERS_BINDING, stage),
            Binding::storage(layout::COVERAGE_MASK_BINDING, stage),
        ];
        let pipeline = ComputePipeline::new(
            ctx,
            shaders::COVERAGE_BUILD_COMP,
            &bindings,
            std::mem::size_of::<CoverageParams>() as u32,
            "coverage build",
        )?;
        Ok(Self { pipeline })
    }

    /// Records the clear, the internal transfer -> compute barrier and the dispatch.
    ///
    /// # Safety
    /// `cmd` must be recording outside a render pass. The buffers must be live and
    /// sized by the same [`super::CoveragePlan`] as `params`; earlier accesses to
    /// `masks` must be ordered before the clear ([`Self::ACCESSES`]).
    pub unsafe fn record(&self, ctx: &Context, cmd: vk::CommandBuffer, io: &CoverageBuildIo) {
        let device = ctx.device();
        let infos = pipeline::storage_infos(&[io.seed_words, io.seed_strings, io.layers, io.masks]);
        let writes = pipeline::storage_writes(
            &[
                layout::SEED_WORDS_BINDING,
                layout::SEED_STRINGS_BINDING,
                layout::COVERAGE_LAYERS_BINDING,
                layout::COVERAGE_MASK_BINDING,
            ],
            &infos,
        );
        // SAFETY: guaranteed by the caller.
        unsafe {
            ctx.debug()
                .begin_label(cmd, "coverage build", [0.9, 0.4, 0.1, 1.0]);
            device.cmd_fill_buffer(cmd, io.masks, 0, vk::WHOLE_SIZE, 0);
            barrier::memory_barrier(
                device,
                cmd,
                Access::TRANSFER_WRITE,
                Access::COMPUTE_READ_WRITE,
            );
            self.pipeline
                .bind(ctx, cmd, &writes, bytemuck::bytes_of(&io.params));
            device.cmd_dispatch(cmd, io.max_seeds, io.params.layer_count, 1);
            ctx.debug().end_label(cmd);
        }
    }

    /// Destroys the pipeline.
    pub fn destroy(self, ctx: &Context) {
        self.pipeline.destroy(ctx);
    }
}

/// What [`CoverageCompactPass::record`] needs.
#[derive(Clone, Copy, Debug)]
pub struct CoverageCompactIo {
    /// Per-layer `CoverageLayer`.
    pub layers: vk::Buffer,
    /// The bitmasks written by the build pass.
    pub masks: vk::Buffer,
    /// The ID lists (every word written by the pass).
    pub lists: vk::Buffer,
    /// Per-layer `CoverageStats` (cleared and accumulated by the pass).
    pub stats: vk::Buffer,
    /// Push constants.
    pub params: CoverageParams,
}

/// Pass 2: compacts the bitmasks into ID lists and gathers statistics.
pub struct CoverageCompactPass {
    pipeline: ComputePipeline,
}

impl CoverageCompactPass {
    /// What the pass reads and writes. `masks` must be visible to compute reads
    /// (after the build pass: `COMPUTE_READ_WRITE -> COMPUTE_READ`).
    pub const ACCESSES: &'static [ResourceAccess] = &[
        read("layers", Access::COMPUTE_READ),
        read("masks", Access::COMPUTE_READ),
        write("lists", Access::COMPUTE_WRITE),
        write("stats", Access::TRANSFER_WRITE),
        write("stats", Access::COMPUTE_READ_WRITE),
    ];

    /// Creates the pipeline.
    pub fn new(ctx: &Context) -> Result<Self> {
        let stage = vk::ShaderStageFlags::COMPUTE;
        let bindings = [
            Binding::storage(layout::COVERAGE_LAYERS_BINDING, stage),
            Binding::storage(layout::COVERAGE_MASK_BINDING, stage),
            Binding::storage(layout::COVERAGE_LISTS_BINDING, stage),
            Binding::storage(layout::COVERAGE_STATS_BINDING, stage),
        ];
        let pipeline = ComputePipeline::new(
            ctx,
            shaders::COVERAGE_COMPACT_COMP,
            &bindings,
            std::mem::size_of::<CoverageParams>() as u32,
            "coverage compact",
        )?;
        Ok(Self { pipeline })
    }

    /// Records the stats clear, its barrier and the dispatch.
    ///
    /// # Safety
    /// As [`CoverageBuildPass::record`], and the build pass's mask writes must be
    /// made visible to compute reads before this.
    pub unsafe fn record(&self, ctx: &Context, cmd: vk::CommandBuffer, io: &CoverageCompactIo) {
        let device = ctx.device();
        let infos = pipeline::storage_infos(&[io.layers, io.masks, io.lists, io.stats]);
        let writes = pipeline::storage_writes(
            &[
                layout::COVERAGE_LAYERS_BINDING,
                layout::COVERAGE_MASK_BINDING,
                layout::COVERAGE_LISTS_BINDING,
                layout::COVERAGE_STATS_BINDING,
            ],
            &infos,
        );
        let groups = io
            .params
            .resolution
            .div_ceil(layout::COVERAGE_COMPACT_WORKGROUP);
        // SAFETY: guaranteed by the caller.
        unsafe {
            ctx.debug()
                .begin_label(cmd, "coverage compact", [0.9, 0.7, 0.1, 1.0]);
            device.cmd_fill_buffer(cmd, io.stats, 0, vk::WHOLE_SIZE, 0);
            barrier::memory_barrier(
                device,
                cmd,
                Access::TRANSFER_WRITE,
                Access::COMPUTE_READ_WRITE,
            );
            self.pipeline
                .bind(ctx, cmd, &writes, bytemuck::bytes_of(&io.params));
            device.cmd_dispatch(cmd, groups, groups, io.params.layer_count);
            ctx.debug().end_label(cmd);
        }
    }

    /// Destroys the pipeline.
    pub fn destroy(self, ctx: &Context) {
        self.pipeline.destroy(ctx);
    }
}

crate::gpu::scoped::impl_destroy!(CoverageBuildPass, CoverageCompactPass);
