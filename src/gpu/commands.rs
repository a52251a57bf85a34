//! A command pool, one primary command buffer and a fence: the submission helper
//! for the CLI, the tests and users without an engine. Passes never use it.

use ash::vk;

use super::Context;
use crate::util::error::{Result, VkResultExt};

/// Records one command buffer, submits it and waits for it.
pub struct Submitter {
    pool: vk::CommandPool,
    cmd: vk::CommandBuffer,
    fence: vk::Fence,
}

impl Submitter {
    /// Creates the pool, command buffer and fence on the context's queue family.
    pub fn new(ctx: &Context, name: &str) -> Result<Self> {
        let device = ctx.device();
        let pool_info = vk::CommandPoolCreateInfo::default()
            .queue_family_index(ctx.queue_family())
            .flags(vk::CommandPoolCreateFlags::RESET_COMMAND_BUFFER);
        // SAFETY: valid create infos; every object is destroyed in `destroy`.
        unsafe {
            let pool = device
                .create_command_pool(&pool_info, None)
                .vk("vkCreateCommandPool")?;
            let alloc = vk::CommandBufferAllocateInfo::default()
                .command_pool(pool)
                .level(vk::CommandBufferLevel::PRIMARY)
                .command_buffer_count(1);
            let cmd = match device.allocate_command_buffers(&alloc) {
                Ok(c) => c[0],
                Err(r) => {
                    device.destroy_command_pool(pool, None);
                    return Err(crate::Error::Vk {
                        call: "vkAllocateCommandBuffers",
                        result: r,
                    });
                }
            };
            let fence = match device.create_fence(&vk::FenceCreateInfo::default(), None) {
                Ok(f) => f,
                Err(r) => {
                    device.destroy_command_pool(pool, None);
                    return Err(crate::Error::Vk {
                        call: "vkCreateFence",
                        result: r,
                    });
                }
            };
            ctx.debug().name(pool, &format!("{name} pool"));
            ctx.debug().name(cmd, &format!("{name} commands"));
            ctx.debug().name(fence, &format!("{name} fence"));
            Ok(Self { pool, cmd, fence })
        }
    }

    /// Records `record` into the command buffer, submits it and waits for the fence.
    pub fn run<T>(
        &self,
        ctx: &Context,
        record: impl FnOnce(vk::CommandBuffer) -> Result<T>,
    ) -> Result<T> {
        let device = ctx.device();
        // SAFETY: the previous submission (if any) completed before `run` returned,
        // so the command buffer is not pending.
        let value = unsafe { record_one_time(device, self.cmd, record)? };
        let cmds = [vk::CommandBufferSubmitInfo::default().command_buffer(self.cmd)];
        let submit = [vk::SubmitInfo2::default().command_buffer_infos(&cmds)];
        // SAFETY: the command buffer is executable, the fence is unsignaled (reset
        // after every wait) and the queue is used from this thread only.
        unsafe {
            device
                .queue_submit2(ctx.queue(), &submit, self.fence)
                .vk("vkQueueSubmit2")?;
            device
                .wait_for_fences(&[self.fence], true, u64::MAX)
                .vk("vkWaitForFences")?;
            device.reset_fences(&[self.fence]).vk("vkResetFences")?;
        }
        Ok(value)
    }

    /// Destroys the fence and the pool (with its command buffer).
    pub fn destroy(self, ctx: &Context) {
        // SAFETY: `run` waits for every submission, so nothing is pending.
        unsafe {
            ctx.device().destroy_fence(self.fence, None);
            ctx.device().destroy_command_pool(self.pool, None);
        }
    }
}

/// Resets `cmd`, begins it for one submission, runs `record` on it and ends it,
/// also when `record` failed (so that it can be reset next time).
///
/// # Safety
/// `cmd` must be a command buffer of `device` from a pool that allows resets, and
/// not pending.
pub unsafe fn record_one_time<T>(
    device: &ash::Device,
    cmd: vk::CommandBuffer,
    record: impl FnOnce(vk::CommandBuffer) -> Result<T>,
) -> Result<T> {
    let begin =
        vk::CommandBufferBeginInfo::default().flags(vk::CommandBufferUsageFlags::ONE_TIME_SUBMIT);
    // SAFETY: guaranteed by the caller.
    unsafe {
        device
            .reset_command_buffer(cmd, vk::CommandBufferResetFlags::empty())
            .vk("vkResetCommandBuffer")?;
        device
            .begin_command_buffer(cmd, &begin)
            .vk("vkBeginCommandBuffer")?;
    }
    let recorded = record(cmd);
    // SAFETY: the command buffer is recording.
    let ended = unsafe { device.end_command_buffer(cmd) }.vk("vkEndCommandBuffer");
    let value = recorded?;
    ended?;
    Ok(value)
}
