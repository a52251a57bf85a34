//! What the user has chosen in the viewer, and how keys and the mouse change it.

use rptam::hatch::{HatchSettings, ShadingPath};
use rptam::names::Named;
use rptam::outline::Outline;
use rptam::scene::{MAX_ZOOM, MIN_ZOOM};
use rptam::style::{Preset, Style, StyleLook};
use winit::dpi::PhysicalPosition;
use winit::event::MouseScrollDelta;
use winit::keyboard::{Key, NamedKey};

const SEED_CHOICES: [u64; 3] = [16, 64, 256];
/// The fractions of strokes in transition the `I` key cycles through (interleaved fading).
const INTERLEAVE_CHOICES: [f64; 4] = [0.125, 0.25, 0.5, 1.0];

/// `zoom` moved by `octaves`, kept within the models' zoom range.
pub(super) fn zoom_by(zoom: f64, octaves: f64) -> f64 {
    (zoom + octaves).clamp(MIN_ZOOM, MAX_ZOOM)
}

/// What the user has chosen.
pub(super) struct Controls {
    pub(super) preset: Preset,
    pub(super) seeds: u64,
    pub(super) layers: u32,
    pub(super) settings: HatchSettings,
    /// The outline the `O` key turns back on.
    pub(super) outline: Outline,
    pub(super) yaw: f64,
    pub(super) pitch: f64,
    pub(super) zoom: f64,
    pub(super) dragging: bool,
    pub(super) last_cursor: Option<(f64, f64)>,
}

impl Controls {
    pub(super) fn style(&self) -> anyhow::Result<(Style, StyleLook)> {
        let (mut style, look) = self.preset.style(self.seeds, 1)?;
        style.layers.truncate(self.layers.max(1) as usize);
        Ok((style, look))
    }

    /// Applies a pressed key (`Esc` is the event loop's).
    pub(super) fn key(&mut self, key: &Key) -> anyhow::Result<()> {
        let c = self;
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

    /// The cursor moved: while dragging, orbit the camera.
    pub(super) fn cursor_moved(&mut self, position: PhysicalPosition<f64>) {
        if let (true, Some((x, y))) = (self.dragging, self.last_cursor) {
            self.yaw -= (position.x - x) * 0.01;
            self.pitch += (position.y - y) * 0.01;
        }
        self.last_cursor = Some((position.x, position.y));
    }

    /// The wheel turned: zoom by a quarter octave per line.
    pub(super) fn scroll(&mut self, delta: MouseScrollDelta) {
        let steps = match delta {
            MouseScrollDelta::LineDelta(_, y) => f64::from(y),
            MouseScrollDelta::PixelDelta(p) => p.y / 40.0,
        };
        self.zoom = zoom_by(self.zoom, 0.25 * steps);
    }
}
