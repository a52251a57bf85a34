//! Everything about a frame that is not the style or the camera ([`HatchSettings`]),
//! with the option types it holds: the shading path, the tone curve and the outline.
//! GPU-free: the passes, the engine, the calibration and the references all read it.

use crate::gpu::layout::{Fade, LodMode, Modulate};
use crate::method::coverage::CoverageDesc;
use crate::method::style::{Outline, StyleLook};

use crate::util::error::{Error, Result};
use crate::util::names::named;

/// Which seeds a pixel evaluates.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize)]
pub enum ShadingPath {
    /// Every seed of every layer.
    BruteForce,
    /// Only the seeds listed by the coverage texture.
    Coverage,
}

named!(ShadingPath, "shading path", {
    BruteForce => "brute-force",
    Coverage => "coverage",
});

/// Everything about a frame that is not the style or the camera.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HatchSettings {
    /// Brute force or coverage.
    pub path: ShadingPath,
    /// Level-of-detail method.
    pub lod: LodMode,
    /// Fading over tone.
    pub tone_fade: Fade,
    /// Fading over level of detail.
    pub lod_fade: Fade,
    /// What fading modulates.
    pub modulate: Modulate,
    /// Fraction of a layer's strokes in transition for [`Fade::Interleaved`]
    /// (0..=1; one stroke at least).
    pub interleave: f64,
    /// Calibrated tones (mean ink equals the target tone) or raw tone fractions.
    pub tone_curve: ToneCurve,
    /// With calibrated tones: a flat wash under the strokes for the tones beyond
    /// what the strokes reach, so that tone 1 is full ink.
    pub tone_fill: bool,
    /// Coverage texture parameters (coverage path only).
    pub coverage: CoverageDesc,
    /// Direction towards the light (world space; normalised here).
    pub light_dir: [f64; 3],
    /// Ambient light in [0, 1].
    pub ambient: f64,
    /// Base color factor (rgb) of the material.
    pub base_color: [f64; 3],
    /// Specular highlight (Blinn-Phong) strength (0: none) and exponent: where it
    /// brightens the light to 1 the paper stays white.
    pub specular: [f64; 2],
    /// Largest |M| (nesting level); deeper levels are clamped.
    pub level_limit: f64,
    /// Silhouette and crease lines drawn with the hatching (`None`: none, and no
    /// outline pass).
    pub outline: Option<Outline>,
    /// Lay down the draw's depth first with the paper-white pass, so that the
    /// hatching shader runs once per visible pixel instead of for every fragment
    /// that passes the depth test when it is drawn (hidden back faces and parts
    /// drawn before what covers them). The image is the same: the hatching pass's
    /// `LESS_OR_EQUAL` test passes exactly where the pre-pass left the nearest
    /// depth. Frames with outlines do not use it, nor frames whose draw carries an
    /// overdraw estimate ([`crate::scene::mesh::MeshIo::overdraw`], as view meshes do)
    /// by which it does not pay (`crate::engine::prepass_pays`).
    pub depth_prepass: bool,
    /// Approximations that trade error for time (none by default: exact).
    pub shortcuts: Shortcuts,
}

/// Approximations that trade error for time, off by default: then the coverage
/// path draws exactly what brute force draws. Their error is measured against the
/// f64 reference (which knows nothing of them) by `rptam bench --sweep`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Shortcuts {
    /// On the coverage path, at most this many listed candidates per layer and
    /// pixel: the lowest IDs of the texel's list are kept, the highest dropped
    /// (1..=1024; `None`: every listed candidate). Brute force ignores it.
    pub candidate_cap: Option<u32>,
    /// A pixel skips its remaining layers once its ink reaches this at a layer's
    /// start, i.e. its paper brightness is at most 1 - this (0 < ink <= 1;
    /// `None`: never). Both paths stop at the same layer, so they still agree.
    pub saturation: Option<f64>,
}

/// The largest [`Shortcuts::candidate_cap`] (the most seeds a layer may have).
pub const MAX_CANDIDATE_CAP: u32 = 1024;

impl Shortcuts {
    /// Checks the values.
    pub fn validate(&self) -> Result<()> {
        if let Some(cap) = self.candidate_cap {
            if !(1..=MAX_CANDIDATE_CAP).contains(&cap) {
                return Err(Error::invalid(
                    "candidate cap",
                    format!("{cap} is outside 1..={MAX_CANDIDATE_CAP}"),
                ));
            }
        }
        if let Some(ink) = self.saturation {
            if !(ink > 0.0 && ink <= 1.0) {
                return Err(Error::invalid(
                    "saturation",
                    format!("{ink} is outside 0 < ink <= 1"),
                ));
            }
        }
        Ok(())
    }

    /// The GPU's candidate cap (`u32::MAX`: none).
    pub fn shader_candidate_cap(&self) -> u32 {
        self.candidate_cap.unwrap_or(u32::MAX)
    }

    /// The GPU's stop brightness: 1 - the saturation ink (-1: never stop).
    pub fn shader_stop_brightness(&self) -> f32 {
        self.saturation.map_or(-1.0, |ink| (1.0 - ink) as f32)
    }
}

impl Default for HatchSettings {
    fn default() -> Self {
        let look = StyleLook::default();
        Self {
            path: ShadingPath::Coverage,
            lod: LodMode::Derivatives,
            tone_fade: look.tone_fade,
            lod_fade: look.lod_fade,
            modulate: look.modulate,
            interleave: look.interleave,
            tone_curve: ToneCurve::Calibrated,
            tone_fill: look.tone_fill,
            coverage: CoverageDesc::default(),
            light_dir: [0.3, -0.5, 0.8],
            ambient: 0.15,
            base_color: [0.8, 0.8, 0.8],
            specular: [0.5, 24.0],
            level_limit: 60.0,
            outline: None,
            depth_prepass: true,
            shortcuts: Shortcuts::default(),
        }
    }
}

impl HatchSettings {
    /// Takes the fading, modulation and (where the style sets them) lighting and
    /// outline of a style's look.
    pub fn apply_look(&mut self, look: &StyleLook) {
        if look.outline.is_some() {
            self.outline = look.outline;
        }
        self.tone_fade = look.tone_fade;
        self.lod_fade = look.lod_fade;
        self.modulate = look.modulate;
        self.interleave = look.interleave;
        self.tone_fill = look.tone_fill;
        if let Some(l) = look.light_dir {
            self.light_dir = l;
        }
        if let Some(a) = look.ambient {
            self.ambient = a;
        }
    }

    /// The light direction, normalised (falls back to +z for a zero vector).
    pub fn light(&self) -> [f64; 3] {
        let [x, y, z] = self.light_dir;
        let len = (x * x + y * y + z * z).sqrt();
        if len > 0.0 && len.is_finite() {
            [x / len, y / len, z / len]
        } else {
            [0.0, 0.0, 1.0]
        }
    }
}

/// Whether tones are calibrated.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, serde::Serialize)]
pub enum ToneCurve {
    /// Mean ink equals the target tone (as far as the style can reach).
    #[default]
    Calibrated,
    /// Tone fractions drive the fading directly (uncalibrated).
    Raw,
}

named!(ToneCurve, "tone curve", {
    Calibrated => "calibrated",
    Raw => "raw",
});
