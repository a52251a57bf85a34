//! A headless render target (color + depth) and its readback.

use ash::vk;

use super::attachment::{self, Attachments, ColorUse};
use super::barrier::{self, Access};
use super::memory::{Buffer, BufferDesc, Image, ImageDesc};
use super::Context;
use crate::util::error::Result;

/// Color format of headless targets: 8-bit linear RGBA, so shader output values
/// arrive in the PNG unchanged (value * 255, rounded).
pub const COLOR_FORMAT: vk::Format = vk::Format::R8G8B8A8_UNORM;
/// Depth format of headless targets.
pub const DEPTH_FORMAT: vk::Format = vk::Format::D32_SFLOAT;
/// Row alignment of the readback buffer, in bytes. Rows are read back with this
/// pitch (not tightly packed) so that the pitch handling is always exercised.
const ROW_ALIGN: u32 = 256;

/// Color and depth images plus a host-visible buffer to read the color back.
pub struct RenderTarget {
    /// The color attachment (`COLOR_FORMAT`).
    pub color: Image,
    /// The depth attachment (`DEPTH_FORMAT`).
    pub depth: Image,
    /// The outline surface ([`crate::passes::outline::SURFACE_FORMAT`]), made by the
    /// first outlined frame ([`Self::ensure_surface`]).
    pub surface: Option<Image>,
    readback: Buffer,
    row_pitch: u32,
}

impl RenderTarget {
    /// Creates a `width` x `height` target.
    pub fn new(ctx: &Context, width: u32, height: u32, name: &str) -> Result<Self> {
        let color = Image::new(
            ctx,
            &ImageDesc::new_2d(COLOR_FORMAT, width, height)
                .usage(vk::ImageUsageFlags::COLOR_ATTACHMENT | vk::ImageUsageFlags::TRANSFER_SRC),
            &format!("{name} color"),
        )?;
        let depth = match Image::new(
            ctx,
            &ImageDesc::new_2d(DEPTH_FORMAT, width, height)
                .usage(vk::ImageUsageFlags::DEPTH_STENCIL_ATTACHMENT),
            &format!("{name} depth"),
        ) {
            Ok(d) => d,
            Err(e) => {
                // SAFETY: no pending GPU work uses it (never submitted, or waited for).
                unsafe { color.destroy(ctx) };
                return Err(e);
            }
        };
        let row_pitch = (width * 4).div_ceil(ROW_ALIGN) * ROW_ALIGN;
        let readback = match Buffer::new(
            ctx,
            &BufferDesc::readback(u64::from(row_pitch) * u64::from(height)),
            &format!("{name} readback"),
        ) {
            Ok(b) => b,
            Err(e) => {
                // SAFETY: no pending GPU work uses it (never submitted, or waited for).
                unsafe { color.destroy(ctx) };
                // SAFETY: no pending GPU work uses it (never submitted, or waited for).
                unsafe { depth.destroy(ctx) };
                return Err(e);
            }
        };
        Ok(Self {
            color,
            depth,
            surface: None,
            readback,
            row_pitch,
        })
    }

    /// Width and height.
    pub fn extent(&self) -> vk::Extent2D {
        self.color.desc.extent
    }

    /// The color and depth attachments.
    pub fn attachments(&self) -> Attachments {
        Attachments::new(&self.color, &self.depth)
    }

    /// Makes the outline surface unless it exists: an image of the target's size in
    /// `format` (the outline pass's surface format), a color attachment that is also
    /// sampled.
    pub fn ensure_surface(&mut self, ctx: &Context, format: vk::Format, name: &str) -> Result<()> {
        if self.surface.is_none() {
            let extent = self.extent();
            let desc = ImageDesc::new_2d(format, extent.width, extent.height)
                .usage(vk::ImageUsageFlags::COLOR_ATTACHMENT | vk::ImageUsageFlags::SAMPLED);
            self.surface = Some(Image::new(ctx, &desc, name)?);
        }
        Ok(())
    }

    /// Transitions both images to attachment layouts (discarding their contents)
    /// and begins dynamic rendering, clearing color to `clear` and depth to 1.
    ///
    /// # Safety
    /// `cmd` must be recording outside a render pass; the target must not be in
    /// use by other pending work except earlier submissions that were waited for.
    pub unsafe fn begin_rendering(&self, ctx: &Context, cmd: vk::CommandBuffer, clear: [f32; 4]) {
        // SAFETY: guaranteed by the caller; earlier frames read the color image with
        // a transfer and wrote both as attachments, which `EARLIER_FRAMES` covers.
        unsafe {
            self.attachments().begin_rendering(
                ctx.device(),
                cmd,
                Attachments::EARLIER_FRAMES,
                clear,
            );
        }
    }

    /// Ends rendering and records the readback ([`Self::record_readback`]).
    ///
    /// # Safety
    /// `cmd` must be recording inside the rendering begun by [`Self::begin_rendering`].
    pub unsafe fn end_rendering_and_read_back(&self, ctx: &Context, cmd: vk::CommandBuffer) {
        // SAFETY: guaranteed by the caller.
        unsafe {
            ctx.device().cmd_end_rendering(cmd);
            self.record_readback(ctx, cmd);
        }
    }

    /// Records the copy of the color image into the readback buffer, with the
    /// barriers attachment write -> transfer read and transfer write -> host read.
    ///
    /// # Safety
    /// `cmd` must be recording outside a render pass, after rendering to the target
    /// was begun with [`Self::begin_rendering`] and ended.
    pub unsafe fn record_readback(&self, ctx: &Context, cmd: vk::CommandBuffer) {
        let device = ctx.device();
        // SAFETY: guaranteed by the caller; the readback buffer holds
        // `row_pitch * height` bytes.
        unsafe {
            attachment::color_transition(
                device,
                cmd,
                self.color.raw,
                ColorUse::Rendering,
                ColorUse::TransferSrc,
            );
            copy_color_to_host(
                device,
                cmd,
                self.color.raw,
                self.extent(),
                self.row_pitch / 4,
                self.readback.raw,
            );
        }
    }

    /// The color image of the last completed readback, row pitch removed.
    pub fn read_image(&self) -> Result<image::RgbaImage> {
        let bytes = self.readback.mapped()?;
        let extent = self.extent();
        let row = (extent.width * 4) as usize;
        let mut pixels = Vec::with_capacity(row * extent.height as usize);
        for y in 0..extent.height as usize {
            let start = y * self.row_pitch as usize;
            pixels.extend_from_slice(&bytes[start..start + row]);
        }
        Ok(
            image::RgbaImage::from_raw(extent.width, extent.height, pixels)
                .expect("buffer holds exactly width * height * 4 bytes"),
        )
    }

    /// Destroys the images and the buffer.
    ///
    /// # Safety
    /// No pending GPU work may use it.
    pub unsafe fn destroy(self, ctx: &Context) {
        // SAFETY: guaranteed by the caller.
        unsafe { self.color.destroy(ctx) };
        // SAFETY: guaranteed by the caller.
        unsafe { self.depth.destroy(ctx) };
        // SAFETY: guaranteed by the caller.
        unsafe { self.readback.destroy(ctx) };
        if let Some(surface) = self.surface {
            // SAFETY: guaranteed by the caller.
            unsafe { surface.destroy(ctx) };
        }
    }
}

/// Records the copy of a one-level color image in `TRANSFER_SRC_OPTIMAL` (see
/// [`ColorUse::TransferSrc`]) into a host-visible buffer, rows `row_length` texels
/// apart (0: tightly packed), and the barrier transfer write -> host read.
///
/// # Safety
/// `cmd` must be recording outside a render pass; `image` must have been
/// transitioned to [`ColorUse::TransferSrc`]; `buffer` must be large enough.
pub unsafe fn copy_color_to_host(
    device: &ash::Device,
    cmd: vk::CommandBuffer,
    image: vk::Image,
    extent: vk::Extent2D,
    row_length: u32,
    buffer: vk::Buffer,
) {
    let region = [vk::BufferImageCopy::default()
        .buffer_row_length(row_length)
        .image_subresource(vk::ImageSubresourceLayers {
            aspect_mask: vk::ImageAspectFlags::COLOR,
            mip_level: 0,
            base_array_layer: 0,
            layer_count: 1,
        })
        .image_extent(vk::Extent3D {
            width: extent.width,
            height: extent.height,
            depth: 1,
        })];
    // SAFETY: guaranteed by the caller.
    unsafe {
        device.cmd_copy_image_to_buffer(
            cmd,
            image,
            ColorUse::TransferSrc.layout(),
            buffer,
            &region,
        );
        barrier::memory_barrier(device, cmd, Access::TRANSFER_WRITE, Access::HOST_READ);
    }
}

/// A [`RenderTarget`] with its own submission and timer: renders one frame, reads
/// it back and reports the GPU time of the draw. The headless renderers use it.
pub struct Headless {
    /// The target.
    pub target: RenderTarget,
    /// Timestamps; region `draw_region` of [`Headless::run`] times the rendering.
    pub timer: super::GpuTimer,
    /// Fragment-shader invocation queries where the device counts them
    /// ([`super::DeviceInfo::precise_occlusion`]), reset with the timer before
    /// every frame; the draws inside the rendering bracket what they count.
    pub counter: Option<super::FragmentCounter>,
    submitter: super::Submitter,
}

impl Headless {
    /// A `width` x `height` target with a timer of `regions` regions and, where
    /// the device counts them, as many fragment-counter queries.
    pub fn new(ctx: &Context, width: u32, height: u32, regions: u32, name: &str) -> Result<Self> {
        let target = ctx.scoped(RenderTarget::new(ctx, width, height, name)?);
        let timer = ctx.scoped(super::GpuTimer::new(
            ctx,
            regions,
            &format!("{name} timer"),
        )?);
        let counter = if ctx.info().precise_occlusion {
            Some(ctx.scoped(super::FragmentCounter::new(
                ctx,
                regions,
                &format!("{name} fragment counter"),
            )?))
        } else {
            None
        };
        let submitter = super::Submitter::new(ctx, name)?;
        Ok(Self {
            target: super::Scoped::into_inner(target),
            timer: super::Scoped::into_inner(timer),
            counter: counter.map(super::Scoped::into_inner),
            submitter,
        })
    }

    /// Records `before` (outside rendering, e.g. compute passes), then the cleared
    /// (white) rendering with `inside` in it, timed as `draw_region`, then the
    /// readback; submits, waits, and returns the image and the draw's milliseconds.
    pub fn run(
        &self,
        ctx: &Context,
        draw_region: u32,
        before: impl FnOnce(vk::CommandBuffer) -> Result<()>,
        inside: impl FnOnce(vk::CommandBuffer) -> Result<()>,
    ) -> Result<(image::RgbaImage, f64)> {
        let (image, ms, _) = self.record_and_run(
            ctx,
            self.target.attachments(),
            draw_region,
            before,
            inside,
            None::<(u32, fn(vk::CommandBuffer) -> Result<()>)>,
        )?;
        Ok((image, ms))
    }

    /// [`Self::run`] for an outlined hatching: the rendering has the outline
    /// surface ([`RenderTarget::ensure_surface`] first) as its second color
    /// attachment, and after
    /// it `outline` records the outline pass in the outline rendering
    /// ([`Attachments::begin_outline_rendering`]), timed as `outline_region`.
    /// Returns the image and the milliseconds of the draw and of the outline.
    pub fn run_outlined(
        &self,
        ctx: &Context,
        draw_region: u32,
        outline_region: u32,
        before: impl FnOnce(vk::CommandBuffer) -> Result<()>,
        inside: impl FnOnce(vk::CommandBuffer) -> Result<()>,
        outline: impl FnOnce(vk::CommandBuffer, vk::ImageView) -> Result<()>,
    ) -> Result<(image::RgbaImage, f64, f64)> {
        let Some(surface) = &self.target.surface else {
            return Err(crate::util::error::Error::invalid(
                "headless target",
                "an outlined frame needs the surface (ensure_surface)",
            ));
        };
        let view = surface.view;
        let attachments = self.target.attachments().with_surface(surface);
        let (image, ms, outline_ms) = self.record_and_run(
            ctx,
            attachments,
            draw_region,
            before,
            inside,
            Some((outline_region, |cmd| outline(cmd, view))),
        )?;
        Ok((image, ms, outline_ms.unwrap_or(0.0)))
    }

    fn record_and_run(
        &self,
        ctx: &Context,
        attachments: Attachments,
        draw_region: u32,
        before: impl FnOnce(vk::CommandBuffer) -> Result<()>,
        inside: impl FnOnce(vk::CommandBuffer) -> Result<()>,
        outline: Option<(u32, impl FnOnce(vk::CommandBuffer) -> Result<()>)>,
    ) -> Result<(image::RgbaImage, f64, Option<f64>)> {
        let (timer, target) = (&self.timer, &self.target);
        let outline_region = outline.as_ref().map(|(r, _)| *r);
        self.submitter.run(ctx, |cmd| {
            let device = ctx.device();
            // SAFETY: `cmd` is recording; the target is idle (every run waits); the
            // readback orders the attachment writes before the host reads them.
            unsafe {
                timer.reset(device, cmd);
                if let Some(counter) = &self.counter {
                    counter.reset(device, cmd);
                }
                before(cmd)?;
                timer.begin(device, cmd, draw_region);
                attachments.begin_rendering(device, cmd, Attachments::EARLIER_FRAMES, [1.0; 4]);
                // The rendering ends before an error leaves: the command buffer
                // is ended either way.
                let drawn = inside(cmd);
                device.cmd_end_rendering(cmd);
                drawn?;
                timer.end(device, cmd, draw_region);
                if let Some((region, outline)) = outline {
                    timer.begin(device, cmd, region);
                    attachments.begin_outline_rendering(device, cmd);
                    let drawn = outline(cmd);
                    device.cmd_end_rendering(cmd);
                    drawn?;
                    timer.end(device, cmd, region);
                }
                target.record_readback(ctx, cmd);
            }
            Ok(())
        })?;
        let outline_ms = match outline_region {
            Some(r) => Some(self.timer.read_ms(ctx, r, 1)?[0]),
            None => None,
        };
        Ok((
            self.target.read_image()?,
            self.timer.read_ms(ctx, draw_region, 1)?[0],
            outline_ms,
        ))
    }

    /// Destroys the target, timer and submission objects.
    pub fn destroy(self, ctx: &Context) {
        self.submitter.destroy(ctx);
        // SAFETY: no pending GPU work uses it (never submitted, or waited for).
        unsafe { self.timer.destroy(ctx) };
        if let Some(counter) = self.counter {
            // SAFETY: as above.
            unsafe { counter.destroy(ctx) };
        }
        // SAFETY: no pending GPU work uses it (never submitted, or waited for).
        unsafe { self.target.destroy(ctx) };
    }
}

super::scoped::impl_destroy!(Headless);
