//! The two compute passes that build a coverage texture.

use ash::vk;

use crate::error::Result;
use crate::gpu::barrier::{self, Access};
use crate::gpu::interface::{Descriptor, PassInterface};
use crate::gpu::pipeline::ComputePipeline;
use crate::gpu::Context;
use crate::layout::{self, passes, CoverageParams};
use crate::shaders;

/// What [`CoverageBuildPass::record`] needs: raw buffers and parameters.
#[derive(Clone, Copy, Debug)]
pub struct CoverageBuildIo {
    /// Packed seed strings of all layers.
    pub seed_words: vk::Buffer,
    /// Per-layer `SeedStrings`.
    pub seed_strings: vk::Buffer,
    /// Per-layer `CoverageLayer` (`coverage_layers` in the interface).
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
    /// The pass's declaration: its bindings and, in order, every access it makes
    /// (the masks are first cleared by a transfer, then read and written by
    /// compute-shader atomics). [`PassInterface::accesses`] is what a host places
    /// its barriers from.
    pub const INTERFACE: &'static PassInterface = &passes::COVERAGE_BUILD;

    /// Creates the pipeline.
    pub fn new(ctx: &Context) -> Result<Self> {
        let pipeline = ComputePipeline::new(ctx, Self::INTERFACE, shaders::COVERAGE_BUILD_COMP)?;
        Ok(Self { pipeline })
    }

    /// Records the clear, the internal transfer -> compute barrier and the dispatch.
    ///
    /// # Safety
    /// `cmd` must be recording outside a render pass. The buffers must be live and
    /// sized by the same [`super::CoveragePlan`] as `params`; earlier accesses to
    /// `masks` must be ordered before the clear ([`Self::INTERFACE`]).
    pub unsafe fn record(
        &self,
        ctx: &Context,
        cmd: vk::CommandBuffer,
        io: &CoverageBuildIo,
    ) -> Result<()> {
        let device = ctx.device();
        let descriptors = [
            Descriptor::buffer("seed_words", io.seed_words),
            Descriptor::buffer("seed_strings", io.seed_strings),
            Descriptor::buffer("coverage_layers", io.layers),
            Descriptor::buffer("masks", io.masks),
        ];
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
                .bind(ctx, cmd, &descriptors, bytemuck::bytes_of(&io.params))?;
            device.cmd_dispatch(cmd, io.max_seeds, io.params.layer_count, 1);
            ctx.debug().end_label(cmd);
        }
        Ok(())
    }

    /// Destroys the pipeline.
    ///
    /// # Safety
    /// No pending GPU work may use it.
    pub unsafe fn destroy(self, ctx: &Context) {
        // SAFETY: guaranteed by the caller.
        unsafe { self.pipeline.destroy(ctx) };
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
    /// The pass's declaration. `masks` must be visible to compute reads (after the
    /// build pass: `COMPUTE_READ_WRITE -> COMPUTE_READ`).
    pub const INTERFACE: &'static PassInterface = &passes::COVERAGE_COMPACT;

    /// Creates the pipeline.
    pub fn new(ctx: &Context) -> Result<Self> {
        let pipeline = ComputePipeline::new(ctx, Self::INTERFACE, shaders::COVERAGE_COMPACT_COMP)?;
        Ok(Self { pipeline })
    }

    /// Records the stats clear, its barrier and the dispatch.
    ///
    /// # Safety
    /// As [`CoverageBuildPass::record`], and the build pass's mask writes must be
    /// made visible to compute reads before this.
    pub unsafe fn record(
        &self,
        ctx: &Context,
        cmd: vk::CommandBuffer,
        io: &CoverageCompactIo,
    ) -> Result<()> {
        let device = ctx.device();
        let descriptors = [
            Descriptor::buffer("coverage_layers", io.layers),
            Descriptor::buffer("masks", io.masks),
            Descriptor::buffer("lists", io.lists),
            Descriptor::buffer("stats", io.stats),
        ];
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
                .bind(ctx, cmd, &descriptors, bytemuck::bytes_of(&io.params))?;
            device.cmd_dispatch(cmd, groups, groups, io.params.layer_count);
            ctx.debug().end_label(cmd);
        }
        Ok(())
    }

    /// Destroys the pipeline.
    ///
    /// # Safety
    /// No pending GPU work may use it.
    pub unsafe fn destroy(self, ctx: &Context) {
        // SAFETY: guaranteed by the caller.
        unsafe { self.pipeline.destroy(ctx) };
    }
}

crate::gpu::scoped::impl_destroy!(CoverageBuildPass, CoverageCompactPass);
