//! The winit event loop of the viewer.

use anyhow::{bail, Context as _};
use winit::application::ApplicationHandler;
use winit::event::{ElementState, MouseButton, WindowEvent};
use winit::event_loop::{ActiveEventLoop, EventLoop};
use winit::keyboard::{Key, NamedKey};
use winit::window::WindowId;

use super::viewer::Viewer;
use super::ViewArgs;
use crate::cli::GpuArgs;

pub(super) struct App<'a> {
    pub(super) gpu: &'a GpuArgs,
    pub(super) args: &'a ViewArgs,
    pub(super) viewer: Option<Viewer>,
    pub(super) error: Option<anyhow::Error>,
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
                if let Some(px) = self.args.drag_test {
                    viewer.controls.drag_by(px);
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
                    viewer.controls.key(&event.logical_key)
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
                viewer.controls.cursor_moved(position);
                Ok(())
            }
            WindowEvent::MouseWheel { delta, .. } => {
                viewer.controls.scroll(delta);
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

/// Runs the event loop. winit panics when its connection to the X server breaks
/// (the server ended, the window was killed), in calls such as `set_title`: that
/// panic becomes an error with winit's message instead of a crash.
pub(super) fn run_guarded(event_loop: EventLoop<()>, app: &mut App<'_>) -> anyhow::Result<()> {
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
