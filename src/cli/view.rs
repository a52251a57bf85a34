//! `rptam view`: an interactive window (winit + a Vulkan swapchain).
//!
//! Drag to orbit, scroll to zoom (without limit), keys switch the style:
//! `1`/`2`/`3` presets, `L` layer count, `S` seeds per layer, `T`/`D` tone and
//! level-of-detail fading, `M` what fading modulates, `B` brute force vs coverage,
//! `Esc` quits. The title bar shows the GPU time of each pass.

use std::path::{Path, PathBuf};

use anyhow::Context as _;
use ash::vk;
use clap::Args;
use glam::DMat4;
use rptam::gpu::attachment::{self, Attachments, ColorUse};
use rptam::gpu::{target, Buffer, BufferDesc, Context, ContextDesc, GpuTimer, Swapchain};
use rptam::hatch::{Draw, HatchSettings, Hatcher, HatcherDesc, ShadingPath};
use rptam::mesh::GpuMesh;
use rptam::names::Named;
use rptam::scene::{Scene, SceneSource};
use rptam::style::{Preset, Style, StyleLook};
use winit::application::ApplicationHandler;
use winit::event::{ElementState, MouseButton, MouseScrollDelta, WindowEvent};
use winit::event_loop::{ActiveEventLoop, EventLoop};
use winit::keyboard::{Key, NamedKey};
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
    /// Let the model's buffer URIs name files outside its folder.
    #[arg(long)]
    allow_outside_uris: bool,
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

/// The window and every Vulkan object of the viewer.
struct Viewer {
    ctx: Context,
    /// Made from `window`: destroyed before it (`destroy`).
    swapchain: Swapchain,
    window: Window,
    timer: GpuTimer,
    /// Made on the first frame, for the swapchain's format.
    hatcher: Option<Hatcher>,
    mesh: GpuMesh,
    scene: Scene,
    controls: Controls,
    frames: u32,
    last_times: [f64; 3],
}

impl Viewer {
    fn new(event_loop: &ActiveEventLoop, gpu: &GpuArgs, args: &ViewArgs) -> anyhow::Result<Self> {
        let scene = Scene::load(&match &args.model {
            Some(path) => SceneSource::Gltf {
                path: path.clone(),
                options: rptam::model::LoadOptions {
                    fallback_uv: args.fallback_uv,
                    allow_outside_folder: args.allow_outside_uris,
                },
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
        desc.optional_instance_extensions = Swapchain::INSTANCE_EXTENSIONS.to_vec();
        desc.device_extensions = Swapchain::DEVICE_EXTENSIONS.to_vec();
        let ctx = Context::new(&desc).context("cannot set up Vulkan")?;
        // SAFETY: the viewer destroys the swapchain before it drops the window, and
        // the context was made with the swapchain's extensions.
        let swapchain = unsafe { Swapchain::new(&ctx, &window, "viewer") }?;
        let timer = GpuTimer::new(&ctx, 3, "viewer timer")?;
        let hatcher = None;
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
            ctx,
            swapchain,
            window,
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
    fn draw(&mut self, screenshot: Option<&Path>) -> anyhow::Result<()> {
        let (style, _) = self.controls.style()?;
        let size = self.window.inner_size();
        let window_size = vk::Extent2D {
            width: size.width,
            height: size.height,
        };
        let draw = Draw {
            mesh: self.mesh.io(),
            model: DMat4::IDENTITY,
            uv_origin: [0.0, 0.0],
        };
        let (ctx, hatcher_slot, timer) = (&self.ctx, &mut self.hatcher, &self.timer);
        let (scene, controls) = (&self.scene, &self.controls);
        let shown = self
            .swapchain
            .present_frame(ctx, window_size, |cmd, frame| {
                let (extent, color) = (frame.attachments.extent, frame.attachments.color);
                let camera = scene.camera(
                    extent.width,
                    extent.height,
                    controls.zoom,
                    controls.yaw,
                    controls.pitch,
                );
                if hatcher_slot.as_ref().map(|h| h.desc().color_format) != Some(frame.format) {
                    if let Some(old) = hatcher_slot.take() {
                        // SAFETY: `present_frame` waited for the previous frame.
                        unsafe { old.destroy(ctx) };
                    }
                    let desc = HatcherDesc {
                        color_format: frame.format,
                        depth_format: target::DEPTH_FORMAT,
                        frames_in_flight: 1,
                    };
                    *hatcher_slot = Some(Hatcher::new(ctx, &desc)?);
                }
                let Some(hatcher) = hatcher_slot.as_mut() else {
                    return Err(rptam::Error::invalid("viewer", "no hatcher"));
                };
                // SAFETY: `present_frame` waited for the previous frame (slot 0).
                let prepared =
                    unsafe { hatcher.prepare(ctx, 0, &draw, &style, &camera, &controls.settings)? };
                let readback = match screenshot {
                    // SAFETY: the frame that writes it is waited for (`Swapchain::wait`)
                    // before the guard is dropped.
                    Some(_) => Some(unsafe {
                        rptam::gpu::Scoped::new(
                            ctx,
                            Buffer::new(
                                ctx,
                                &BufferDesc::readback(u64::from(extent.width * extent.height * 4)),
                                "screenshot",
                            )?,
                        )
                    }),
                    None => None,
                };
                let device = ctx.device();
                // SAFETY: `cmd` is recording; every handle is live; the attachments go
                // from their earlier frames to rendering, then to present (through a
                // transfer for a screenshot), as `present_frame` requires.
                unsafe {
                    timer.reset(device, cmd);
                    hatcher.record_coverage(ctx, cmd, &prepared, Some(timer))?;
                    timer.begin(device, cmd, 2);
                    frame.attachments.begin_rendering(
                        device,
                        cmd,
                        Attachments::EARLIER_FRAMES,
                        [1.0; 4],
                    );
                    hatcher.record_draw(ctx, cmd, &prepared, &draw)?;
                    timer.end(device, cmd, 2);
                    match &readback {
                        Some(buf) => {
                            frame
                                .attachments
                                .end_rendering(device, cmd, ColorUse::TransferSrc);
                            target::copy_color_to_host(device, cmd, color, extent, 0, buf.raw);
                            attachment::color_transition(
                                device,
                                cmd,
                                color,
                                ColorUse::TransferSrc,
                                ColorUse::Present,
                            );
                        }
                        None => frame
                            .attachments
                            .end_rendering(device, cmd, ColorUse::Present),
                    }
                }
                Ok((prepared.rebuild_coverage, readback, extent, frame.format))
            })?;
        let Some((rebuilt_coverage, readback, extent, format)) = shown else {
            return Ok(());
        };
        self.swapchain.wait(ctx)?;
        let hatch = self.timer.read_ms(ctx, 2, 1)?[0];
        let coverage = if rebuilt_coverage {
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
            let img = image::RgbaImage::from_raw(extent.width, extent.height, pixels)
                .context("screenshot size")?;
            rptam::output::save_png(&img, path)?;
        }
        ctx.check_validation()
            .context("the validation layer reported problems")?;
        self.frames += 1;
        Ok(())
    }

    fn key(&mut self, key: &Key) -> anyhow::Result<()> {
        let c = &mut self.controls;
        fn next<T: Named + PartialEq>(v: T) -> T {
            let i = T::ALL.iter().position(|&x| x == v).unwrap_or(0);
            T::ALL[(i + 1) % T::ALL.len()]
        }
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
                "t" | "T" => c.settings.tone_fade = next(c.settings.tone_fade),
                "d" | "D" => c.settings.lod_fade = next(c.settings.lod_fade),
                "m" | "M" => c.settings.modulate = next(c.settings.modulate),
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
        self.swapchain.destroy(&self.ctx);
        // SAFETY: every submission that used it was waited for.
        unsafe { self.mesh.destroy(&self.ctx) };
        if let Some(hatcher) = self.hatcher.take() {
            // SAFETY: the device is idle here.
            unsafe { hatcher.destroy(&self.ctx) };
        }
        // SAFETY: every submission that used it was waited for.
        unsafe { self.timer.destroy(&self.ctx) };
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
                viewer.swapchain.resized();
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
