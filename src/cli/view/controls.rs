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

/// Where the model's animation is: `Space` plays and pauses it, the left and
/// right arrows scrub by a twentieth of its length (pausing it), `Home` goes back
/// to its start; playing, it loops.
pub(super) struct Playback {
    pub(super) animation: usize,
    pub(super) start: f64,
    pub(super) end: f64,
    pub(super) time: f64,
    pub(super) playing: bool,
    /// When `time` was last advanced while playing.
    pub(super) clock: Option<std::time::Instant>,
}

impl Playback {
    /// Advances a playing animation by the wall-clock time since the last call,
    /// looping from its end to its start.
    pub(super) fn advance(&mut self) {
        let now = std::time::Instant::now();
        if self.playing {
            if let Some(last) = self.clock {
                let length = self.end - self.start;
                let t = self.time + (now - last).as_secs_f64();
                self.time = if length > 0.0 && t > self.end {
                    self.start + (t - self.start) % length
                } else {
                    t.min(self.end)
                };
            }
            self.clock = Some(now);
        } else {
            self.clock = None;
        }
    }

    fn scrub(&mut self, steps: f64) {
        self.playing = false;
        let step = (self.end - self.start) / 20.0;
        self.time = (self.time + steps * step).clamp(self.start, self.end);
    }
}

/// What the user has chosen.
pub(super) struct Controls {
    /// The model's animation, if it has one.
    pub(super) playback: Option<Playback>,
    pub(super) preset: Preset,
    pub(super) seeds: u64,
    pub(super) layers: u32,
    pub(super) settings: HatchSettings,
    /// The outline the `O` key turns back on.
    pub(super) outline: Outline,
    pub(super) yaw: f64,
    pub(super) pitch: f64,
    pub(super) zoom: f64,
    /// The file's camera the view is through (`None`: the orbit camera, which
    /// dragging, the wheel and the up and down arrows move; they leave a file's
    /// camera where its node puts it).
    pub(super) camera: Option<usize>,
    /// The file's cameras the viewer can look through (`V` cycles the orbit
    /// camera and these), in the file's order.
    pub(super) cameras: Vec<usize>,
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
                "v" | "V" => c.camera = c.next_camera(),
                "b" | "B" => {
                    c.settings.path = if c.settings.path == ShadingPath::Coverage {
                        ShadingPath::BruteForce
                    } else {
                        ShadingPath::Coverage
                    }
                }
                _ => {}
            },
            Key::Named(NamedKey::Space) => {
                if let Some(p) = &mut c.playback {
                    p.playing = !p.playing;
                }
            }
            Key::Named(NamedKey::ArrowLeft) => {
                if let Some(p) = &mut c.playback {
                    p.scrub(-1.0);
                }
            }
            Key::Named(NamedKey::ArrowRight) => {
                if let Some(p) = &mut c.playback {
                    p.scrub(1.0);
                }
            }
            Key::Named(NamedKey::Home) => {
                if let Some(p) = &mut c.playback {
                    p.time = p.start;
                }
            }
            Key::Named(NamedKey::ArrowUp) if c.camera.is_none() => c.zoom = zoom_by(c.zoom, 0.25),
            Key::Named(NamedKey::ArrowDown) if c.camera.is_none() => {
                c.zoom = zoom_by(c.zoom, -0.25)
            }
            _ => {}
        }
        Ok(())
    }

    /// The camera `V` switches to: the orbit camera, then each usable camera of
    /// the file in turn, then the orbit camera again.
    fn next_camera(&self) -> Option<usize> {
        let at = match self.camera {
            None => 0,
            Some(k) => self
                .cameras
                .iter()
                .position(|&c| c == k)
                .map_or(0, |i| i + 1),
        };
        self.cameras.get(at).copied()
    }

    /// The cursor moved: while dragging, orbit the camera (the orbit camera's;
    /// a file's camera stays).
    pub(super) fn cursor_moved(&mut self, position: PhysicalPosition<f64>) {
        if let (true, Some((x, y)), None) = (self.dragging, self.last_cursor, self.camera) {
            self.yaw -= (position.x - x) * 0.01;
            self.pitch += (position.y - y) * 0.01;
        }
        self.last_cursor = Some((position.x, position.y));
    }

    /// `--drag-test`: the mouse dragged `px` pixels to the right, with the button
    /// down (the first call puts it down where the cursor is, or at the corner).
    pub(super) fn drag_by(&mut self, px: f64) {
        self.dragging = true;
        let (x, y) = self.last_cursor.unwrap_or_default();
        self.cursor_moved(PhysicalPosition::new(x + px, y));
    }

    /// The wheel turned: zoom the orbit camera by a quarter octave per line.
    pub(super) fn scroll(&mut self, delta: MouseScrollDelta) {
        if self.camera.is_some() {
            return;
        }
        let steps = match delta {
            MouseScrollDelta::LineDelta(_, y) => f64::from(y),
            MouseScrollDelta::PixelDelta(p) => p.y / 40.0,
        };
        self.zoom = zoom_by(self.zoom, 0.25 * steps);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn controls(cameras: Vec<usize>) -> Controls {
        Controls {
            playback: None,
            preset: Preset::Pencil,
            seeds: 64,
            layers: 4,
            settings: HatchSettings::default(),
            outline: Outline::default(),
            yaw: 0.0,
            pitch: 0.0,
            zoom: 0.0,
            camera: None,
            cameras,
            dragging: false,
            last_cursor: None,
        }
    }

    /// `V` goes from the orbit camera through the file's usable cameras (here 0
    /// and 2: camera 1 could not be used) and back; a file's camera does not move
    /// with the mouse, the wheel or the arrows, the orbit camera does.
    #[test]
    fn v_cycles_the_orbit_camera_and_the_files_cameras() {
        let mut c = controls(vec![0, 2]);
        let v = Key::Character("v".into());
        let mut seen = vec![c.camera];
        for _ in 0..3 {
            c.key(&v).unwrap();
            seen.push(c.camera);
        }
        assert_eq!(seen, [None, Some(0), Some(2), None]);
        c.key(&v).unwrap();
        c.dragging = true;
        c.cursor_moved(PhysicalPosition::new(0.0, 0.0));
        c.cursor_moved(PhysicalPosition::new(50.0, 20.0));
        c.scroll(MouseScrollDelta::LineDelta(0.0, 2.0));
        c.key(&Key::Named(NamedKey::ArrowUp)).unwrap();
        assert_eq!((c.yaw, c.pitch, c.zoom), (0.0, 0.0, 0.0));
        c.key(&v).unwrap();
        c.key(&v).unwrap();
        assert_eq!(c.camera, None);
        c.cursor_moved(PhysicalPosition::new(60.0, 20.0));
        c.scroll(MouseScrollDelta::LineDelta(0.0, 2.0));
        assert!(c.yaw != 0.0 && c.zoom == 0.5, "{} {}", c.yaw, c.zoom);
        // A model without cameras: V stays on the orbit camera.
        let mut none = controls(Vec::new());
        none.key(&v).unwrap();
        assert_eq!(none.camera, None);
    }
}
