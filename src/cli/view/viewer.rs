//! The viewer's window and Vulkan objects, and the drawing of one frame.

use std::path::Path;

use anyhow::Context as _;
use ash::vk;
use rptam::camera::KEY_LIGHT;
use rptam::gpu::attachment::{self, Attachments, ColorUse};
use rptam::gpu::{target, Buffer, BufferDesc, Context, GpuTimer, Image, Swapchain};
use rptam::hatch::{HatchSettings, Hatcher, HatcherDesc, HeldView, ShadingPath};
use rptam::material::GpuBaseColor;
use rptam::names::Named;
use rptam::scene::{Scene, SceneSource};
use rptam::view_mesh::WorldMesh;
use winit::event_loop::ActiveEventLoop;
use winit::window::Window;

use super::controls::{Controls, Playback};
use super::ViewArgs;
use crate::cli::GpuArgs;

/// The window and every Vulkan object of the viewer.
pub(super) struct Viewer {
    ctx: Context,
    /// Made from `window`: destroyed before it (`destroy`).
    pub(super) swapchain: Swapchain,
    pub(super) window: Window,
    timer: GpuTimer,
    /// Made on the first frame, for the swapchain's format.
    hatcher: Option<Hatcher>,
    /// The outline surface, made for the swapchain's extent by the first outlined
    /// frame (and again when the extent changes).
    surface: Option<Image>,
    /// The model in f64, from which the camera-relative mesh is made whenever the
    /// camera, style or level limit changes.
    world: WorldMesh,
    /// The view mesh of the last frame, in buffers rewritten once the GPU has
    /// finished the frame that drew it, as `render` does ([`HeldView`]: drawn
    /// again for the same camera, style and level limit; for a moved camera only
    /// the shared vertices' positions, the pieces and the indices written).
    pub(super) view: HeldView,
    /// The model's base colour textures, if it has any.
    material: Option<GpuBaseColor>,
    scene: Scene,
    /// The animation time `world` is posed at (`None`: the rest pose).
    posed_at: Option<f64>,
    pub(super) controls: Controls,
    pub(super) frames: u32,
    /// Redraws asked for (shown or not: a minimized window shows none).
    redraws: u32,
    /// Resize events received.
    pub(super) resizes: u32,
    last_times: [f64; 4],
}

impl Viewer {
    pub(super) fn new(
        event_loop: &ActiveEventLoop,
        gpu: &GpuArgs,
        args: &ViewArgs,
    ) -> anyhow::Result<Self> {
        let scene = Scene::load(&match &args.model {
            Some(path) => SceneSource::Gltf {
                path: path.clone(),
                options: args.gltf.load_options(gpu.budget().limit()),
            },
            None => SceneSource::Teapot { level: 12 },
        })?;
        if let Some(note) = crate::cli::charts_note(&scene) {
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
        let outline = crate::cli::render::outline_option(
            None,
            args.outline,
            args.outline_width,
            args.crease_deg,
        )?;
        let material = match &scene.textures {
            Some(t) => Some(GpuBaseColor::new(&ctx, t, "base colour")?),
            None => None,
        };
        let settings = HatchSettings {
            base_color: scene.base_color,
            outline,
            ambient: 0.25,
            ..HatchSettings::default()
        };
        let playback = match &scene.rig {
            Some(rig) if !rig.animations().is_empty() => {
                let model = args
                    .model
                    .as_ref()
                    .map_or(String::new(), |m| m.display().to_string());
                let a = rig
                    .find(args.animation.as_deref().unwrap_or("0"))
                    .map_err(|e| anyhow::anyhow!("{model}: --animation: {e}"))?;
                let (start, end) = (rig.animations()[a].start, rig.animations()[a].end);
                Some(Playback {
                    animation: a,
                    start,
                    end,
                    time: args.time.unwrap_or(start),
                    playing: args.time.is_none(),
                    clock: None,
                })
            }
            _ => {
                if args.animation.is_some() || args.time.is_some() {
                    anyhow::bail!(
                        "--animation and --time play a model's animation: this one has none"
                    );
                }
                None
            }
        };
        // The file's cameras the viewer can look through (`V`); the others are
        // named with the reason, and --camera of one is refused.
        let mut cameras = Vec::new();
        for k in 0..scene.cameras.len() {
            match scene.file_camera(k, args.width, args.height) {
                Ok(_) => cameras.push(k),
                Err(e) if args.camera == Some(k) => {
                    return Err(anyhow::Error::new(e).context(format!(
                        "--camera {k} of {}",
                        args.model
                            .as_deref()
                            .unwrap_or(Path::new("the model"))
                            .display()
                    )))
                }
                Err(e) => eprintln!("note: V skips camera {k}: {e}"),
            }
        }
        if let Some(k) = args.camera {
            if k >= scene.cameras.len() {
                anyhow::bail!(
                    "invalid --camera {k}: the model has {} camera(s){}",
                    scene.cameras.len(),
                    if scene.cameras.is_empty() {
                        String::new()
                    } else {
                        format!("; expected 0 to {}", scene.cameras.len() - 1)
                    }
                );
            }
        }
        let mut controls = Controls {
            playback,
            preset: args.preset,
            seeds: args.seeds,
            layers: 4,
            settings,
            outline: outline.unwrap_or_default(),
            yaw: 0.0,
            pitch: 0.0,
            zoom: 0.0,
            camera: args.camera,
            cameras,
            dragging: false,
            last_cursor: None,
        };
        for ch in args.press_keys.as_deref().unwrap_or("").chars() {
            controls.key(&winit::keyboard::Key::Character(ch.to_string().into()))?;
        }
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
            view: HeldView::default(),
            material,
            scene,
            posed_at: None,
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
        ) + &self.camera_title() + &c.playback.as_ref().map_or(String::new(), |p| {
            format!(
                " | t {:.2} of {:.2} to {:.2} s{}",
                p.time,
                p.start,
                p.end,
                if p.playing { "" } else { ", paused (Space)" }
            )
        })
    }

    /// The title's part on the camera: which one the view is through, where the
    /// file has cameras to switch to.
    fn camera_title(&self) -> String {
        let c = &self.controls;
        match c.camera {
            None if c.cameras.is_empty() => String::new(),
            None => format!(" | orbit camera (V: the file's {})", c.cameras.len()),
            Some(k) => {
                let kind = match self.scene.cameras.get(k).map(|c| &c.projection) {
                    Some(rptam::model::cameras::Projection::Orthographic { .. }) => "orthographic",
                    _ => "perspective",
                };
                format!(" | file camera {k} ({kind}; V: next)")
            }
        }
    }

    /// Renders and presents one frame; with `screenshot`, also saves it. With
    /// `lose_device` the frame fails as on a lost device (`--lose-device-at`).
    pub(super) fn draw(
        &mut self,
        screenshot: Option<&Path>,
        lose_device: bool,
    ) -> anyhow::Result<()> {
        let (style, _) = self.controls.style()?;
        // The animation's pose: the f64 model posed again when its time moved.
        if let Some(p) = &mut self.controls.playback {
            p.advance();
            if self.posed_at != Some(p.time) {
                if let Some((mesh, positions)) = self.scene.posed(Some(p.animation), p.time) {
                    // A new world mesh: its views are built anew (`HeldView` tells
                    // world meshes apart).
                    self.world =
                        WorldMesh::with_positions(&mesh, &positions, glam::DMat4::IDENTITY)?;
                }
                self.posed_at = Some(p.time);
            }
        }
        let size = self.window.inner_size();
        let window_size = vk::Extent2D {
            width: size.width,
            height: size.height,
        };
        let material = self.material.as_ref().map(GpuBaseColor::io);
        let (ctx, hatcher_slot, timer) = (&self.ctx, &mut self.hatcher, &self.timer);
        let surface_slot = &mut self.surface;
        let (scene, controls, world, held) =
            (&self.scene, &self.controls, &self.world, &mut self.view);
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
                let camera = match controls.camera {
                    Some(k) => scene.file_camera(k, extent.width, extent.height)?,
                    None => scene.camera(
                        extent.width,
                        extent.height,
                        controls.zoom,
                        controls.yaw,
                        controls.pitch,
                    ),
                };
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
                // The one path of every mesh, as `render` draws it: camera-relative,
                // drawn again while the camera, the style and the level limit are
                // the same, else a moved view written into the buffers held (or
                // a view built where it has another layout or needs more room).
                // SAFETY: `present_frame` waited for the previous frame, the last
                // to draw the view mesh held.
                let (draw, camera, _) = unsafe {
                    held.prepare_world(
                        ctx,
                        world,
                        material,
                        &style,
                        &camera,
                        controls.settings.level_limit,
                    )?
                };
                // The key light of this view, as `render` lights a model.
                let settings = HatchSettings {
                    light_dir: camera.view_to_world(KEY_LIGHT),
                    ..controls.settings
                };
                // SAFETY: `present_frame` waited for the previous frame (slot 0).
                let prepared =
                    unsafe { hatcher.prepare(ctx, 0, &draw, &style, &camera, &settings)? };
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
            crate::cli::interrupt::save_png(&img, path)?;
        }
        ctx.check_validation()
            .context("the validation layer reported problems")?;
        self.frames += 1;
        Ok(())
    }

    /// One step of `--resize-test`: a new size for each of the first `n` redraws
    /// (shrinking and growing by up to 45 pixels), then minimize, then restore.
    pub(super) fn resize_test(&mut self, n: u32, (width, height): (u32, u32)) {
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
    pub(super) fn destroy(mut self) -> anyhow::Result<()> {
        self.swapchain.destroy(&self.ctx);
        // SAFETY: every submission that used it was waited for.
        unsafe { std::mem::take(&mut self.view).destroy(&self.ctx) };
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
        crate::cli::check_validation(&self.ctx)
    }
}
