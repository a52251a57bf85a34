//! Images filled from the host: a staging buffer, one copy, and the barriers
//! around it.

use ash::vk;

use super::barrier::{self, Access};
use super::{Buffer, Context, Image, ImageDesc, Submitter};
use crate::util::error::Result;

impl Image {
    /// Creates an image for fragment-shader sampling and fills it from `data`:
    /// `data` goes to a staging buffer, every subresource from undefined to
    /// transfer destination, `regions` (offsets into `data` in bytes) are copied,
    /// and the whole image ends shader-read-only for fragment sampling. Waits for
    /// the copy; the staging buffer is gone when it returns. `desc`'s usage gets
    /// `TRANSFER_DST` added.
    pub fn upload<T: bytemuck::Pod>(
        ctx: &Context,
        desc: &ImageDesc,
        data: &[T],
        regions: &[vk::BufferImageCopy],
        name: &str,
    ) -> Result<Self> {
        let desc = desc.usage(desc.usage | vk::ImageUsageFlags::TRANSFER_DST);
        let image = ctx.scoped(Image::new(ctx, &desc, name)?);
        let staging = ctx.scoped(Buffer::with_data(
            ctx,
            data,
            vk::BufferUsageFlags::TRANSFER_SRC,
            &format!("{name} staging"),
        )?);
        let submitter = ctx.scoped(Submitter::new(ctx, &format!("{name} upload"))?);
        submitter.run(ctx, |cmd| {
            let device = ctx.device();
            // SAFETY: recording outside a render pass; the image and the staging
            // buffer are live, and the caller's regions lie within both (the
            // validation layer checks them).
            unsafe {
                barrier::image_barrier(
                    device,
                    cmd,
                    image.raw,
                    image.full_range(),
                    Access::NONE,
                    vk::ImageLayout::UNDEFINED,
                    Access::TRANSFER_WRITE,
                    vk::ImageLayout::TRANSFER_DST_OPTIMAL,
                );
                device.cmd_copy_buffer_to_image(
                    cmd,
                    staging.raw,
                    image.raw,
                    vk::ImageLayout::TRANSFER_DST_OPTIMAL,
                    regions,
                );
                barrier::image_barrier(
                    device,
                    cmd,
                    image.raw,
                    image.full_range(),
                    Access::TRANSFER_WRITE,
                    vk::ImageLayout::TRANSFER_DST_OPTIMAL,
                    Access::FRAGMENT_SAMPLED,
                    vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL,
                );
            }
            Ok(())
        })?;
        Ok(super::Scoped::into_inner(image))
    }
}
