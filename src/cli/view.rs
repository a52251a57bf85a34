//! `rptam view`: an interactive window (winit + a Vulkan swapchain).
//!
//! Drag to orbit, scroll to zoom (from 2^-24 to 2^40, the range where f64 resolves
//! the pixels: the mesh is built camera-relative whenever the camera moves, see
//! `rptam::view_mesh`),
//! keys switch the style:
//! `1`/`2`/`3` presets, `L` layer count, `S` seeds per layer, `T`/`D` tone and
//! level-of-detail fading, `I` the interleaved fraction, `M` what fading modulates,
//! `C` calibrated vs raw tones, `F` the fill, `B` brute force vs coverage, `O`
//! outlines on or off, `Esc` quits. The title bar shows the GPU time of each pass.

use std::path::{Path, PathBuf};

use anyhow::{bail, Context as _};
use ash::vk;
use clap::Args;
use rptam::camera::Camera;
use rptam::gpu::attachment::{self, Attachments, ColorUse};
use rptam::gpu::{target, Buffer, BufferDesc, Context, GpuTimer, Image, Swapchain};
use rptam::hatch::{HatchSettings, Hatcher, HatcherDesc, ShadingPath};
use rptam::material::GpuBaseColor;
use rptam::mesh::GpuMesh;
use rptam::names::Named;
use rptam::outline::Outline;
use rptam::scene::{Scene, SceneSource};
use rptam::scene::{MAX_ZOOM, MIN_ZOOM};
use rptam::style::{Preset, Style, StyleLook};
use rptam::view_mesh::{ViewMesh, WorldMesh};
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
    #[command(flatten)]
    gltf: super::GltfArgs,
    /// Starting preset.
    #[arg(long, value_parser = super::choice::<Preset>(), default_value_t = Preset::Pencil)]
    preset: Preset,
    /// Seeds per layer.
    #[arg(long, default_value_t = 64)]
    seeds: u64,
    /// Start with silhouette and crease lines drawn with the hatching (toggle: O).
    #[arg(long)]
    outline: bool,
    /// Outline width in pixels, 0.25 to 8 (implies --outline).
    #[arg(long, value_parser = super::finite, value_name = "PX")]
    outline_width: Option<f64>,
    /// Crease angle of the outline in degrees, above 0 to 180 (implies --outline).
    #[arg(long, value_parser = super::finite, value_name = "DEG")]
    crease_deg: Option<f64>,
    /// Window width (1 to 16384).
    #[arg(long, default_value_t = 960)]
    width: u32,
    /// Window height (1 to 16384).
    #[arg(long, default_value_t = 640)]
    height: u32,
    /// Quit after this many frames, at least 1 (for scripted runs and tests).
    #[arg(long, value_name = "N")]
    frames: Option<u32>,
    /// Save the last frame shown to this PNG (read back from the swapchain image);
    /// needs --frames.
    #[arg(long, value_name = "FILE")]
    screenshot: Option<PathBuf>,
    /// Testing: ask for a new window size before each of the first N redraws, then
    /// minimize the window and restore it (tests/viewer.rs).
    #[arg(long, hide = true, value_name = "N")]
    resize_test: Option<u32>,
    /// Testing: fail frame N as a lost device fails it (ERROR_DEVICE_LOST), since
    /// no driver can be made to lose one on demand (tests/viewer.rs).
    #[arg(long, hide = true, value_name = "N")]
    lose_device_at: Option<u32>,
}

const SEED_CHOICES: [u64; 3] = [16, 64, 256];
/// The fractions of strokes in transition the `I` key cycles through (interleaved fading).
const INTERLEAVE_CHOICES: [f64; 4] = [0.125, 0.25, 0.5, 1.0];

/// `zoom` moved by `octaves`, kept within the models' zoom range.
fn zoom_by(zoom: f64, octaves: f64) -> f64 {
    (zoom + octaves).clamp(MIN_ZOOM, MAX_ZOOM)
}

/// What the user has chosen.
struct Controls {
    preset: Preset,
    seeds: u64,
    layers: u32,
    settings: HatchSettings,
    /// The outline the `O` key turns back on.
    outline: Outline,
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
    /// The outline surface, made for the swapchain's extent by the first outlined
    /// frame (and again when the extent changes).
    surface: Option<Image>,
    /// The model in f64, from which the camera-relative mesh is built whenever the
    /// camera, style or level limit changes.
    world: WorldMesh,
    /// The last view mesh built, rewritten once the GPU has finished the frame
    /// that drew it, and what it was built for.
    mesh: Option<GpuMesh>,
    built: Option<ViewBuilt>,
    /// The model's base colour textures, if it has any.
    material: Option<GpuBaseColor>,
    scene: Scene,
    controls: Controls,
    frames: u32,
    /// Redraws asked for (shown or not: a minimized window shows none).
    redraws: u32,
    /// Resize events received.
    resizes: u32,
    last_times: [f64; 4],
}

/// What the viewer's view mesh was built for: the camera, style and level limit
/// of the frame (a frame with the same ones draws it again), and the eye-relative
/// camera to draw it with.
struct ViewBuilt {
    key: (Camera, Style, f64),
    camera: Camera,
}

impl Viewer {
    fn new(event_loop: &ActiveEventLoop, gpu: &GpuArgs, args: &ViewArgs) -> anyhow::Result<Self> {
        let scene = Scene::load(&match &args.model {
            Some(path) => SceneSource::Gltf {
                path: path.clone(),
                options: args.gltf.load_options(gpu.budget().limit()),
            },
            None => SceneSource::Teapot { level: 12 },
        })?;
        if let Some(note) = super::charts_note(&scene) {
            eprintln!("note: {note}");
        }
        for note in &scene.notes {
            eprintln!("note: {note}");
        }
        let attrs = Window::default_attributes()
            .with_title("rptam")
            .with_inner_size(winit::dpi::PhysicalSize::new(args.width, args.height));
        let window = event_loop
            .create_window(attrs)
            .context("cannot open a window")?;
        let mut desc = gpu.desc()?;
        desc.optional_instance_extensions = Swapchain::INSTANCE_EXTENSIONS.to_vec();
        desc.device_extensions = Swapchain::DEVICE_EXTENSIONS.to_vec();
        let ctx = Context::new(&desc).context("cannot set up Vulkan")?;
        // SAFETY: the viewer destroys the swapchain before it drops the window, and
        // the context was made with the swapchain's extensions.
        let swapchain = unsafe { Swapchain::new(&ctx, &window, "viewer") }?;
        let timer = GpuTimer::new(&ctx, 4, "viewer timer")?;
        let hatcher = None;
        let world = WorldMesh::of_scene(&scene)?;
        let outline =
            super::render::outline_option(None, args.outline, args.outline_width, args.crease_deg)?;
        let material = match &scene.textures {
            Some(t) => Some(GpuBaseColor::new(&ctx, t, "base colour")?),
            None => None,
        };
        let settings = HatchSettings {
            base_color: scene.base_color,
            outline,
            ..HatchSettings::default()
        };
        let mut controls = Controls {
            preset: args.preset,
            seeds: args.seeds,
            layers: 4,
            settings,
            outline: outline.unwrap_or_default(),
            yaw: 0.0,
            pitch: 0.0,
            zoom: 0.0,
            dragging: false,
            last_cursor: None,
        };
        // The starting preset's fading, as its keys 1/2/3 would set it.
        let (_, look) = controls.style()?;
        controls.settings.apply_look(&look);
        let mut viewer = Self {
            ctx,
            swapchain,
            window,
            timer,
            hatcher,
            surface: None,
            world,
            mesh: None,
            built: None,
            material,
            scene,
            controls,
            frames: 0,
            redraws: 0,
            resizes: 0,
            last_times: [0.0; 4],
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
            "rptam: {:?} {path}{} x{} layers, tone {:?}, lod {:?}, interleave {}, {:?}, {} tones{}{} | coverage {:.2} + {:.2} ms, hatch {:.2} ms{} | zoom 2^{:.1}",
            c.preset, c.seeds, c.layers, c.settings.tone_fade, c.settings.lod_fade, c.settings.interleave,
            c.settings.modulate, c.settings.tone_curve.name(),
            if c.settings.tone_fill { ", fill" } else { "" },
            if c.settings.outline.is_some() { ", outlined" } else { "" },
            self.last_times[0], self.last_times[1], self.last_times[2],
            if c.settings.outline.is_some() { format!(", outline {:.2} ms", self.last_times[3]) } else { String::new() },
            c.zoom
        )
    }

    /// Renders and presents one frame; with `screenshot`, also saves it. With
    /// `lose_device` the frame fails as on a lost device (`--lose-device-at`).
    fn draw(&mut self, screenshot: Option<&Path>, lose_device: bool) -> anyhow::Result<()> {
        let (style, _) = self.controls.style()?;
        let size = self.window.inner_size();
        let window_size = vk::Extent2D {
            width: size.width,
            height: size.height,
        };
        let material = self.material.as_ref().map(GpuBaseColor::io);
        let (ctx, hatcher_slot, timer) = (&self.ctx, &mut self.hatcher, &self.timer);
        let surface_slot = &mut self.surface;
        let (scene, controls, world, mesh_slot, built_slot) = (
            &self.scene,
            &self.controls,
            &self.world,
            &mut self.mesh,
            &mut self.built,
        );
        let shown = self
            .swapchain
            .present_frame(ctx, window_size, |cmd, frame| {
                if lose_device {
                    return Err(rptam::Error::Vk {
                        call: "vkQueueSubmit2",
                        result: vk::Result::ERROR_DEVICE_LOST,
                    });
                }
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
                // The one path of every mesh: camera-relative, rebuilt whenever the
                // camera, the style or the level limit changed.
                let key = (camera, style.clone(), controls.settings.level_limit);
                let camera = match (built_slot.as_ref(), mesh_slot.as_ref()) {
                    (Some(built), Some(_)) if built.key == key => built.camera,
                    _ => {
                        // Until the new mesh is in place.
                        *built_slot = None;
                        let view = world.view_mesh(&camera, &style, key.2);
                        // SAFETY: `present_frame` waited for the previous frame, the
                        // last to draw it.
                        unsafe { view.upload_into(ctx, mesh_slot)? };
                        *built_slot = Some(ViewBuilt {
                            key,
                            camera: view.camera,
                        });
                        view.camera
                    }
                };
                let Some(mesh) = mesh_slot.as_ref() else {
                    return Err(rptam::Error::invalid("viewer", "no view mesh"));
                };
                let draw = ViewMesh::draw(mesh, material);
                // SAFETY: `present_frame` waited for the previous frame (slot 0).
                let prepared =
                    unsafe { hatcher.prepare(ctx, 0, &draw, &style, &camera, &controls.settings)? };
                let mut attachments = frame.attachments;
                if prepared.outline.is_some() {
                    if surface_slot.as_ref().map(|s| s.desc.extent) != Some(extent) {
                        if let Some(old) = surface_slot.take() {
                            // SAFETY: `present_frame` waited for the previous frame.
                            unsafe { old.destroy(ctx) };
                        }
                        *surface_slot = Some(rptam::outline::surface_image(
                            ctx,
                            extent.width,
                            extent.height,
                            "viewer outline surface",
                        )?);
                    }
                    if let Some(surface) = surface_slot.as_ref() {
                        attachments = attachments.with_surface(surface);
                    }
                }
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
                    attachments.begin_rendering(device, cmd, Attachments::EARLIER_FRAMES, [1.0; 4]);
                    hatcher.record_draw(ctx, cmd, &prepared, &draw)?;
                    if let Some((_, surface)) = attachments.surface {
                        device.cmd_end_rendering(cmd);
                        timer.end(device, cmd, 2);
                        timer.begin(device, cmd, 3);
                        attachments.begin_outline_rendering(device, cmd);
                        hatcher.record_outline(ctx, cmd, &prepared, surface)?;
                        timer.end(device, cmd, 3);
                    } else {
                        timer.end(device, cmd, 2);
                    }
                    match &readback {
                        Some(buf) => {
                            attachments.end_rendering(device, cmd, ColorUse::TransferSrc);
                            target::copy_color_to_host(device, cmd, color, extent, 0, buf.raw);
                            attachment::color_transition(
                                device,
                                cmd,
                                color,
                                ColorUse::TransferSrc,
                                ColorUse::Present,
                            );
                        }
                        None => attachments.end_rendering(device, cmd, ColorUse::Present),
                    }
                }
                Ok((
                    prepared.rebuild_coverage,
                    prepared.outline.is_some(),
                    readback,
                    extent,
                    frame.format,
                ))
            })
            .context("cannot show the frame: a lost device or window surface ends the viewer")?;
        let Some((rebuilt_coverage, outlined, readback, extent, format)) = shown else {
            return Ok(());
        };
        self.swapchain.wait(ctx)?;
        let hatch = self.timer.read_ms(ctx, 2, 1)?[0];
        let coverage = if rebuilt_coverage {
            self.timer.read_ms(ctx, 0, 2)?
        } else {
            vec![0.0, 0.0]
        };
        let outline = if outlined {
            self.timer.read_ms(ctx, 3, 1)?[0]
        } else {
            0.0
        };
        self.last_times = [coverage[0], coverage[1], hatch, outline];
        self.window.set_title(&self.title());
        if let (Some(path), Some(buf)) = (screenshot, readback) {
            let mut pixels: Vec<u8> = buf.read()?;
            if format == vk::Format::B8G8R8A8_UNORM {
                pixels.chunks_exact_mut(4).for_each(|p| p.swap(0, 2));
            }
            let img = image::RgbaImage::from_raw(extent.width, extent.height, pixels)
                .context("screenshot size")?;
            super::interrupt::save_png(&img, path)?;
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
                "i" | "I" => {
                    let i = INTERLEAVE_CHOICES
                        .iter()
                        .position(|&q| q == c.settings.interleave)
                        .map_or(0, |i| (i + 1) % INTERLEAVE_CHOICES.len());
                    c.settings.interleave = INTERLEAVE_CHOICES[i];
                }
                "c" | "C" => c.settings.tone_curve = next(c.settings.tone_curve),
                "f" | "F" => c.settings.tone_fill = !c.settings.tone_fill,
                "o" | "O" => {
                    c.settings.outline = match c.settings.outline {
                        Some(o) => {
                            c.outline = o;
                            None
                        }
                        None => Some(c.outline),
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
            Key::Named(NamedKey::ArrowUp) => c.zoom = zoom_by(c.zoom, 0.25),
            Key::Named(NamedKey::ArrowDown) => c.zoom = zoom_by(c.zoom, -0.25),
            _ => {}
        }
        Ok(())
    }

    /// One step of `--resize-test`: a new size for each of the first `n` redraws
    /// (shrinking and growing by up to 45 pixels), then minimize, then restore.
    fn resize_test(&mut self, n: u32, (width, height): (u32, u32)) {
        let r = self.redraws;
        self.redraws += 1;
        if r < n {
            let d = 5 * (r % 10);
            let size = winit::dpi::PhysicalSize::new(
                width.saturating_sub(d).max(1),
                height.saturating_sub(d).max(1),
            );
            let _ = self.window.request_inner_size(size);
        } else if r == n {
            self.window.set_minimized(true);
        } else if r == n + 5 {
            self.window.set_minimized(false);
            let _ = self
                .window
                .request_inner_size(winit::dpi::PhysicalSize::new(width, height));
        }
    }

    /// Destroys everything, then fails if validation (when on) reported anything,
    /// the teardown included.
    fn destroy(mut self) -> anyhow::Result<()> {
        self.swapchain.destroy(&self.ctx);
        if let Some(mesh) = self.mesh.take() {
            // SAFETY: every submission that used it was waited for.
            unsafe { mesh.destroy(&self.ctx) };
        }
        if let Some(material) = self.material.take() {
            // SAFETY: every submission that used it was waited for.
            unsafe { material.destroy(&self.ctx) };
        }
        if let Some(hatcher) = self.hatcher.take() {
            // SAFETY: the device is idle here.
            unsafe { hatcher.destroy(&self.ctx) };
        }
        if let Some(surface) = self.surface.take() {
            // SAFETY: the device is idle here.
            unsafe { surface.destroy(&self.ctx) };
        }
        // SAFETY: every submission that used it was waited for.
        unsafe { self.timer.destroy(&self.ctx) };
        super::check_validation(&self.ctx)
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
                viewer.resizes += 1;
                viewer.swapchain.resized();
                Ok(())
            }
            WindowEvent::RedrawRequested => {
                if let Some(n) = self.args.resize_test {
                    viewer.resize_test(n, (self.args.width, self.args.height));
                }
                let last = self.args.frames.is_some_and(|n| viewer.frames + 1 >= n);
                let shot = if last {
                    self.args.screenshot.as_deref()
                } else {
                    None
                };
                let lose = self.args.lose_device_at == Some(viewer.frames);
                let r = viewer.draw(shot, lose);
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
                viewer.controls.zoom = zoom_by(viewer.controls.zoom, 0.25 * steps);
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

/// Checks the options before a window opens.
fn check_args(args: &ViewArgs) -> anyhow::Result<()> {
    super::check_range("--width", args.width, 1, super::MAX_SIDE, " pixels")?;
    super::check_range("--height", args.height, 1, super::MAX_SIDE, " pixels")?;
    if args.frames == Some(0) {
        bail!("invalid --frames 0: expected at least 1");
    }
    if let Some(path) = &args.screenshot {
        if args.frames.is_none() {
            bail!("--screenshot saves the last frame of a scripted run: give --frames too");
        }
        super::check_output("--screenshot", path, Some("png"))?;
    }
    Ok(())
}

/// A private runtime folder, removed on drop, set as `XDG_RUNTIME_DIR` when that is
/// unset or not a folder: the window-system libraries otherwise print "error:
/// XDG_RUNTIME_DIR is invalid" on every run.
struct RuntimeDir(Option<PathBuf>);

impl RuntimeDir {
    fn ensure() -> Self {
        let var = "XDG_RUNTIME_DIR";
        if std::env::var_os(var).is_some_and(|d| Path::new(&d).is_dir()) {
            return RuntimeDir(None);
        }
        let dir = std::env::temp_dir().join(format!("rptam-runtime-{}", std::process::id()));
        let mut builder = std::fs::DirBuilder::new();
        #[cfg(unix)]
        std::os::unix::fs::DirBuilderExt::mode(&mut builder, 0o700);
        if builder.create(&dir).is_err() {
            return RuntimeDir(None);
        }
        // Before any other thread exists: the viewer starts none before this.
        std::env::set_var(var, &dir);
        let _ = MADE_RUNTIME_DIR.set(dir.clone());
        RuntimeDir(Some(dir))
    }
}

/// The runtime folder [`RuntimeDir::ensure`] made, for [`lost_x_connection`],
/// which ends the process without dropping it.
static MADE_RUNTIME_DIR: std::sync::OnceLock<PathBuf> = std::sync::OnceLock::new();

/// Installs [`lost_x_connection`] as Xlib's handler of a broken connection. Xlib's
/// own one prints "X connection to :N broken" and exits from inside whichever call
/// noticed it, before winit's panic (caught by [`run_guarded`]) can report it.
#[cfg(all(unix, not(target_vendor = "apple")))]
fn handle_lost_x_connection() {
    static XLIB: std::sync::OnceLock<Option<x11_dl::xlib::Xlib>> = std::sync::OnceLock::new();
    // Without libX11 there is no X connection to lose.
    if let Some(xlib) = XLIB.get_or_init(|| x11_dl::xlib::Xlib::open().ok()) {
        // SAFETY: the handler is a plain function that never returns, and the
        // library stays loaded (held in `XLIB`, and by winit).
        unsafe { (xlib.XSetIOErrorHandler)(Some(lost_x_connection)) };
    }
}

/// Xlib's handler of a broken connection: the tool's error message and exit code,
/// and its runtime folder removed. Xlib ends the process when a handler returns,
/// so this one exits itself. (Also after a winit panic that [`run_guarded`]
/// catches: dropping the event loop closes the display, which fires this, so its
/// message replaces winit's.)
#[cfg(all(unix, not(target_vendor = "apple")))]
unsafe extern "C" fn lost_x_connection(_display: *mut x11_dl::xlib::Display) -> std::ffi::c_int {
    use std::io::Write as _;
    let _ = writeln!(
        std::io::stderr(),
        "error: lost the connection to the window system: the X server closed it"
    );
    if let Some(dir) = MADE_RUNTIME_DIR.get() {
        let _ = std::fs::remove_dir_all(dir);
    }
    std::process::exit(1)
}

impl Drop for RuntimeDir {
    fn drop(&mut self) {
        if let Some(dir) = &self.0 {
            let _ = std::fs::remove_dir_all(dir);
        }
    }
}

/// Runs the event loop. winit panics when its connection to the X server breaks
/// (the server ended, the window was killed), in calls such as `set_title`: that
/// panic becomes an error with winit's message instead of a crash.
fn run_guarded(event_loop: EventLoop<()>, app: &mut App<'_>) -> anyhow::Result<()> {
    let message = std::sync::Arc::new(std::sync::Mutex::new(None::<String>));
    let slot = message.clone();
    let previous = std::panic::take_hook();
    std::panic::set_hook(Box::new(move |info| {
        if info.location().is_some_and(|l| l.file().contains("winit")) {
            if let Ok(mut m) = slot.lock() {
                let payload = info.payload();
                let text = payload
                    .downcast_ref::<&str>()
                    .map(|s| s.to_string())
                    .or_else(|| payload.downcast_ref::<String>().cloned());
                *m = Some(text.unwrap_or_else(|| "(no message)".into()));
            }
        } else {
            previous(info);
        }
    }));
    let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| event_loop.run_app(app)));
    // Back to the default hook (the only one the tool installs).
    drop(std::panic::take_hook());
    match result {
        Ok(r) => r.context("the event loop failed"),
        Err(panic) => {
            let m = message.lock().ok().and_then(|mut m| m.take());
            match m {
                Some(m) => bail!("lost the connection to the window system: {m}"),
                None => std::panic::resume_unwind(panic),
            }
        }
    }
}

pub fn run(gpu: &GpuArgs, args: &ViewArgs) -> anyhow::Result<()> {
    check_args(args)?;
    gpu.desc()?;
    let _runtime = RuntimeDir::ensure();
    #[cfg(all(unix, not(target_vendor = "apple")))]
    handle_lost_x_connection();
    let event_loop = EventLoop::new()
        .context("cannot connect to a window system (is DISPLAY or WAYLAND_DISPLAY set?)")?;
    let mut app = App {
        gpu,
        args,
        viewer: None,
        error: None,
    };
    if let Err(lost) = run_guarded(event_loop, &mut app) {
        // The window system is gone: its objects (the surface) cannot be destroyed
        // through it any more, and the process ends now anyway.
        std::mem::forget(app.viewer.take());
        return Err(lost);
    }
    let (frames, resizes) = app
        .viewer
        .as_ref()
        .map_or((0, 0), |v| (v.frames, v.resizes));
    let teardown = app.viewer.take().map_or(Ok(()), Viewer::destroy);
    match (app.error, teardown) {
        (Some(e), Err(t)) => return Err(e.context(format!("and after it, {t:#}"))),
        (Some(e), Ok(())) | (None, Err(e)) => return Err(e),
        (None, Ok(())) => {}
    }
    println!("viewer closed after {frames} frames, {resizes} resizes");
    Ok(())
}
