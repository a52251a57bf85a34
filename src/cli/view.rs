//! `rptam view`: an interactive window (winit + a Vulkan swapchain).
//!
//! Drag to orbit, scroll to zoom (without limit), keys switch the style:
//! `1`/`2`/`3` presets, `L` layer count, `S` seeds per layer, `T`/`D` tone and
//! level-of-detail fading, `M` what fading modulates, `B` brute force vs coverage,
//! `Esc` quits. The title bar shows the GPU time of each pass.

use std::path::PathBuf;

use anyhow::{anyhow, bail, Context as _};
use ash::vk;
use clap::Args;
use glam::DMat4;
use rptam::gpu::{
    barrier, Access, Buffer, BufferDesc, Context, ContextDesc, GpuTimer, Image, ImageDesc,
};
use rptam::hatch::{Draw, Fade, HatchSettings, Hatcher, Modulate, ShadingPath};
use rptam::mesh::GpuMesh;
use rptam::names::Named;
use rptam::scene::{Scene, SceneSource};
use rptam::style::{Preset, Style, StyleLook};
use winit::application::ApplicationHandler;
use winit::event::{ElementState, MouseButton, MouseScrollDelta, WindowEvent};
use winit::event_loop::{ActiveEventLoop, EventLoop};
use winit::keyboard::{Key, NamedKey};
use winit::raw_window_handle::{
    HasDisplayHandle, HasWindowHandle, RawDisplayHandle, RawWindowHandle,
};
use winit::window::{Window, WindowId};

use super::GpuArgs;

/// Options of `rptam view`.
#[derive(Args, Debug)]
pub struct ViewArgs {
    /// A glTF model (.gltf or .glb); default: the Utah teapot.
    model: Option<PathBuf>,
    /// Project UVs for glTF primitives without TEXCOORD_0.
    #[arg(long)]
    fallback_uv: bool,
    /// Starting preset.
    #[arg(long, value_parser = super::choice::<Preset>(), default_value_t = Preset::Pencil)]
    preset: Preset,
    /// Seeds per layer.
    #[arg(long, default_value_t = 64)]
    seeds: u64,
    /// Window width.
    #[arg(long, default_value_t = 960)]
    width: u32,
    /// Window height.
    #[arg(long, default_value_t = 640)]
    height: u32,
    /// Quit after this many frames (for scripted runs and tests).
    #[arg(long, value_name = "N")]
    frames: Option<u32>,
    /// Save the last frame shown to this PNG (read back from the swapchain image).
    #[arg(long, value_name = "FILE")]
    screenshot: Option<PathBuf>,
}

const SEED_CHOICES: [u64; 3] = [16, 64, 256];
const SURFACE_EXTENSIONS: [&std::ffi::CStr; 4] = [
    ash::khr::surface::NAME,
    ash::khr::xlib_surface::NAME,
    ash::khr::xcb_surface::NAME,
    ash::khr::wayland_surface::NAME,
];

/// What the user has chosen.
struct Controls {
    preset: Preset,
    seeds: u64,
    layers: u32,
    settings: HatchSettings,
    yaw: f64,
    pitch: f64,
    zoom: f64,
    dragging: bool,
    last_cursor: Option<(f64, f64)>,
}

impl Controls {
    fn style(&self) -> anyhow::Result<(Style, StyleLook)> {
        let (mut style, look) = self.preset.style(self.seeds, 1)?;
        style.layers.truncate(self.layers.max(1) as usize);
        Ok((style, look))
    }
}

struct Swapchain {
    loader: ash::khr::swapchain::Device,
    raw: vk::SwapchainKHR,
    format: vk::Format,
    extent: vk::Extent2D,
    images: Vec<vk::Image>,
    views: Vec<vk::ImageView>,
    depth: Image,
    /// One per image: signalled when rendering to it is done, waited by present.
    rendered: Vec<vk::Semaphore>,
}

/// The window and every Vulkan object of the viewer.
struct Viewer {
    window: Window,
    ctx: Context,
    surface_loader: ash::khr::surface::Instance,
    surface: vk::SurfaceKHR,
    swapchain: Option<Swapchain>,
    pool: vk::CommandPool,
    cmd: vk::CommandBuffer,
    fence: vk::Fence,
    acquired: vk::Semaphore,
    timer: GpuTimer,
    hatcher: Hatcher,
    mesh: GpuMesh,
    scene: Scene,
    controls: Controls,
    frames: u32,
    last_times: [f64; 3],
}

fn create_surface(ctx: &Context, window: &Window) -> anyhow::Result<vk::SurfaceKHR> {
    let entry = ctx.entry().context("the viewer needs an owning context")?;
    let display = window
        .display_handle()
        .map_err(|e| anyhow!("no display handle: {e}"))?
        .as_raw();
    let handle = window
        .window_handle()
        .map_err(|e| anyhow!("no window handle: {e}"))?
        .as_raw();
    let need = |name: &std::ffi::CStr| {
        if ctx.instance_extension_enabled(name) {
            Ok(())
        } else {
            Err(anyhow!(
                "the Vulkan loader lacks {}",
                name.to_string_lossy()
            ))
        }
    };
    // SAFETY: the handles come from a live winit window that outlives the surface
    // (the viewer destroys the surface before dropping the window).
    unsafe {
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
                Ok(ash::khr::xlib_surface::Instance::new(entry, ctx.instance())
                    .create_xlib_surface(&info, None)?)
            }
            (RawDisplayHandle::Xcb(d), RawWindowHandle::Xcb(w)) => {
                need(ash::khr::xcb_surface::NAME)?;
                let info = vk::XcbSurfaceCreateInfoKHR::default()
                    .connection(d.connection.map_or(std::ptr::null_mut(), |p| p.as_ptr()))
                    .window(w.window.get());
                Ok(ash::khr::xcb_surface::Instance::new(entry, ctx.instance())
                    .create_xcb_surface(&info, None)?)
            }
            (RawDisplayHandle::Wayland(d), RawWindowHandle::Wayland(w)) => {
                need(ash::khr::wayland_surface::NAME)?;
                let info = vk::WaylandSurfaceCreateInfoKHR::default()
                    .display(d.display.as_ptr())
                    .surface(w.surface.as_ptr());
                Ok(
                    ash::khr::wayland_surface::Instance::new(entry, ctx.instance())
                        .create_wayland_surface(&info, None)?,
                )
            }
            _ => bail!("unsupported window system (rptam view supports X11 and Wayland)"),
        }
    }
}

impl Viewer {
    fn new(event_loop: &ActiveEventLoop, gpu: &GpuArgs, args: &ViewArgs) -> anyhow::Result<Self> {
        let scene = Scene::load(&match &args.model {
            Some(path) => SceneSource::Gltf {
                path: path.clone(),
                fallback_uv: args.fallback_uv,
            },
            None => SceneSource::Teapot { level: 12 },
        })?;
        let attrs = Window::default_attributes()
            .with_title("rptam")
            .with_inner_size(winit::dpi::PhysicalSize::new(args.width, args.height));
        let window = event_loop
            .create_window(attrs)
            .context("cannot open a window")?;
        let mut desc = ContextDesc::from_env();
        desc.validation |= gpu.validation;
        if gpu.device.is_some() {
            desc.device.clone_from(&gpu.device);
        }
        desc.optional_instance_extensions = SURFACE_EXTENSIONS.to_vec();
        desc.device_extensions = vec![ash::khr::swapchain::NAME];
        let ctx = Context::new(&desc).context("cannot set up Vulkan")?;
        let surface = create_surface(&ctx, &window)?;
        let surface_loader = ash::khr::surface::Instance::new(
            ctx.entry().context("owning context")?,
            ctx.instance(),
        );
        // SAFETY: live physical device, queue family and surface.
        let supported = unsafe {
            surface_loader.get_physical_device_surface_support(
                ctx.physical_device(),
                ctx.queue_family(),
                surface,
            )
        }?;
        if !supported {
            bail!("the device's queue cannot present to this window");
        }
        let device = ctx.device();
        // SAFETY: valid create infos; destroyed in `destroy`.
        let (pool, cmd, fence, acquired) = unsafe {
            let pool = device.create_command_pool(
                &vk::CommandPoolCreateInfo::default()
                    .queue_family_index(ctx.queue_family())
                    .flags(vk::CommandPoolCreateFlags::RESET_COMMAND_BUFFER),
                None,
            )?;
            let cmd = device.allocate_command_buffers(
                &vk::CommandBufferAllocateInfo::default()
                    .command_pool(pool)
                    .command_buffer_count(1),
            )?[0];
            let fence = device.create_fence(
                &vk::FenceCreateInfo::default().flags(vk::FenceCreateFlags::SIGNALED),
                None,
            )?;
            let acquired = device.create_semaphore(&vk::SemaphoreCreateInfo::default(), None)?;
            (pool, cmd, fence, acquired)
        };
        let timer = GpuTimer::new(&ctx, 3, "viewer timer")?;
        let hatcher = Hatcher::new(&ctx)?;
        let mesh = GpuMesh::new(&ctx, &scene.mesh, "scene")?;
        let settings = HatchSettings {
            base_color: scene.base_color,
            ..HatchSettings::default()
        };
        let controls = Controls {
            preset: args.preset,
            seeds: args.seeds,
            layers: 4,
            settings,
            yaw: 0.0,
            pitch: 0.0,
            zoom: 0.0,
            dragging: false,
            last_cursor: None,
        };
        let mut viewer = Self {
            window,
            ctx,
            surface_loader,
            surface,
            swapchain: None,
            pool,
            cmd,
            fence,
            acquired,
            timer,
            hatcher,
            mesh,
            scene,
            controls,
            frames: 0,
            last_times: [0.0; 3],
        };
        let (_, look) = viewer.controls.style()?;
        viewer.controls.settings.apply_look(&look);
        Ok(viewer)
    }

    fn destroy_swapchain(&mut self) {
        if let Some(sc) = self.swapchain.take() {
            let device = self.ctx.device();
            // SAFETY: the fence wait in `draw` (and `wait_idle` here) ensures no use.
            unsafe {
                let _ = device.device_wait_idle();
                for &v in &sc.views {
                    device.destroy_image_view(v, None);
                }
                for &s in &sc.rendered {
                    device.destroy_semaphore(s, None);
                }
                sc.loader.destroy_swapchain(sc.raw, None);
            }
            sc.depth.destroy(&self.ctx);
        }
    }

    /// (Re)creates the swapchain for the window's current size; `false` if the
    /// window is minimized (zero size).
    fn ensure_swapchain(&mut self) -> anyhow::Result<bool> {
        if self.swapchain.is_some() {
            return Ok(true);
        }
        let size = self.window.inner_size();
        if size.width == 0 || size.height == 0 {
            return Ok(false);
        }
        let ctx = &self.ctx;
        let pd = ctx.physical_device();
        // SAFETY: live physical device and surface.
        let (caps, formats) = unsafe {
            (
                self.surface_loader
                    .get_physical_device_surface_capabilities(pd, self.surface)?,
                self.surface_loader
                    .get_physical_device_surface_formats(pd, self.surface)?,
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
            .context("the surface offers no format")?;
        let extent = if caps.current_extent.width != u32::MAX {
            caps.current_extent
        } else {
            vk::Extent2D {
                width: size
                    .width
                    .clamp(caps.min_image_extent.width, caps.max_image_extent.width),
                height: size
                    .height
                    .clamp(caps.min_image_extent.height, caps.max_image_extent.height),
            }
        };
        if extent.width == 0 || extent.height == 0 {
            return Ok(false);
        }
        let count = if caps.max_image_count == 0 {
            caps.min_image_count + 1
        } else {
            (caps.min_image_count + 1).min(caps.max_image_count)
        };
        let loader = ash::khr::swapchain::Device::new(ctx.instance(), ctx.device());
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
            .composite_alpha(vk::CompositeAlphaFlagsKHR::OPAQUE)
            .present_mode(vk::PresentModeKHR::FIFO)
            .clipped(true);
        let device = ctx.device();
        // SAFETY: valid create info for a live surface; objects destroyed in
        // `destroy_swapchain`.
        let (raw, images, views, rendered) = unsafe {
            let raw = loader.create_swapchain(&info, None)?;
            let images = loader.get_swapchain_images(raw)?;
            let mut views = Vec::new();
            let mut rendered = Vec::new();
            for &image in &images {
                views.push(
                    device.create_image_view(
                        &vk::ImageViewCreateInfo::default()
                            .image(image)
                            .view_type(vk::ImageViewType::TYPE_2D)
                            .format(format.format)
                            .subresource_range(color_range()),
                        None,
                    )?,
                );
                rendered.push(device.create_semaphore(&vk::SemaphoreCreateInfo::default(), None)?);
            }
            (raw, images, views, rendered)
        };
        let depth = Image::new(
            ctx,
            &ImageDesc::new_2d(
                rptam::gpu::target::DEPTH_FORMAT,
                extent.width,
                extent.height,
            )
            .usage(vk::ImageUsageFlags::DEPTH_STENCIL_ATTACHMENT),
            "viewer depth",
        )?;
        self.swapchain = Some(Swapchain {
            loader,
            raw,
            format: format.format,
            extent,
            images,
            views,
            depth,
            rendered,
        });
        Ok(true)
    }

    fn title(&self) -> String {
        let c = &self.controls;
        let path = match c.settings.path {
            ShadingPath::Coverage => "C",
            ShadingPath::BruteForce => "B",
        };
        format!(
            "rptam: {:?} {path}{} x{} layers, tone {:?}, lod {:?}, {:?} | coverage {:.2} + {:.2} ms, hatch {:.2} ms | zoom 2^{:.1}",
            c.preset, c.seeds, c.layers, c.settings.tone_fade, c.settings.lod_fade, c.settings.modulate,
            self.last_times[0], self.last_times[1], self.last_times[2], c.zoom
        )
    }

    /// Renders and presents one frame; with `screenshot`, also saves it.
    fn draw(&mut self, screenshot: Option<&std::path::Path>) -> anyhow::Result<()> {
        if !self.ensure_swapchain()? {
            return Ok(());
        }
        let device = self.ctx.device().clone();
        // SAFETY: the fence belongs to this device; waiting makes the previous
        // frame's resources (frame buffer, command buffer) free to reuse.
        unsafe {
            device.wait_for_fences(&[self.fence], true, u64::MAX)?;
        }
        let sc = self.swapchain.as_ref().expect("ensured");
        // SAFETY: live swapchain; `acquired` is unsignaled (its last wait completed
        // with the fence above).
        let acquired = unsafe {
            sc.loader
                .acquire_next_image(sc.raw, u64::MAX, self.acquired, vk::Fence::null())
        };
        let index = match acquired {
            Ok((i, false)) => i,
            Ok((_, true)) | Err(vk::Result::ERROR_OUT_OF_DATE_KHR) => {
                self.destroy_swapchain();
                return Ok(());
            }
            Err(vk::Result::ERROR_SURFACE_LOST_KHR) => bail!("the window surface was lost"),
            Err(e) => bail!("vkAcquireNextImageKHR failed: {e}"),
        };
        let (extent, format) = (sc.extent, sc.format);
        let (image, view, depth_view, rendered) = (
            sc.images[index as usize],
            sc.views[index as usize],
            sc.depth.view,
            sc.rendered[index as usize],
        );
        let depth_image = sc.depth.raw;
        let (style, _) = self.controls.style()?;
        let camera = self.scene.camera(
            extent.width,
            extent.height,
            self.controls.zoom,
            self.controls.yaw,
            self.controls.pitch,
        );
        let draw = Draw {
            mesh: &self.mesh,
            model: DMat4::IDENTITY,
            uv_origin: [0.0, 0.0],
        };
        let prepared = self.hatcher.prepare(
            &self.ctx,
            &draw,
            &style,
            &camera,
            &self.controls.settings,
            format,
        )?;
        let readback = match screenshot {
            Some(_) => Some(Buffer::new(
                &self.ctx,
                &BufferDesc::readback(u64::from(extent.width * extent.height * 4)),
                "screenshot",
            )?),
            None => None,
        };
        let ctx = &self.ctx;
        // SAFETY: the command buffer is not pending (fence waited); every handle is
        // live; the barriers take the swapchain image from UNDEFINED to attachment to
        // present (and transfer for a screenshot) and the depth image likewise.
        let presented = unsafe {
            device.reset_fences(&[self.fence])?;
            device.reset_command_buffer(self.cmd, vk::CommandBufferResetFlags::empty())?;
            device.begin_command_buffer(
                self.cmd,
                &vk::CommandBufferBeginInfo::default()
                    .flags(vk::CommandBufferUsageFlags::ONE_TIME_SUBMIT),
            )?;
            let cmd = self.cmd;
            self.timer.reset(&device, cmd);
            self.hatcher
                .record_coverage(ctx, cmd, &prepared, Some(&self.timer));
            let before = Access {
                stage: vk::PipelineStageFlags2::COLOR_ATTACHMENT_OUTPUT
                    | vk::PipelineStageFlags2::LATE_FRAGMENT_TESTS,
                access: vk::AccessFlags2::NONE,
            };
            barrier::image_barrier(
                &device,
                cmd,
                image,
                color_range(),
                before,
                vk::ImageLayout::UNDEFINED,
                Access::COLOR_ATTACHMENT,
                vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL,
            );
            let depth_range = vk::ImageSubresourceRange {
                aspect_mask: vk::ImageAspectFlags::DEPTH,
                ..color_range()
            };
            let depth_before = Access {
                stage: before.stage,
                access: vk::AccessFlags2::DEPTH_STENCIL_ATTACHMENT_WRITE,
            };
            barrier::image_barrier(
                &device,
                cmd,
                depth_image,
                depth_range,
                depth_before,
                vk::ImageLayout::UNDEFINED,
                Access::DEPTH_ATTACHMENT,
                vk::ImageLayout::DEPTH_ATTACHMENT_OPTIMAL,
            );
            self.timer.begin(&device, cmd, 2);
            rptam::gpu::target::begin_dynamic_rendering(
                &device, cmd, view, depth_view, extent, [1.0; 4],
            );
            self.hatcher.record_draw(ctx, cmd, &prepared, &draw)?;
            device.cmd_end_rendering(cmd);
            self.timer.end(&device, cmd, 2);
            let mut last = (
                Access::COLOR_ATTACHMENT,
                vk::ImageLayout::COLOR_ATTACHMENT_OPTIMAL,
            );
            if let Some(buf) = &readback {
                rptam::gpu::target::copy_color_to_host(
                    &device, cmd, image, last, extent, 0, buf.raw,
                );
                last = (Access::TRANSFER_READ, vk::ImageLayout::TRANSFER_SRC_OPTIMAL);
            }
            let present = Access {
                stage: vk::PipelineStageFlags2::NONE,
                access: vk::AccessFlags2::NONE,
            };
            barrier::image_barrier(
                &device,
                cmd,
                image,
                color_range(),
                last.0,
                last.1,
                present,
                vk::ImageLayout::PRESENT_SRC_KHR,
            );
            device.end_command_buffer(cmd)?;
            let waits = [vk::SemaphoreSubmitInfo::default()
                .semaphore(self.acquired)
                .stage_mask(vk::PipelineStageFlags2::ALL_COMMANDS)];
            let signals = [vk::SemaphoreSubmitInfo::default()
                .semaphore(rendered)
                .stage_mask(vk::PipelineStageFlags2::ALL_COMMANDS)];
            let cmds = [vk::CommandBufferSubmitInfo::default().command_buffer(cmd)];
            let submit = [vk::SubmitInfo2::default()
                .wait_semaphore_infos(&waits)
                .command_buffer_infos(&cmds)
                .signal_semaphore_infos(&signals)];
            device.queue_submit2(ctx.queue(), &submit, self.fence)?;
            let sc = self.swapchain.as_ref().expect("ensured");
            let (swapchains, indices, wait) = ([sc.raw], [index], [rendered]);
            let info = vk::PresentInfoKHR::default()
                .wait_semaphores(&wait)
                .swapchains(&swapchains)
                .image_indices(&indices);
            let presented = sc.loader.queue_present(ctx.queue(), &info);
            device.wait_for_fences(&[self.fence], true, u64::MAX)?;
            presented
        };
        match presented {
            Ok(false) => {}
            Ok(true) | Err(vk::Result::ERROR_OUT_OF_DATE_KHR) => self.destroy_swapchain(),
            Err(vk::Result::ERROR_SURFACE_LOST_KHR) => bail!("the window surface was lost"),
            Err(e) => bail!("vkQueuePresentKHR failed: {e}"),
        }
        let ctx = &self.ctx;
        let hatch = self.timer.read_ms(ctx, 2, 1)?[0];
        let coverage = if prepared.rebuild_coverage {
            self.timer.read_ms(ctx, 0, 2)?
        } else {
            vec![0.0, 0.0]
        };
        self.last_times = [coverage[0], coverage[1], hatch];
        self.window.set_title(&self.title());
        if let (Some(path), Some(buf)) = (screenshot, readback) {
            let mut pixels: Vec<u8> = buf.read()?;
            if format == vk::Format::B8G8R8A8_UNORM {
                pixels.chunks_exact_mut(4).for_each(|p| p.swap(0, 2));
            }
            buf.destroy(ctx);
            let img = image::RgbaImage::from_raw(extent.width, extent.height, pixels)
                .context("screenshot size")?;
            rptam::output::save_png(&img, path)?;
        }
        self.ctx
            .check_validation()
            .context("the validation layer reported problems")?;
        self.frames += 1;
        Ok(())
    }

    fn key(&mut self, key: &Key) -> anyhow::Result<()> {
        let c = &mut self.controls;
        let flip = |f: Fade| {
            if f == Fade::Simultaneous {
                Fade::Sequential
            } else {
                Fade::Simultaneous
            }
        };
        match key {
            Key::Character(ch) => match ch.as_str() {
                "1" | "2" | "3" => {
                    c.preset = Preset::ALL[ch.as_bytes()[0] as usize - b'1' as usize];
                    let (_, look) = c.style()?;
                    c.settings.apply_look(&look);
                }
                "l" | "L" => c.layers = c.layers % 4 + 1,
                "s" | "S" => {
                    let i = SEED_CHOICES
                        .iter()
                        .position(|&n| n == c.seeds)
                        .map_or(0, |i| (i + 1) % SEED_CHOICES.len());
                    c.seeds = SEED_CHOICES[i];
                }
                "t" | "T" => c.settings.tone_fade = flip(c.settings.tone_fade),
                "d" | "D" => c.settings.lod_fade = flip(c.settings.lod_fade),
                "m" | "M" => {
                    c.settings.modulate = if c.settings.modulate == Modulate::Opacity {
                        Modulate::Size
                    } else {
                        Modulate::Opacity
                    }
                }
                "b" | "B" => {
                    c.settings.path = if c.settings.path == ShadingPath::Coverage {
                        ShadingPath::BruteForce
                    } else {
                        ShadingPath::Coverage
                    }
                }
                _ => {}
            },
            Key::Named(NamedKey::ArrowUp) => c.zoom += 0.25,
            Key::Named(NamedKey::ArrowDown) => c.zoom -= 0.25,
            _ => {}
        }
        Ok(())
    }

    fn destroy(mut self) {
        self.destroy_swapchain();
        let _ = self.ctx.wait_idle();
        let device = self.ctx.device();
        // SAFETY: the device is idle; objects are destroyed once, before the context.
        unsafe {
            device.destroy_semaphore(self.acquired, None);
            device.destroy_fence(self.fence, None);
            device.destroy_command_pool(self.pool, None);
            self.surface_loader.destroy_surface(self.surface, None);
        }
        self.mesh.destroy(&self.ctx);
        self.hatcher.destroy(&self.ctx);
        self.timer.destroy(&self.ctx);
    }
}

fn color_range() -> vk::ImageSubresourceRange {
    vk::ImageSubresourceRange {
        aspect_mask: vk::ImageAspectFlags::COLOR,
        base_mip_level: 0,
        level_count: 1,
        base_array_layer: 0,
        layer_count: 1,
    }
}

struct App<'a> {
    gpu: &'a GpuArgs,
    args: &'a ViewArgs,
    viewer: Option<Viewer>,
    error: Option<anyhow::Error>,
}

impl App<'_> {
    fn fail(&mut self, event_loop: &ActiveEventLoop, e: anyhow::Error) {
        self.error.get_or_insert(e);
        event_loop.exit();
    }
}

impl ApplicationHandler for App<'_> {
    fn resumed(&mut self, event_loop: &ActiveEventLoop) {
        if self.viewer.is_none() {
            match Viewer::new(event_loop, self.gpu, self.args) {
                Ok(v) => self.viewer = Some(v),
                Err(e) => self.fail(event_loop, e),
            }
        }
    }

    fn window_event(&mut self, event_loop: &ActiveEventLoop, _id: WindowId, event: WindowEvent) {
        let Some(viewer) = self.viewer.as_mut() else {
            return;
        };
        let result = match event {
            WindowEvent::CloseRequested => {
                event_loop.exit();
                Ok(())
            }
            WindowEvent::Resized(_) => {
                viewer.destroy_swapchain();
                Ok(())
            }
            WindowEvent::RedrawRequested => {
                let last = self.args.frames.is_some_and(|n| viewer.frames + 1 >= n);
                let shot = if last {
                    self.args.screenshot.as_deref()
                } else {
                    None
                };
                let r = viewer.draw(shot);
                if last {
                    event_loop.exit();
                }
                r
            }
            WindowEvent::KeyboardInput { event, .. } if event.state == ElementState::Pressed => {
                if event.logical_key == Key::Named(NamedKey::Escape) {
                    event_loop.exit();
                    Ok(())
                } else {
                    viewer.key(&event.logical_key)
                }
            }
            WindowEvent::MouseInput {
                state,
                button: MouseButton::Left,
                ..
            } => {
                viewer.controls.dragging = state == ElementState::Pressed;
                Ok(())
            }
            WindowEvent::CursorMoved { position, .. } => {
                let c = &mut viewer.controls;
                if let (true, Some((x, y))) = (c.dragging, c.last_cursor) {
                    c.yaw -= (position.x - x) * 0.01;
                    c.pitch += (position.y - y) * 0.01;
                }
                c.last_cursor = Some((position.x, position.y));
                Ok(())
            }
            WindowEvent::MouseWheel { delta, .. } => {
                let steps = match delta {
                    MouseScrollDelta::LineDelta(_, y) => f64::from(y),
                    MouseScrollDelta::PixelDelta(p) => p.y / 40.0,
                };
                viewer.controls.zoom += 0.25 * steps;
                Ok(())
            }
            _ => Ok(()),
        };
        if let Err(e) = result {
            self.fail(event_loop, e);
        }
    }

    fn about_to_wait(&mut self, _event_loop: &ActiveEventLoop) {
        if let Some(v) = &self.viewer {
            v.window.request_redraw();
        }
    }
}

pub fn run(gpu: &GpuArgs, args: &ViewArgs) -> anyhow::Result<()> {
    let event_loop = EventLoop::new()
        .context("cannot connect to a window system (is DISPLAY or WAYLAND_DISPLAY set?)")?;
    let mut app = App {
        gpu,
        args,
        viewer: None,
        error: None,
    };
    event_loop
        .run_app(&mut app)
        .context("the event loop failed")?;
    let frames = app.viewer.as_ref().map_or(0, |v| v.frames);
    if let Some(v) = app.viewer.take() {
        v.destroy();
    }
    if let Some(e) = app.error {
        return Err(e);
    }
    println!("viewer closed after {frames} frames");
    Ok(())
}
