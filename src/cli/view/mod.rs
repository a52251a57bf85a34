//! `rptam view`: an interactive window (winit + a Vulkan swapchain).
//!
//! Drag to orbit, scroll to zoom (from 2^-24 to 2^40, the range where f64 resolves
//! the pixels: the mesh is drawn camera-relative, see `rptam::view_mesh`; a moved
//! camera's view is written into the buffers held, `rptam::engine::HeldView`, as
//! `render` does),
//! keys switch the style:
//! `1`/`2`/`3` presets, `L` layer count, `S` seeds per layer, `T`/`D` tone and
//! level-of-detail fading, `I` the interleaved fraction, `M` what fading modulates,
//! `C` calibrated vs raw tones, `F` the fill, `B` brute force vs coverage, `O`
//! outlines on or off, `V` the camera (the orbit camera, then each of a glTF
//! file's cameras it can look through, as `render --camera` does), `Esc` quits.
//! The title bar shows the GPU time of each pass and the camera.
//!
//! The files: [`viewer`] holds the window and the Vulkan objects and draws a
//! frame, [`controls`] what the user has chosen and how keys and the mouse change
//! it, [`app`] the winit event loop, [`window_system`] the runtime folder and the
//! handler of a lost X connection.

mod app;
mod controls;
mod viewer;
mod window_system;

use std::path::PathBuf;

use anyhow::{bail, Context as _};
use clap::Args;
use rptam::style::Preset;
use winit::event_loop::EventLoop;

use self::app::{run_guarded, App};
use self::viewer::Viewer;
#[cfg(all(unix, not(target_vendor = "apple")))]
use self::window_system::handle_lost_x_connection;
use self::window_system::RuntimeDir;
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
    /// A model with animations: the one to play, by name or index (default: the
    /// file's first). Space plays and pauses, the left and right arrows scrub,
    /// Home restarts.
    #[arg(long, value_name = "NAME|INDEX")]
    animation: Option<String>,
    /// Start the animation paused at T seconds (-1e9 to 1e9); without it, it
    /// plays from its start.
    #[arg(long, value_parser = super::finite, allow_negative_numbers = true, value_name = "T")]
    time: Option<f64>,
    /// glTF models: start looking through the file's camera N (0 to the count -
    /// 1; as `render --camera N`); the V key cycles the orbit camera and the
    /// file's cameras in either case, and the mouse and arrows move only the
    /// orbit camera.
    #[arg(long, value_name = "N")]
    camera: Option<usize>,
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
    /// Testing: press these keys (characters, as typed) before the first frame
    /// (tests/viewer.rs).
    #[arg(long, hide = true, value_name = "KEYS")]
    press_keys: Option<String>,
    /// Testing: before each frame, drag the mouse PX pixels to the right (the
    /// first frame puts the button down), orbiting the camera as a user's drag
    /// does (tests/viewer.rs).
    #[arg(long, hide = true, value_parser = super::finite, allow_negative_numbers = true, value_name = "PX")]
    drag_test: Option<f64>,
    /// Testing: fail frame N as a lost device fails it (ERROR_DEVICE_LOST), since
    /// no driver can be made to lose one on demand (tests/viewer.rs).
    #[arg(long, hide = true, value_name = "N")]
    lose_device_at: Option<u32>,
}

/// Checks the options before a window opens.
fn check_args(args: &ViewArgs) -> anyhow::Result<()> {
    super::check_range("--width", args.width, 1, super::MAX_SIDE, " pixels")?;
    super::check_range("--height", args.height, 1, super::MAX_SIDE, " pixels")?;
    if let Some(t) = args.time {
        super::check_range("--time", t, -1e9, 1e9, " seconds")?;
    }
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

/// Runs `rptam view`.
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
    let (frames, resizes, builds, moves) = app.viewer.as_ref().map_or((0, 0, 0, 0), |v| {
        (
            v.frames,
            v.resizes,
            v.view.view_builds(),
            v.view.view_moves(),
        )
    });
    let teardown = app.viewer.take().map_or(Ok(()), Viewer::destroy);
    match (app.error, teardown) {
        (Some(e), Err(t)) => return Err(e.context(format!("and after it, {t:#}"))),
        (Some(e), Ok(())) | (None, Err(e)) => return Err(e),
        (None, Ok(())) => {}
    }
    println!(
        "viewer closed after {frames} frames, {resizes} resizes; view meshes: {builds} built, {moves} moved"
    );
    Ok(())
}
