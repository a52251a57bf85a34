//! GPU timestamps: a query pool of pairs around each timed pass.

use ash::vk;

use super::Context;
use crate::util::error::{Result, VkResultExt};

/// `2 * capacity` timestamp queries; region `i` is bracketed by queries `2i` and `2i+1`.
pub struct GpuTimer {
    /// The query pool.
    pub raw: vk::QueryPool,
    capacity: u32,
    period_ns: f64,
}

impl GpuTimer {
    /// A timer for up to `capacity` timed regions per recording.
    pub fn new(ctx: &Context, capacity: u32, name: &str) -> Result<Self> {
        let info = vk::QueryPoolCreateInfo::default()
            .query_type(vk::QueryType::TIMESTAMP)
            .query_count(2 * capacity.max(1));
        // SAFETY: valid create info; destroyed in `destroy`.
        let raw = unsafe { ctx.device().create_query_pool(&info, None) }.vk("vkCreateQueryPool")?;
        ctx.debug().name(raw, name);
        Ok(Self {
            raw,
            capacity: capacity.max(1),
            period_ns: ctx.info().timestamp_period_ns,
        })
    }

    /// Number of timed regions.
    pub fn capacity(&self) -> u32 {
        self.capacity
    }

    /// Resets every query; record before the first [`GpuTimer::begin`].
    ///
    /// # Safety
    /// `cmd` must be recording, outside a render pass instance.
    pub unsafe fn reset(&self, device: &ash::Device, cmd: vk::CommandBuffer) {
        // SAFETY: guaranteed by the caller.
        unsafe { device.cmd_reset_query_pool(cmd, self.raw, 0, 2 * self.capacity) };
    }

    /// Marks the start of region `i` (after all previous commands).
    ///
    /// # Safety
    /// `cmd` must be recording and `i < capacity`.
    pub unsafe fn begin(&self, device: &ash::Device, cmd: vk::CommandBuffer, i: u32) {
        // SAFETY: guaranteed by the caller.
        unsafe {
            device.cmd_write_timestamp2(cmd, vk::PipelineStageFlags2::ALL_COMMANDS, self.raw, 2 * i)
        };
    }

    /// Marks the end of region `i`.
    ///
    /// # Safety
    /// As [`GpuTimer::begin`].
    pub unsafe fn end(&self, device: &ash::Device, cmd: vk::CommandBuffer, i: u32) {
        // SAFETY: guaranteed by the caller.
        unsafe {
            device.cmd_write_timestamp2(
                cmd,
                vk::PipelineStageFlags2::ALL_COMMANDS,
                self.raw,
                2 * i + 1,
            )
        };
    }

    /// Milliseconds of regions `first .. first + count` of the last completed
    /// submission. Only regions that submission wrote may be read (waiting on an
    /// unwritten query would never return).
    pub fn read_ms(&self, ctx: &Context, first: u32, count: u32) -> Result<Vec<f64>> {
        if first + count > self.capacity {
            return Err(crate::Error::invalid(
                "timer regions",
                format!("{first}+{count} exceed {}", self.capacity),
            ));
        }
        let mut ticks = vec![0u64; 2 * count as usize];
        // SAFETY: the queries were written by a submission the caller waited for.
        unsafe {
            ctx.device()
                .get_query_pool_results(
                    self.raw,
                    2 * first,
                    &mut ticks,
                    vk::QueryResultFlags::TYPE_64 | vk::QueryResultFlags::WAIT,
                )
                .vk("vkGetQueryPoolResults")?;
        }
        Ok(ticks
            .chunks(2)
            .map(|p| p[1].saturating_sub(p[0]) as f64 * self.period_ns * 1e-6)
            .collect())
    }

    /// Destroys the pool.
    ///
    /// # Safety
    /// No pending GPU work may use it.
    pub unsafe fn destroy(self, ctx: &Context) {
        // SAFETY: no submission using the pool is pending (results were read with WAIT).
        unsafe { ctx.device().destroy_query_pool(self.raw, None) };
    }
}
