//! The CPU mirror of the hatching shader (`shaders/include/hatching.glsl`), in f64:
//! a surface point's tone, its level of detail, each layer's fading and strokes.
//! The references (`crate::reference`) shade every pixel with it and the tone
//! calibration integrates it; no GPU involved.

use glam::{DVec2, DVec3, DVec4};

use crate::method::settings::HatchSettings;
use crate::method::stroke::StrokeTexture;
use crate::method::style::{Fade, LayerStyle, Modulate};
use crate::scene::camera::Camera;

fn smoothstep(e0: f64, e1: f64, x: f64) -> f64 {
    let t = ((x - e0) / (e1 - e0)).clamp(0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}

/// How far a seed is through its transition at `x` (a tone or level fraction),
/// with `[lo, hi]` its window (`FadeSlots`): `fade_in` of hatching.glsl.
pub fn fade_in(mode: Fade, lo: f64, hi: f64, x: f64) -> f64 {
    match mode {
        Fade::Sequential | Fade::Interleaved => smoothstep(lo, hi, x),
        Fade::Simultaneous => x,
    }
}

/// Ink amount from lighting at a point with `normal` and colour `color`
/// (multiplied with the settings' base colour factor), seen along `to_eye` (from
/// the point to the camera, any length), as `tone_at` in the shader: Lambert with
/// ambient times the base colour's luminance, plus the Blinn-Phong highlight.
pub fn tone(normal: DVec3, color: DVec3, to_eye: DVec3, settings: &HatchSettings) -> f64 {
    const TINY: f64 = 1e-30;
    let n = if normal.length() > TINY {
        normal.normalize()
    } else {
        DVec3::Z
    };
    let l = DVec3::from(settings.light());
    let n_l = n.dot(l);
    let lambert = n_l.max(0.0);
    let b = DVec3::from(settings.base_color) * color;
    let lum = 0.2126 * b.x + 0.7152 * b.y + 0.0722 * b.z;
    let mut light = lum * (settings.ambient + (1.0 - settings.ambient) * lambert);
    let [strength, exponent] = settings.specular;
    if strength > 0.0 && n_l > 0.0 {
        let v = if to_eye.length() > TINY {
            to_eye.normalize()
        } else {
            n
        };
        let h = l + v;
        let n_h = if h.length() > TINY {
            n.dot(h.normalize()).max(0.0)
        } else {
            0.0
        };
        light += strength * n_h.powf(exponent);
    }
    (1.0 - light).clamp(0.0, 1.0)
}

/// A surface point with its shading frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SurfacePoint {
    /// World position.
    pub world: DVec3,
    /// Normal (any length).
    pub normal: DVec3,
    /// Surface parameter.
    pub uv: DVec2,
    /// dP/du in world space.
    pub tangent_u: DVec3,
    /// dP/dv in world space.
    pub tangent_v: DVec3,
    /// The surface's colour (linear RGB): the interpolated vertex colour times the
    /// base colour texture there; the tone multiplies it with the settings' factor.
    pub color: DVec3,
}

/// Nesting level M along the seed-space direction `h` from the tangent frame and
/// the projection (the shader's `level_at`), clamped like `sanitize_level`.
pub fn level_analytic(
    camera: &Camera,
    point: &SurfacePoint,
    h: DVec2,
    density: f64,
    limit: f64,
) -> f64 {
    let view_proj = camera.view_proj();
    let world = point.world;
    let d = point.tangent_u * h.x + point.tangent_v * h.y;
    let cp = view_proj * DVec4::new(world.x, world.y, world.z, 1.0);
    let cd = view_proj * DVec4::new(d.x, d.y, d.z, 0.0);
    let dndc = (cd.truncate().truncate() * cp.w - cp.truncate().truncate() * cd.w)
        / (cp.w * cp.w).max(1e-30);
    let gt = (dndc * 0.5 * DVec2::new(f64::from(camera.width), f64::from(camera.height))).length();
    let m = -gt.max(1e-30).log2() - density.log2();
    if m.is_nan() {
        limit
    } else {
        m.clamp(-limit, limit)
    }
}

/// Nesting level M along `h` from the UV derivatives over a pixel quad (the
/// shader's `level_at`), clamped like `sanitize_level`.
pub fn level_from_derivatives(
    duv_dx: DVec2,
    duv_dy: DVec2,
    h: DVec2,
    density: f64,
    limit: f64,
) -> f64 {
    const TINY: f64 = 1e-30;
    let cross2 = |a: DVec2, b: DVec2| a.x * b.y - a.y * b.x;
    let det = cross2(duv_dx, duv_dy).abs();
    let len = DVec2::new(cross2(h, duv_dy), cross2(duv_dx, h)).length();
    let m = det.max(TINY).log2() - len.max(TINY).log2() - density.log2();
    if m.is_nan() {
        limit
    } else {
        m.clamp(-limit, limit)
    }
}

/// Where a pixel's level of detail comes from: the GPU's two [`crate::gpu::layout::LodMode`]s.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Footprint {
    /// From the point's tangent frame and the projection ([`level_analytic`]).
    Analytic,
    /// From the UV derivatives the GPU takes over the pixel's 2x2 quad
    /// (`dFdxFine`, `dFdyFine`; [`level_from_derivatives`]).
    Derivatives {
        /// UV change from one pixel to the next along x.
        duv_dx: DVec2,
        /// UV change from one pixel to the next along y.
        duv_dy: DVec2,
    },
}

/// The ink of one layer at a seed-space position: the shader's `shade_layer` with
/// brute force (c starts at `c` and is multiplied by 1 - alpha per stroke), at
/// nesting level `n` (an integer: `floor(M)`, which orders the tone fade, see
/// [`tone_rank`]) and level fraction `m`.
#[allow(clippy::too_many_arguments)]
pub fn shade_layer(
    c: f64,
    layer: &LayerStyle,
    stroke: &StrokeTexture,
    density: f64,
    xs: DVec2,
    n: f64,
    m: f64,
    a: f64,
    settings: &HatchSettings,
) -> f64 {
    shade_layer_range(
        c,
        layer,
        stroke,
        density,
        xs,
        n,
        m,
        a,
        settings,
        0..layer.seeds.len(),
    )
}

/// What one layer's strokes share at a pixel: the shader's per-layer constants.
#[derive(Clone, Copy, Debug)]
pub(crate) struct LayerShape<'a> {
    pub layer: &'a LayerStyle,
    pub stroke: &'a StrokeTexture,
    /// (sin, cos) of the stroke angle.
    pub rotation: (f64, f64),
    /// Seed-space length per pixel at this level fraction: 2^m F.
    pub scale: f64,
    pub base_lod: f64,
    pub max_level: f64,
    pub tone_slots: FadeSlots,
    pub lod_slots: FadeSlots,
    /// `n mod N` at nesting level `n`: seed `i`'s place in the tone fade is
    /// `(i + rank_shift) mod N` ([`tone_rank`]).
    pub rank_shift: usize,
}

/// Seed `i`'s place in the order in which a layer of `count` seeds fades (over
/// tone and over the level of detail) at nesting level `n` (an integer):
/// `(i + n) mod count`, the shader's `tone_rank`. The sparse level's seed `j` is
/// the dense level's seed `j + 1` (docs/method.md section 4, step 5), so ordering
/// by the seed index alone would give every surviving stroke the next window at
/// each whole level, and the strokes at the tone's edge (and seed 0, which
/// becomes seed N - 1) would pop; shifted by the level, a stroke keeps its place
/// from level to level.
pub fn tone_rank(i: usize, n: f64, count: usize) -> usize {
    (i + rank_shift(n, count)) % count
}

/// Where a stroke of tone rank `rank` (of `count`, a power of two) takes its turn
/// in the level-of-detail fade: the rank's bits reversed (the shader's
/// `lod_order`). The tone draws the ranks from 0 up, so a fade ordered by the rank
/// itself took out exactly the strokes the tone drew first, and the tone
/// calibration had to swing the drive to keep the mean ink (at tone 0.2 of the
/// pencil preset from 0.16 to 0.35 and back over each octave), which switched
/// other strokes on and off through the tone fade while the level changed. In
/// bit-reversed order every run of ranks from 0 loses its non-surviving strokes
/// evenly over the octave, so the drive hardly moves.
pub fn lod_order(rank: usize, count: usize) -> usize {
    let bits = count.trailing_zeros();
    if bits == 0 {
        return 0;
    }
    rank.reverse_bits() >> (usize::BITS - bits)
}

/// `n mod count` for an integer level `n` (any sign), as the shader's
/// `mod(n, count)`.
pub(crate) fn rank_shift(n: f64, count: usize) -> usize {
    (n as i64).rem_euclid(count as i64) as usize
}

impl<'a> LayerShape<'a> {
    pub(crate) fn new(
        layer: &'a LayerStyle,
        stroke: &'a StrokeTexture,
        density: f64,
        level: f64,
        m: f64,
        settings: &HatchSettings,
    ) -> Self {
        let n = layer.seeds.len();
        Self {
            rank_shift: rank_shift(level, n),
            layer,
            stroke,
            rotation: layer.angle_deg.to_radians().sin_cos(),
            scale: m.exp2() * density,
            base_lod: StrokeTexture::lod_for(layer.stroke_px),
            max_level: (stroke.levels.len() - 1) as f64,
            tone_slots: FadeSlots::new(settings.tone_fade, n, settings.interleave),
            lod_slots: FadeSlots::new(settings.lod_fade, n, settings.interleave),
        }
    }

    /// How far seed `i` has faded in (`f` of the shader's `shade_seed`), at tone
    /// fraction `a` and level fraction `m`; `survives`: the seed's cell keeps it at
    /// the next coarser level.
    pub(crate) fn fade(
        &self,
        i: usize,
        survives: bool,
        a: f64,
        m: f64,
        settings: &HatchSettings,
    ) -> f64 {
        let rank = self.rank(i);
        let (lo, hi) = self.tone_slots.window(rank);
        let tone_f = fade_in(settings.tone_fade, lo, hi, a);
        let lod_f = if survives {
            1.0
        } else {
            let (lo, hi) = self
                .lod_slots
                .window(lod_order(rank, self.layer.seeds.len()));
            1.0 - fade_in(settings.lod_fade, lo, hi, m)
        };
        tone_f * lod_f
    }

    /// Seed `i`'s place in the tone fade at this level ([`tone_rank`]).
    pub(crate) fn rank(&self, i: usize) -> usize {
        // rank_shift is n mod N already (and i < N).
        (i + self.rank_shift) % self.layer.seeds.len()
    }

    /// The ink alpha of a stroke faded in by `f > 0` at offset `o` from its seed.
    pub(crate) fn ink(&self, o: DVec2, f: f64, modulate: Modulate) -> f64 {
        self.ink_inside(o, f, modulate).unwrap_or(0.0)
    }

    /// [`Self::ink`] where `o` lies in the stroke's rectangle (the shader samples
    /// the stroke texture), `None` outside it.
    pub(crate) fn ink_inside(&self, o: DVec2, f: f64, modulate: Modulate) -> Option<f64> {
        let (s, co) = self.rotation;
        let mut size_px = DVec2::from(self.layer.stroke_px);
        let mut opacity = f;
        let mut lod = self.base_lod;
        if modulate == Modulate::Size {
            size_px *= f;
            opacity = 1.0;
            lod -= f.log2();
        }
        let size = size_px * self.scale;
        let z = DVec2::new(co * o.x + s * o.y, -s * o.x + co * o.y) / size + 0.5;
        if !(0.0..=1.0).contains(&z.x) || !(0.0..=1.0).contains(&z.y) {
            return None;
        }
        let edge_px = z.min(1.0 - z) * size_px;
        let border = (2.0 * edge_px.x.min(edge_px.y)).clamp(0.0, 1.0);
        let level = (lod + 0.5).floor().clamp(0.0, self.max_level) as usize;
        Some(opacity * border * self.stroke.sample(level, [z.x, z.y]))
    }
}

/// Where each seed's transition lies in its fraction ([`fade_in`]'s `[lo, hi]`):
/// seeds go in batches of `batch` consecutive IDs, batch `j` over
/// `[j, j + 1] / slots`. Sequential fading is batches of one over `N + 1` slots
/// (the last one empty); interleaved fading takes `batch = round(interleave N)`
/// over exactly as many slots as batches, so that fraction of the strokes is in
/// transition at any moment (`fade_slots` in hatching.glsl).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct FadeSlots {
    pub(crate) batch: usize,
    pub(crate) slots: f64,
}

impl FadeSlots {
    pub(crate) fn new(mode: Fade, n: usize, interleave: f64) -> Self {
        match mode {
            // In f32 with floor(x + 0.5), as the shader computes it.
            Fade::Interleaved => {
                let batch = ((interleave as f32 * n as f32 + 0.5).floor() as usize).clamp(1, n);
                Self {
                    batch,
                    slots: n.div_ceil(batch) as f64,
                }
            }
            Fade::Sequential | Fade::Simultaneous => Self {
                batch: 1,
                slots: (n + 1) as f64,
            },
        }
    }

    pub(crate) fn window(&self, i: usize) -> (f64, f64) {
        let j = (i / self.batch) as f64;
        (j / self.slots, (j + 1.0) / self.slots)
    }
}

/// How far each seed of `layer` has faded in over tone at tone fraction `a` (the
/// tone factor of the shader's `shade_seed`), for the fading of `settings`, at
/// nesting level 0 (at level `n` seed `i` fades as seed [`tone_rank`] does here).
pub fn seed_fades(layer: &LayerStyle, settings: &HatchSettings, a: f64) -> Vec<f64> {
    let slots = FadeSlots::new(settings.tone_fade, layer.seeds.len(), settings.interleave);
    (0..layer.seeds.len())
        .map(|i| {
            let (lo, hi) = slots.window(i);
            fade_in(settings.tone_fade, lo, hi, a)
        })
        .collect()
}

/// [`shade_layer`] over the seeds in `seeds` only.
#[allow(clippy::too_many_arguments)]
pub(crate) fn shade_layer_range(
    mut c: f64,
    layer: &LayerStyle,
    stroke: &StrokeTexture,
    density: f64,
    xs: DVec2,
    n: f64,
    m: f64,
    a: f64,
    settings: &HatchSettings,
    seeds: std::ops::Range<usize>,
) -> f64 {
    let shape = LayerShape::new(layer, stroke, density, n, m, settings);
    for i in seeds {
        let seed = layer.seeds.seed_f64(i);
        let delta = xs - DVec2::from(seed) + 0.5;
        let w = delta.floor();
        let o = delta - w - 0.5;
        let surv = layer.seeds.survivor_bits(i);
        let survives = w.x.rem_euclid(2.0) as u8 == surv[0] && w.y.rem_euclid(2.0) as u8 == surv[1];
        let f = shape.fade(i, survives, a, m, settings);
        if f <= 0.0 {
            continue;
        }
        c *= 1.0 - shape.ink(o, f, settings.modulate);
    }
    c
}

/// A layer's level of detail `level` split as the shader splits it: the level
/// fraction `m`, and the seed-space position of the UV `uv_origin + uv` at the
/// integer level `n` (`uv 2^-n` reduced mod 2, each part scaled and reduced
/// exactly, then their sum).
pub(crate) fn seed_space(level: f64, uv_origin: DVec2, uv: DVec2) -> (f64, DVec2) {
    let n = level.floor();
    let scale = 2f64.powi(-(n as i32));
    let reduce = |x: DVec2| x - 2.0 * (x * 0.5).floor();
    (
        level - n,
        reduce(reduce(uv_origin * scale) + reduce(uv * scale)),
    )
}

#[cfg(test)]
mod tests {
    use glam::{DVec2, DVec3};

    use super::*;

    /// The level fade's order spreads every run of tone ranks from 0 (the
    /// strokes a tone draws) evenly over the octave: of the first `k` ranks,
    /// each quarter of the fade holds `k / 4` rounded up or down, at every seed
    /// count. Negative control: the rank itself as the order (what the fade
    /// followed before) puts the first quarter of the ranks all in the first
    /// quarter of the fade.
    #[test]
    fn lod_order_spreads_every_tone_over_the_octave() {
        let quarters = |order: &dyn Fn(usize) -> usize, count: usize, k: usize| {
            let mut q = [0usize; 4];
            for r in 0..k {
                q[order(r) * 4 / count] += 1;
            }
            q
        };
        for count in [4usize, 16, 64, 256, 1024] {
            let order = |r: usize| lod_order(r, count);
            let mut seen: Vec<usize> = (0..count).map(order).collect();
            seen.sort_unstable();
            assert_eq!(
                seen,
                (0..count).collect::<Vec<_>>(),
                "a permutation of {count}"
            );
            for k in 1..=count {
                let q = quarters(&order, count, k);
                assert!(
                    q.iter().all(|&n| n == k / 4 || n == k.div_ceil(4)),
                    "{count} seeds, first {k} ranks: {q:?}"
                );
            }
            let q = quarters(&|r| r, count, count / 4);
            assert_eq!(q, [count / 4, 0, 0, 0], "control, {count} seeds");
        }
    }

    /// A stroke keeps its rank across a whole level: the dense level's seed
    /// `j + 1` at level `n` is the sparse level's seed `j` at `n + 1` (seed 0 is
    /// seed `N - 1`), at levels of either sign; within a level the ranks are a
    /// permutation. Negative control: the index alone changes at every seed.
    #[test]
    fn tone_rank_follows_a_stroke_across_levels() {
        let count = 64;
        for n in [-70.0, -1.0, 0.0, 1.0, 5.0, 63.0, 64.0, 200.0] {
            for j in 0..count {
                let dense = (j + 1) % count;
                assert_eq!(tone_rank(dense, n, count), tone_rank(j, n + 1.0, count));
                assert_ne!(dense, j);
            }
            let mut ranks: Vec<usize> = (0..count).map(|i| tone_rank(i, n, count)).collect();
            ranks.sort_unstable();
            assert_eq!(ranks, (0..count).collect::<Vec<_>>());
        }
        assert_eq!(tone_rank(5, 0.0, count), 5);
        assert_eq!(tone_rank(0, -1.0, count), count - 1);
    }
    use crate::scene::camera::Lens;

    /// On a plane tilted 60 degrees to the view, with uv = its (x, y) in units:
    /// the analytic level at pixel (x, y) and the level from the UV differences
    /// to the next pixels' rays (what the 2x2 quad's derivatives see).
    fn levels(camera: &Camera, x: f64, y: f64) -> (f64, f64) {
        let (s, c) = 60f64.to_radians().sin_cos();
        // The plane through the origin spanned by u = (1, 0, 0), v = (0, c, -s).
        let (tu, tv) = (DVec3::X, DVec3::new(0.0, c, -s));
        let normal = tu.cross(tv);
        let rays = camera.rays();
        let uv_at = |x: f64, y: f64| {
            let (o, d) = rays.through(x, y);
            let p = o + d * (-normal.dot(o) / normal.dot(d));
            DVec2::new(p.dot(tu), p.dot(tv))
        };
        let (o, dx, dy) = (uv_at(x, y), uv_at(x + 1.0, y), uv_at(x, y + 1.0));
        let (ray_o, ray_d) = rays.through(x, y);
        let world = ray_o + ray_d * (-normal.dot(ray_o) / normal.dot(ray_d));
        let point = SurfacePoint {
            world,
            normal,
            uv: o,
            tangent_u: tu,
            tangent_v: tv,
            color: DVec3::ONE,
        };
        let h = DVec2::new(0.6, 0.8);
        (
            level_analytic(camera, &point, h, 2.0, 30.0),
            level_from_derivatives(dx - o, dy - o, h, 2.0, 30.0),
        )
    }

    /// Through an orthographic camera a pixel's footprint is the same at every
    /// depth: both level-of-detail formulas (general in the projection's clip w)
    /// give one level all over a tilted plane, and agree; through a perspective
    /// camera (the negative control) the level changes with depth.
    #[test]
    fn an_orthographic_view_has_one_level_at_every_depth() {
        let eye = DVec3::new(0.0, 0.0, 10.0);
        let ortho = Camera::orthographic(eye, -DVec3::Z, DVec3::Y, 4.0, 0.0, 20.0, 160, 120);
        let corners = [(5.0, 5.0), (150.0, 10.0), (80.0, 60.0), (20.0, 110.0)];
        let (a0, _) = levels(&ortho, 80.0, 60.0);
        for &(x, y) in &corners {
            let (a, d) = levels(&ortho, x, y);
            assert!(
                (a - a0).abs() < 1e-9,
                "analytic {a} at ({x}, {y}), {a0} at the centre"
            );
            assert!(
                (a - d).abs() < 1e-6,
                "analytic {a}, derivatives {d} at ({x}, {y})"
            );
        }
        let lens = Lens {
            fov_y: 2.0 * (0.4f64).atan(),
            near: 0.5,
            far: 20.0,
        };
        let persp = Camera::look_at(eye, DVec3::ZERO, DVec3::Y, &lens, 160, 120);
        let (top, _) = levels(&persp, 80.0, 5.0);
        let (bottom, _) = levels(&persp, 80.0, 115.0);
        assert!(
            (top - bottom).abs() > 0.1,
            "perspective: {top} and {bottom}"
        );
    }
}
