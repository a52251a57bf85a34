//! Work counters: precise occlusion queries that count the fragments a draw
//! shades, so that tests and benchmarks can count work instead of timing it.
//!
//! An occlusion query counts the samples that pass the depth test. The hatching
//! fragment shader declares `early_fragment_tests`, so the depth test runs before
//! it and it is invoked exactly for the fragments counted (helper invocations
//! aside). The pipeline statistic `FRAGMENT_SHADER_INVOCATIONS` would be the
//! direct count, but lavapipe adds 16 per 4x4 block it rasterizes, before the
//! depth test, so it does not see the fragments the depth test saves.

use ash::vk;

use super::Context;
use crate::util::error::{Error, Result, VkResultExt};

/// `capacity` precise occlusion queries; query `i` counts the samples of the
/// draws recorded between [`FragmentCounter::begin`] and [`FragmentCounter::end`]
/// of `i` that pass the depth test (at one sample per pixel: the fragments
/// shaded, for a fragment shader with early fragment tests). Needs the
/// `occlusionQueryPrecise` feature ([`crate::gpu::DeviceInfo::precise_occlusion`]).
pub struct FragmentCounter {
    /// The query pool.
    pub raw: vk::QueryPool,
    capacity: u32,
}

impl FragmentCounter {
    /// A counter of `capacity` queries; an error where the context did not enable
    /// `occlusionQueryPrecise`.
    pub fn new(ctx: &Context, capacity: u32, name: &str) -> Result<Self> {
        if !ctx.info().precise_occlusion {
            return Err(Error::invalid(
                "fragment counter",
                "the device was created without the occlusionQueryPrecise feature",
            ));
        }
        let capacity = capacity.max(1);
        let info = vk::QueryPoolCreateInfo::default()
            .query_type(vk::QueryType::OCCLUSION)
            .query_count(capacity);
        // SAFETY: valid create info; destroyed in `destroy`.
        let raw = unsafe { ctx.device().create_query_pool(&info, None) }.vk("vkCreateQueryPool")?;
        ctx.debug().name(raw, name);
        Ok(Self { raw, capacity })
    }

    /// Resets every query; record before the first [`FragmentCounter::begin`].
    ///
    /// # Safety
    /// `cmd` must be recording, outside a render pass instance.
    pub unsafe fn reset(&self, device: &ash::Device, cmd: vk::CommandBuffer) {
        // SAFETY: guaranteed by the caller.
        unsafe { device.cmd_reset_query_pool(cmd, self.raw, 0, self.capacity) };
    }

    /// Starts counting into query `i`.
    ///
    /// # Safety
    /// `cmd` must be recording, `i < capacity`, query `i` reset and not begun since,
    /// and [`FragmentCounter::end`] recorded in the same render pass instance (or
    /// outside one, if this is).
    pub unsafe fn begin(&self, device: &ash::Device, cmd: vk::CommandBuffer, i: u32) {
        // SAFETY: guaranteed by the caller (the device enabled precise queries).
        unsafe { device.cmd_begin_query(cmd, self.raw, i, vk::QueryControlFlags::PRECISE) };
    }

    /// Stops counting into query `i`.
    ///
    /// # Safety
    /// As [`FragmentCounter::begin`], which must have been recorded for `i`.
    pub unsafe fn end(&self, device: &ash::Device, cmd: vk::CommandBuffer, i: u32) {
        // SAFETY: guaranteed by the caller.
        unsafe { device.cmd_end_query(cmd, self.raw, i) };
    }

    /// The samples counted by query `i` in the last completed submission. Only a
    /// query that submission began and ended may be read (waiting on an unwritten
    /// one would never return).
    pub fn read(&self, ctx: &Context, i: u32) -> Result<u64> {
        if i >= self.capacity {
            return Err(Error::invalid(
                "fragment counter query",
                format!("{i} is beyond the {} queries", self.capacity),
            ));
        }
        let mut count = [0u64; 1];
        // SAFETY: the query was written by a submission the caller waited for.
        unsafe {
            ctx.device()
                .get_query_pool_results(
                    self.raw,
                    i,
                    &mut count,
                    vk::QueryResultFlags::TYPE_64 | vk::QueryResultFlags::WAIT,
                )
                .vk("vkGetQueryPoolResults")?;
        }
        Ok(count[0])
    }

    /// Destroys the pool.
    ///
    /// # Safety
    /// No pending GPU work may use it.
    pub unsafe fn destroy(self, ctx: &Context) {
        // SAFETY: guaranteed by the caller.
        unsafe { ctx.device().destroy_query_pool(self.raw, None) };
    }
}
