//! Presenting to a window (feature `window`): the surface, the swapchain, which is
//! recreated whenever it no longer matches the window, and the frame loop around
//! them: wait, acquire, record, submit, present.
//!
//! One frame is in flight at a time. The frame's sync objects are a fence (the
//! submission is done), one semaphore signalled by the acquire and waited by the
//! submission, and one semaphore per swapchain image, signalled by the submission
//! and waited by the present (per image, because the presentation engine may still
//! wait on an earlier frame's one).
//!
//! The window is anything with raw window handles (X11 through Xlib or XCB, or
//! Wayland); the viewer passes its winit window.

use std::ffi::CStr;

use ash::vk;
use raw_window_handle::{HasDisplayHandle, HasWindowHandle, RawDisplayHandle, RawWindowHandle};

use super::attachment::Attachments;
use super::memory::{Image, ImageDesc};
use super::target::DEPTH_FORMAT;
use super::Context;
use crate::util::error::{Error, Result, VkResultExt};

/// The images a frame renders to, given to the recording of
/// [`Swapchain::present_frame`].
///
/// The submission waits for the swapchain image at
/// `COLOR_ATTACHMENT_OUTPUT`: the first barrier on it must include that stage in its
/// source scope ([`Attachments::EARLIER_FRAMES`] does). The recording must leave the
/// image in [`ColorUse::Present`](super::ColorUse::Present).
#[derive(Clone, Copy, Debug)]
pub struct SwapchainFrame {
    /// The swapchain image (color) and the swapchain's depth image
    /// ([`DEPTH_FORMAT`]), both of the swapchain's extent.
    pub attachments: Attachments,
    /// The swapchain image's format.
    pub format: vk::Format,
}

/// A window's surface, its swapchain and the objects of the frame loop.
pub struct Swapchain {
    surface_loader: ash::khr::surface::Instance,
    surface: vk::SurfaceKHR,
    loader: ash::khr::swapchain::Device,
    /// `None` until the first frame, after the window changed, and while the
    /// window has no area.
    images: Option<Images>,
    /// The window changed: recreate the swapchain before the next frame.
    stale: bool,
    pool: vk::CommandPool,
    cmd: vk::CommandBuffer,
    /// Signalled when the last submitted frame is done.
    fence: vk::Fence,
    /// A submission signals `fence` that nobody has waited for yet.
    pending: bool,
    name: String,
}

/// The swapchain proper and what is recreated with it.
struct Images {
    raw: vk::SwapchainKHR,
    format: vk::Format,
    extent: vk::Extent2D,
    images: Vec<vk::Image>,
    views: Vec<vk::ImageView>,
    /// Signalled by the acquire, waited by the frame's submission.
    acquired: vk::Semaphore,
    /// One per image: signalled by the submission, waited by the present.
    rendered: Vec<vk::Semaphore>,
    depth: Image,
}

impl Images {
    /// Destroys what was created (null handles are skipped by Vulkan).
    fn destroy(self, ctx: &Context, loader: &ash::khr::swapchain::Device) {
        let device = ctx.device();
        // SAFETY: the caller waited for the device to be idle; every object is
        // destroyed once, the swapchain after the views of its images.
        unsafe {
            for &v in &self.views {
                device.destroy_image_view(v, None);
            }
            for &s in &self.rendered {
                device.destroy_semaphore(s, None);
            }
            device.destroy_semaphore(self.acquired, None);
            loader.destroy_swapchain(self.raw, None);
        }
        // SAFETY: no pending GPU work uses it (never submitted, or waited for).
        unsafe { self.depth.destroy(ctx) };
    }
}

impl Swapchain {
    /// The surface extensions of the window systems a swapchain can present to:
    /// give them to [`ContextDesc::optional_instance_extensions`](super::ContextDesc::optional_instance_extensions).
    pub const INSTANCE_EXTENSIONS: [&'static CStr; 4] = [
        ash::khr::surface::NAME,
        ash::khr::xlib_surface::NAME,
        ash::khr::xcb_surface::NAME,
        ash::khr::wayland_surface::NAME,
    ];
    /// The device extensions a swapchain needs: give them to
    /// [`ContextDesc::device_extensions`](super::ContextDesc::device_extensions).
    pub const DEVICE_EXTENSIONS: [&'static CStr; 1] = [ash::khr::swapchain::NAME];

    /// Creates the surface of `window` and the frame's command buffer and fence;
    /// the swapchain itself is made by the first [`Self::present_frame`]. Fails with
    /// [`Error::Window`] if the window system is not supported, the loader lacks its
    /// surface extension or the context's queue cannot present to the window.
    ///
    /// # Safety
    /// `window` must outlive the swapchain (destroy it first). `ctx` must be an
    /// owning context created with [`Self::INSTANCE_EXTENSIONS`] as optional
    /// instance extensions and [`Self::DEVICE_EXTENSIONS`] as device extensions.
    pub unsafe fn new(
        ctx: &Context,
        window: &(impl HasDisplayHandle + HasWindowHandle),
        name: &str,
    ) -> Result<Self> {
        let entry = ctx.entry().ok_or_else(|| {
            Error::Window("surfaces need an owning context (Context::new)".into())
        })?;
        // SAFETY: the caller keeps the window alive longer than the surface.
        let surface = unsafe { create_surface(ctx, entry, window) }?;
        let surface_loader = ash::khr::surface::Instance::new(entry, ctx.instance());
        let device = ctx.device();
        let destroy_surface = || {
            // SAFETY: nothing else uses the surface yet.
            unsafe { surface_loader.destroy_surface(surface, None) };
        };
        // SAFETY: live physical device, queue family and surface.
        let supported = unsafe {
            surface_loader.get_physical_device_surface_support(
                ctx.physical_device(),
                ctx.queue_family(),
                surface,
            )
        }
        .vk("vkGetPhysicalDeviceSurfaceSupportKHR");
        match supported {
            Ok(true) => {}
            Ok(false) => {
                destroy_surface();
                return Err(Error::Window(
                    "the device's queue cannot present to this window".into(),
                ));
            }
            Err(e) => {
                destroy_surface();
                return Err(e);
            }
        }
        let pool_info = vk::CommandPoolCreateInfo::default()
            .queue_family_index(ctx.queue_family())
            .flags(vk::CommandPoolCreateFlags::RESET_COMMAND_BUFFER);
        // SAFETY: valid create infos; the objects are destroyed in `destroy`, or
        // here when a later one fails (destroying the pool frees its buffer).
        let created = unsafe {
            device
                .create_command_pool(&pool_info, None)
                .vk("vkCreateCommandPool")
                .and_then(|pool| {
                    let alloc = vk::CommandBufferAllocateInfo::default()
                        .command_pool(pool)
                        .level(vk::CommandBufferLevel::PRIMARY)
                        .command_buffer_count(1);
                    let rest = device
                        .allocate_command_buffers(&alloc)
                        .vk("vkAllocateCommandBuffers")
                        .and_then(|cmds| {
                            device
                                .create_fence(&vk::FenceCreateInfo::default(), None)
                                .vk("vkCreateFence")
                                .map(|fence| (cmds[0], fence))
                        });
                    if rest.is_err() {
                        device.destroy_command_pool(pool, None);
                    }
                    rest.map(|(cmd, fence)| (pool, cmd, fence))
                })
        };
        let (pool, cmd, fence) = match created {
            Ok(objects) => objects,
            Err(e) => {
                destroy_surface();
                return Err(e);
            }
        };
        ctx.debug().name(pool, &format!("{name} pool"));
        ctx.debug().name(cmd, &format!("{name} commands"));
        ctx.debug().name(fence, &format!("{name} fence"));
        Ok(Self {
            surface_loader,
            surface,
            loader: ash::khr::swapchain::Device::new(ctx.instance(), device),
            images: None,
            stale: false,
            pool,
            cmd,
            fence,
            pending: false,
            name: name.to_owned(),
        })
    }

    /// Notes that the window changed (its size, say): the swapchain is recreated
    /// before the next frame.
    pub fn resized(&mut self) {
        self.stale = true;
    }

    /// Waits until the last submitted frame is done on the GPU, so that its results
    /// (timestamps, a readback) can be read.
    pub fn wait(&mut self, ctx: &Context) -> Result<()> {
        if self.pending {
            let device = ctx.device();
            // SAFETY: the fence belongs to this device and was submitted; it is reset
            // only once its submission is complete.
            unsafe {
                device
                    .wait_for_fences(&[self.fence], true, u64::MAX)
                    .vk("vkWaitForFences")?;
                device.reset_fences(&[self.fence]).vk("vkResetFences")?;
            }
            self.pending = false;
        }
        Ok(())
    }

    /// Renders and presents one frame: waits for the previous frame, (re)creates
    /// the swapchain if needed for a window of `window_size` pixels, acquires an
    /// image, records `record` into the frame's command buffer, submits it and
    /// presents the image. Does not wait for the frame: see [`Self::wait`].
    ///
    /// `Ok(None)`, without calling `record`: nothing can be shown now (the window
    /// has no area, or the swapchain was out of date and is recreated on the next
    /// call). If `record` fails, the frame is dropped and the swapchain recreated
    /// on the next call. A swapchain that has become suboptimal is presented, then
    /// recreated. When it fails, nothing of the frame runs on the GPU any more, so
    /// what `record` returned may be destroyed.
    pub fn present_frame<T>(
        &mut self,
        ctx: &Context,
        window_size: vk::Extent2D,
        record: impl FnOnce(vk::CommandBuffer, &SwapchainFrame) -> Result<T>,
    ) -> Result<Option<T>> {
        self.wait(ctx)?;
        if self.stale {
            // The presentation engine may still use the old images' semaphores.
            ctx.wait_idle()?;
            if let Some(images) = self.images.take() {
                images.destroy(ctx, &self.loader);
            }
            self.stale = false;
        }
        if self.images.is_none() {
            self.images = self.create_images(ctx, window_size)?;
        }
        let Some(images) = &self.images else {
            return Ok(None);
        };
        // SAFETY: live swapchain; `acquired` is unsignaled: the submission that
        // waited for its last signal is complete (`wait` above), and a frame that
        // acquired without submitting made the swapchain stale, which recreated it.
        let acquired = unsafe {
            self.loader
                .acquire_next_image(images.raw, u64::MAX, images.acquired, vk::Fence::null())
        };
        let (index, suboptimal) = match acquired {
            Ok(acquired) => acquired,
            Err(vk::Result::ERROR_OUT_OF_DATE_KHR) => {
                self.stale = true;
                return Ok(None);
            }
            Err(result) => {
                return Err(Error::Vk {
                    call: "vkAcquireNextImageKHR",
                    result,
                })
            }
        };
        let i = index as usize;
        let frame = SwapchainFrame {
            attachments: Attachments {
                surface: None,
                color: images.images[i],
                color_view: images.views[i],
                depth: images.depth.raw,
                depth_view: images.depth.view,
                extent: images.extent,
            },
            format: images.format,
        };
        let (acquired, rendered, raw) = (images.acquired, images.rendered[i], images.raw);
        let device = ctx.device();
        let value = self.record(ctx, &frame, record);
        let value = match value {
            Ok(v) => v,
            Err(e) => {
                // The acquired image stays acquired and `acquired` signalled: only a
                // new swapchain starts clean.
                self.stale = true;
                return Err(e);
            }
        };
        let waits = [vk::SemaphoreSubmitInfo::default()
            .semaphore(acquired)
            .stage_mask(vk::PipelineStageFlags2::COLOR_ATTACHMENT_OUTPUT)];
        let signals = [vk::SemaphoreSubmitInfo::default()
            .semaphore(rendered)
            .stage_mask(vk::PipelineStageFlags2::ALL_COMMANDS)];
        let cmds = [vk::CommandBufferSubmitInfo::default().command_buffer(self.cmd)];
        let submit = [vk::SubmitInfo2::default()
            .wait_semaphore_infos(&waits)
            .command_buffer_infos(&cmds)
            .signal_semaphore_infos(&signals)];
        // SAFETY: the command buffer is executable, the fence unsignaled (reset by
        // `wait`), the semaphores live; the queue is used from this thread only.
        let submitted =
            unsafe { device.queue_submit2(ctx.queue(), &submit, self.fence) }.vk("vkQueueSubmit2");
        if let Err(e) = submitted {
            self.stale = true;
            return Err(e);
        }
        self.pending = true;
        let (swapchains, indices, wait) = ([raw], [index], [rendered]);
        let info = vk::PresentInfoKHR::default()
            .wait_semaphores(&wait)
            .swapchains(&swapchains)
            .image_indices(&indices);
        // SAFETY: the image was acquired and its rendering submitted, signalling
        // `rendered`.
        let presented = unsafe { self.loader.queue_present(ctx.queue(), &info) };
        match presented {
            Ok(false) if !suboptimal => {}
            Ok(_) | Err(vk::Result::ERROR_OUT_OF_DATE_KHR) => self.stale = true,
            Err(result) => {
                // Let the caller drop what the frame uses.
                self.wait(ctx)?;
                return Err(Error::Vk {
                    call: "vkQueuePresentKHR",
                    result,
                });
            }
        }
        Ok(Some(value))
    }

    /// Records `record` into the frame's command buffer, begun and ended here.
    fn record<T>(
        &self,
        ctx: &Context,
        frame: &SwapchainFrame,
        record: impl FnOnce(vk::CommandBuffer, &SwapchainFrame) -> Result<T>,
    ) -> Result<T> {
        // SAFETY: the command buffer is not pending (`wait` saw its submission
        // complete); its pool allows resets.
        unsafe {
            super::commands::record_one_time(ctx.device(), self.cmd, |cmd| record(cmd, frame))
        }
    }

    /// Creates the swapchain for a window of `window_size`, its views, semaphores
    /// and depth image; `None` if the window has no area.
    fn create_images(&self, ctx: &Context, window_size: vk::Extent2D) -> Result<Option<Images>> {
        let pd = ctx.physical_device();
        // SAFETY: live physical device and surface.
        let (caps, formats) = unsafe {
            (
                self.surface_loader
                    .get_physical_device_surface_capabilities(pd, self.surface)
                    .vk("vkGetPhysicalDeviceSurfaceCapabilitiesKHR")?,
                self.surface_loader
                    .get_physical_device_surface_formats(pd, self.surface)
                    .vk("vkGetPhysicalDeviceSurfaceFormatsKHR")?,
            )
        };
        let format = formats
            .iter()
            .find(|f| {
                matches!(
                    f.format,
                    vk::Format::B8G8R8A8_UNORM | vk::Format::R8G8B8A8_UNORM
                )
            })
            .or(formats.first())
            .ok_or_else(|| Error::Window("the surface offers no format".into()))?;
        // `u32::MAX`: the surface takes the swapchain's size.
        let extent = if caps.current_extent.width != u32::MAX {
            caps.current_extent
        } else {
            vk::Extent2D {
                width: window_size
                    .width
                    .clamp(caps.min_image_extent.width, caps.max_image_extent.width),
                height: window_size
                    .height
                    .clamp(caps.min_image_extent.height, caps.max_image_extent.height),
            }
        };
        if extent.width == 0 || extent.height == 0 {
            return Ok(None);
        }
        let count = match caps.max_image_count {
            0 => caps.min_image_count + 1,
            max => (caps.min_image_count + 1).min(max),
        };
        let composite_alpha = [
            vk::CompositeAlphaFlagsKHR::OPAQUE,
            vk::CompositeAlphaFlagsKHR::INHERIT,
            vk::CompositeAlphaFlagsKHR::PRE_MULTIPLIED,
            vk::CompositeAlphaFlagsKHR::POST_MULTIPLIED,
        ]
        .into_iter()
        .find(|&a| caps.supported_composite_alpha.contains(a))
        .unwrap_or(vk::CompositeAlphaFlagsKHR::OPAQUE);
        let info = vk::SwapchainCreateInfoKHR::default()
            .surface(self.surface)
            .min_image_count(count)
            .image_format(format.format)
            .image_color_space(format.color_space)
            .image_extent(extent)
            .image_array_layers(1)
            .image_usage(vk::ImageUsageFlags::COLOR_ATTACHMENT | vk::ImageUsageFlags::TRANSFER_SRC)
            .image_sharing_mode(vk::SharingMode::EXCLUSIVE)
            .pre_transform(caps.current_transform)
            .composite_alpha(composite_alpha)
            .present_mode(vk::PresentModeKHR::FIFO)
            .clipped(true);
        let depth = Image::new(
            ctx,
            &ImageDesc::new_2d(DEPTH_FORMAT, extent.width, extent.height)
                .usage(vk::ImageUsageFlags::DEPTH_STENCIL_ATTACHMENT),
            &format!("{} depth", self.name),
        )?;
        let mut images = Images {
            raw: vk::SwapchainKHR::null(),
            format: format.format,
            extent,
            images: Vec::new(),
            views: Vec::new(),
            acquired: vk::Semaphore::null(),
            rendered: Vec::new(),
            depth,
        };
        match self.fill(ctx, &info, &mut images) {
            Ok(()) => Ok(Some(images)),
            Err(e) => {
                images.destroy(ctx, &self.loader);
                Err(e)
            }
        }
    }

    /// Creates the swapchain of `info` and the objects per image into `images`.
    fn fill(
        &self,
        ctx: &Context,
        info: &vk::SwapchainCreateInfoKHR<'_>,
        images: &mut Images,
    ) -> Result<()> {
        let device = ctx.device();
        let semaphore = || {
            // SAFETY: a valid create info; the caller destroys the semaphore.
            unsafe { device.create_semaphore(&vk::SemaphoreCreateInfo::default(), None) }
                .vk("vkCreateSemaphore")
        };
        // SAFETY: a valid create info for a live surface that has no other
        // swapchain; the caller destroys the swapchain.
        images.raw =
            unsafe { self.loader.create_swapchain(info, None) }.vk("vkCreateSwapchainKHR")?;
        // SAFETY: a live swapchain.
        images.images = unsafe { self.loader.get_swapchain_images(images.raw) }
            .vk("vkGetSwapchainImagesKHR")?;
        images.acquired = semaphore()?;
        let name = &self.name;
        ctx.debug().name(images.raw, &format!("{name} swapchain"));
        ctx.debug()
            .name(images.acquired, &format!("{name} acquired"));
        for (i, &image) in images.images.iter().enumerate() {
            let view_info = vk::ImageViewCreateInfo::default()
                .image(image)
                .view_type(vk::ImageViewType::TYPE_2D)
                .format(images.format)
                .subresource_range(vk::ImageSubresourceRange {
                    aspect_mask: vk::ImageAspectFlags::COLOR,
                    base_mip_level: 0,
                    level_count: 1,
                    base_array_layer: 0,
                    layer_count: 1,
                });
            // SAFETY: a valid create info for an image of the swapchain; the caller
            // destroys the view.
            let view =
                unsafe { device.create_image_view(&view_info, None) }.vk("vkCreateImageView")?;
            images.views.push(view);
            images.rendered.push(semaphore()?);
            ctx.debug().name(image, &format!("{name} image {i}"));
            ctx.debug().name(view, &format!("{name} image {i}"));
            ctx.debug()
                .name(images.rendered[i], &format!("{name} rendered {i}"));
        }
        Ok(())
    }

    /// Waits for the device to be idle and destroys everything but the window.
    pub fn destroy(mut self, ctx: &Context) {
        let _ = ctx.wait_idle();
        if let Some(images) = self.images.take() {
            images.destroy(ctx, &self.loader);
        }
        let device = ctx.device();
        // SAFETY: the device is idle; each object is destroyed once, the surface
        // after the swapchain made from it.
        unsafe {
            device.destroy_fence(self.fence, None);
            device.destroy_command_pool(self.pool, None);
            self.surface_loader.destroy_surface(self.surface, None);
        }
    }
}

/// Creates a surface for `window` on the context's instance.
///
/// # Safety
/// `window` must outlive the surface.
unsafe fn create_surface(
    ctx: &Context,
    entry: &ash::Entry,
    window: &(impl HasDisplayHandle + HasWindowHandle),
) -> Result<vk::SurfaceKHR> {
    let display = window
        .display_handle()
        .map_err(|e| Error::Window(format!("no display handle: {e}")))?
        .as_raw();
    let handle = window
        .window_handle()
        .map_err(|e| Error::Window(format!("no window handle: {e}")))?
        .as_raw();
    let need = |name: &CStr| {
        if ctx.instance_extension_enabled(name) {
            Ok(())
        } else {
            Err(Error::Window(format!(
                "the Vulkan loader lacks {}",
                name.to_string_lossy()
            )))
        }
    };
    match (display, handle) {
        (RawDisplayHandle::Xlib(d), RawWindowHandle::Xlib(w)) => {
            need(ash::khr::xlib_surface::NAME)?;
            let info = vk::XlibSurfaceCreateInfoKHR::default()
                .dpy(
                    d.display
                        .map_or(std::ptr::null_mut(), |p| p.as_ptr())
                        .cast(),
                )
                .window(w.window);
            let loader = ash::khr::xlib_surface::Instance::new(entry, ctx.instance());
            // SAFETY: the handles come from a live window that outlives the surface
            // (guaranteed by the caller); the extension is enabled.
            unsafe { loader.create_xlib_surface(&info, None) }.vk("vkCreateXlibSurfaceKHR")
        }
        (RawDisplayHandle::Xcb(d), RawWindowHandle::Xcb(w)) => {
            need(ash::khr::xcb_surface::NAME)?;
            let info = vk::XcbSurfaceCreateInfoKHR::default()
                .connection(d.connection.map_or(std::ptr::null_mut(), |p| p.as_ptr()))
                .window(w.window.get());
            let loader = ash::khr::xcb_surface::Instance::new(entry, ctx.instance());
            // SAFETY: as above.
            unsafe { loader.create_xcb_surface(&info, None) }.vk("vkCreateXcbSurfaceKHR")
        }
        (RawDisplayHandle::Wayland(d), RawWindowHandle::Wayland(w)) => {
            need(ash::khr::wayland_surface::NAME)?;
            let info = vk::WaylandSurfaceCreateInfoKHR::default()
                .display(d.display.as_ptr())
                .surface(w.surface.as_ptr());
            let loader = ash::khr::wayland_surface::Instance::new(entry, ctx.instance());
            // SAFETY: as above.
            unsafe { loader.create_wayland_surface(&info, None) }.vk("vkCreateWaylandSurfaceKHR")
        }
        _ => Err(Error::Window(
            "unsupported window system (X11 and Wayland are supported)".into(),
        )),
    }
}
