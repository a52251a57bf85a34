//! The layout transitions of a frame's attachments, written once: into dynamic
//! rendering, and out of it to a copy or to presentation.
//!
//! [`Attachments::begin_rendering`] discards the color and depth images' contents,
//! transitions them to the attachment layouts and begins dynamic rendering;
//! [`Attachments::end_rendering`] ends it and hands the color image to its next
//! [`ColorUse`]; [`color_transition`] moves it on from there (after a readback, to
//! presentation). The headless target, the viewer's swapchain and a host engine all
//! use them.

use ash::vk;

use super::barrier::{self, Access};
use super::memory::Image;

/// What a color attachment's image is used for: a layout and the access made in it.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ColorUse {
    /// Rendered to: `COLOR_ATTACHMENT_OPTIMAL`, attachment reads and writes.
    Rendering,
    /// Copied from: `TRANSFER_SRC_OPTIMAL`, transfer reads.
    TransferSrc,
    /// Handed to the presentation engine: `PRESENT_SRC_KHR`, no access (the
    /// present waits for a semaphore signalled after the submission).
    Present,
}

impl ColorUse {
    /// The image layout of this use.
    pub const fn layout(self) -> vk::ImageLayout {
        match self {
            ColorUse::Rendering => vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL,
            ColorUse::TransferSrc => vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
            ColorUse::Present => vk::ImageLayout::PRESENT_SRC_KHR,
        }
    }

    /// The stages and accesses of this use.
    pub const fn access(self) -> Access {
        match self {
            ColorUse::Rendering => Access::COLOR_ATTACHMENT,
            ColorUse::TransferSrc => Access::TRANSFER_READ,
            ColorUse::Present => Access::NONE,
        }
    }
}

/// The color and depth images of one dynamic rendering, as raw handles: one mip
/// level and one layer each, the depth format without stencil (like
/// [`super::target::DEPTH_FORMAT`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Attachments {
    /// The color image.
    pub color: vk::Image,
    /// Its view.
    pub color_view: vk::ImageView,
    /// The depth image.
    pub depth: vk::Image,
    /// Its view.
    pub depth_view: vk::ImageView,
    /// The size of both.
    pub extent: vk::Extent2D,
    /// The outline surface ([`crate::passes::outline::SURFACE_FORMAT`]), image and view:
    /// the second color attachment of an outlined hatching (`None`: one color
    /// attachment).
    pub surface: Option<(vk::Image, vk::ImageView)>,
}

impl Attachments {
    /// The last accesses of earlier frames to attachments that are rendered to,
    /// read back and presented frame after frame: what the transitions into a new
    /// frame's rendering wait for.
    pub const EARLIER_FRAMES: Access = Access {
        stage: vk::PipelineStageFlags2::from_raw(
            vk::PipelineStageFlags2::ALL_TRANSFER.as_raw()
                | vk::PipelineStageFlags2::FRAGMENT_SHADER.as_raw()
                | vk::PipelineStageFlags2::COLOR_ATTACHMENT_OUTPUT.as_raw()
                | vk::PipelineStageFlags2::LATE_FRAGMENT_TESTS.as_raw(),
        ),
        access: vk::AccessFlags2::from_raw(
            vk::AccessFlags2::COLOR_ATTACHMENT_WRITE.as_raw()
                | vk::AccessFlags2::DEPTH_STENCIL_ATTACHMENT_WRITE.as_raw(),
        ),
    };

    /// The attachments of two images of the same size.
    pub fn new(color: &Image, depth: &Image) -> Self {
        Self {
            color: color.raw,
            color_view: color.view,
            depth: depth.raw,
            depth_view: depth.view,
            extent: color.desc.extent,
            surface: None,
        }
    }

    /// The same attachments with `surface` (of the same size) as the second color
    /// attachment, for an outlined hatching.
    pub fn with_surface(self, surface: &Image) -> Self {
        Self {
            surface: Some((surface.raw, surface.view)),
            ..self
        }
    }

    /// Records the transitions of both images (and the surface) from `UNDEFINED`
    /// (their contents are discarded) to `COLOR_ATTACHMENT_OPTIMAL` and
    /// `DEPTH_ATTACHMENT_OPTIMAL`, after `prior`, and begins dynamic rendering: color
    /// cleared to `clear` and stored, depth cleared to 1 and not stored, the surface
    /// cleared to 0 (the background) and stored, viewport and scissor the whole
    /// extent.
    ///
    /// `prior` is the last access of earlier work to the images:
    /// [`Access::NONE`] for images never used, [`Self::EARLIER_FRAMES`] for images
    /// reused frame after frame.
    ///
    /// # Safety
    /// `cmd` must be a command buffer of `device` recording outside a render pass;
    /// the handles must be live images and views of `device` of `extent`, with the
    /// attachment usages; work on them other than `prior` must be complete.
    pub unsafe fn begin_rendering(
        &self,
        device: &ash::Device,
        cmd: vk::CommandBuffer,
        prior: Access,
        clear: [f32; 4],
    ) {
        // SAFETY: guaranteed by the caller; the ranges cover the one level and layer.
        unsafe {
            barrier::image_barrier(
                device,
                cmd,
                self.color,
                range(vk::ImageAspectFlags::COLOR),
                prior,
                vk::ImageLayout::UNDEFINED,
                ColorUse::Rendering.access(),
                ColorUse::Rendering.layout(),
            );
            barrier::image_barrier(
                device,
                cmd,
                self.depth,
                range(vk::ImageAspectFlags::DEPTH),
                prior,
                vk::ImageLayout::UNDEFINED,
                Access::DEPTH_ATTACHMENT,
                vk::ImageLayout::DEPTH_ATTACHMENT_OPTIMAL,
            );
            if let Some((surface, _)) = self.surface {
                barrier::image_barrier(
                    device,
                    cmd,
                    surface,
                    range(vk::ImageAspectFlags::COLOR),
                    prior,
                    vk::ImageLayout::UNDEFINED,
                    ColorUse::Rendering.access(),
                    ColorUse::Rendering.layout(),
                );
            }
        }
        // SAFETY: guaranteed by the caller; the images are in the attachment layouts
        // after the barriers above.
        unsafe { self.begin_rendering_in_layout(device, cmd, clear) }
    }

    /// [`Self::begin_rendering`] without the transitions, for a host that places its
    /// own barriers: the images must already be in `COLOR_ATTACHMENT_OPTIMAL` and
    /// `DEPTH_ATTACHMENT_OPTIMAL` (the surface, if any, in `COLOR_ATTACHMENT_OPTIMAL`).
    ///
    /// # Safety
    /// As [`Self::begin_rendering`], with the images in those layouts and earlier
    /// work on them ordered before this by the caller.
    pub unsafe fn begin_rendering_in_layout(
        &self,
        device: &ash::Device,
        cmd: vk::CommandBuffer,
        clear: [f32; 4],
    ) {
        let attachment = |view, clear| {
            vk::RenderingAttachmentInfo::default()
                .image_view(view)
                .image_layout(ColorUse::Rendering.layout())
                .load_op(vk::AttachmentLoadOp::CLEAR)
                .store_op(vk::AttachmentStoreOp::STORE)
                .clear_value(vk::ClearValue {
                    color: vk::ClearColorValue { float32: clear },
                })
        };
        let color = [
            attachment(self.color_view, clear),
            attachment(
                self.surface.map_or(vk::ImageView::null(), |(_, v)| v),
                [0.0; 4],
            ),
        ];
        let color = &color[..if self.surface.is_some() { 2 } else { 1 }];
        let depth = vk::RenderingAttachmentInfo::default()
            .image_view(self.depth_view)
            .image_layout(vk::ImageLayout::DEPTH_ATTACHMENT_OPTIMAL)
            .load_op(vk::AttachmentLoadOp::CLEAR)
            .store_op(vk::AttachmentStoreOp::DONT_CARE)
            .clear_value(vk::ClearValue {
                depth_stencil: vk::ClearDepthStencilValue {
                    depth: 1.0,
                    stencil: 0,
                },
            });
        let area = vk::Rect2D {
            offset: vk::Offset2D::default(),
            extent: self.extent,
        };
        let info = vk::RenderingInfo::default()
            .render_area(area)
            .layer_count(1)
            .color_attachments(color)
            .depth_attachment(&depth);
        // SAFETY: guaranteed by the caller; the images are in the layouts named in
        // `info`.
        unsafe {
            device.cmd_begin_rendering(cmd, &info);
            self.set_viewport(device, cmd);
        }
    }

    /// Records the barriers from the hatching's rendering (ended) to the outline
    /// pass's: the surface from attachment writes to fragment-shader sampled reads
    /// in `SHADER_READ_ONLY_OPTIMAL`, the color image's attachment writes before the
    /// outline's blending; then begins the outline rendering
    /// ([`Self::begin_outline_rendering_in_layout`]).
    ///
    /// # Safety
    /// `cmd` must be recording outside a render pass, after the rendering begun by
    /// [`Self::begin_rendering`] on these attachments (with a surface) ended.
    pub unsafe fn begin_outline_rendering(&self, device: &ash::Device, cmd: vk::CommandBuffer) {
        // SAFETY: guaranteed by the caller.
        unsafe {
            if let Some((surface, _)) = self.surface {
                barrier::image_barrier(
                    device,
                    cmd,
                    surface,
                    range(vk::ImageAspectFlags::COLOR),
                    ColorUse::Rendering.access(),
                    ColorUse::Rendering.layout(),
                    Access::FRAGMENT_SAMPLED,
                    vk::ImageLayout::SHADER_READ_ONLY_OPTIMAL,
                );
            }
            color_transition(
                device,
                cmd,
                self.color,
                ColorUse::Rendering,
                ColorUse::Rendering,
            );
            self.begin_outline_rendering_in_layout(device, cmd);
        }
    }

    /// Begins the outline pass's dynamic rendering: the color image alone, loaded
    /// and stored, viewport and scissor the whole extent. For a host that places its
    /// own barriers (from [`crate::passes::outline::OutlinePass::interface`]).
    ///
    /// # Safety
    /// `cmd` must be recording outside a render pass; the color image must be in
    /// `COLOR_ATTACHMENT_OPTIMAL` with earlier writes ordered before this.
    pub unsafe fn begin_outline_rendering_in_layout(
        &self,
        device: &ash::Device,
        cmd: vk::CommandBuffer,
    ) {
        let color = [vk::RenderingAttachmentInfo::default()
            .image_view(self.color_view)
            .image_layout(ColorUse::Rendering.layout())
            .load_op(vk::AttachmentLoadOp::LOAD)
            .store_op(vk::AttachmentStoreOp::STORE)];
        let info = vk::RenderingInfo::default()
            .render_area(self.area())
            .layer_count(1)
            .color_attachments(&color);
        // SAFETY: guaranteed by the caller.
        unsafe {
            device.cmd_begin_rendering(cmd, &info);
            self.set_viewport(device, cmd);
        }
    }

    fn area(&self) -> vk::Rect2D {
        vk::Rect2D {
            offset: vk::Offset2D::default(),
            extent: self.extent,
        }
    }

    /// Sets the viewport and scissor to the whole extent.
    ///
    /// # Safety
    /// `cmd` must be recording.
    unsafe fn set_viewport(&self, device: &ash::Device, cmd: vk::CommandBuffer) {
        let area = self.area();
        let viewport = [vk::Viewport {
            x: 0.0,
            y: 0.0,
            width: self.extent.width as f32,
            height: self.extent.height as f32,
            min_depth: 0.0,
            max_depth: 1.0,
        }];
        // SAFETY: guaranteed by the caller.
        unsafe {
            device.cmd_set_viewport(cmd, 0, &viewport);
            device.cmd_set_scissor(cmd, 0, &[area]);
        }
    }

    /// Ends the rendering begun by [`Self::begin_rendering`] and transitions the
    /// color image to `next` (the depth image is left as it is: its contents were
    /// not stored).
    ///
    /// # Safety
    /// `cmd` must be recording inside the rendering begun by
    /// [`Self::begin_rendering`] on these attachments.
    pub unsafe fn end_rendering(
        &self,
        device: &ash::Device,
        cmd: vk::CommandBuffer,
        next: ColorUse,
    ) {
        // SAFETY: guaranteed by the caller.
        unsafe {
            device.cmd_end_rendering(cmd);
            color_transition(device, cmd, self.color, ColorUse::Rendering, next);
        }
    }
}

/// Records the barrier that hands a one-level, one-layer color image from the use
/// `from` (its layout and last access) to `to`.
///
/// # Safety
/// `cmd` must be a command buffer of `device` recording outside a render pass;
/// `image` must be a live image of `device` in the layout of `from`.
pub unsafe fn color_transition(
    device: &ash::Device,
    cmd: vk::CommandBuffer,
    image: vk::Image,
    from: ColorUse,
    to: ColorUse,
) {
    // SAFETY: guaranteed by the caller; the range covers the one level and layer.
    unsafe {
        barrier::image_barrier(
            device,
            cmd,
            image,
            range(vk::ImageAspectFlags::COLOR),
            from.access(),
            from.layout(),
            to.access(),
            to.layout(),
        );
    }
}

/// The first mip level and layer of an image, for `aspect`.
fn range(aspect: vk::ImageAspectFlags) -> vk::ImageSubresourceRange {
    vk::ImageSubresourceRange {
        aspect_mask: aspect,
        base_mip_level: 0,
        level_count: 1,
        base_array_layer: 0,
        layer_count: 1,
    }
}
