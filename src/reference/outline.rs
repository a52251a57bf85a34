//! The outline rule of [`super`] in f64, on a surface the f64 mesh reference
//! found ([`crate::reference::ReferenceMesh::surface`]).
//!
//! Each edge decision is made with a margin: where a normal's angle is within
//! [`CREASE_MARGIN`] of the crease threshold, or an inverse-depth jump within
//! [`DEPTH_MARGIN`] (relative) of the depth threshold, the GPU's f32 arithmetic may
//! decide either way, and the pixels that edge would ink are left out of the
//! comparison (not decidable).

use glam::DVec3;

use crate::method::style::Outline;

/// Margin on the cosine in the crease test.
pub const CREASE_MARGIN: f64 = 1e-4;
/// Margin on the depth test, relative to the larger inverse depth.
pub const DEPTH_MARGIN: f64 = 1e-4;

/// What a pixel shows.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Texel {
    /// Nothing: the background.
    Background,
    /// The surface: its unit normal and inverse view depth.
    Surface {
        /// Unit normal (world space), as the hatching pass interpolates it.
        normal: DVec3,
        /// 1 / view depth.
        inv_depth: f64,
    },
}

/// The visible surface per pixel, row by row.
#[derive(Clone, Debug)]
pub struct Surface {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// `width * height` texels.
    pub texels: Vec<Texel>,
}

/// The outline's ink per pixel (0: none, 1: full), and whether each pixel is
/// decidable (no edge near its threshold reaches it).
#[derive(Clone, Debug)]
pub struct OutlineInk {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// Ink per pixel.
    pub ink: Vec<f64>,
    /// False where an undecided edge would ink the pixel.
    pub decidable: Vec<bool>,
}

#[derive(Clone, Copy, PartialEq)]
enum Decision {
    Edge,
    NoEdge,
    Undecided,
}

/// `None` outside the image.
fn at(s: &Surface, x: i64, y: i64) -> Option<Texel> {
    if x < 0 || y < 0 || x >= i64::from(s.width) || y >= i64::from(s.height) {
        return None;
    }
    Some(s.texels[(y * i64::from(s.width) + x) as usize])
}

fn depth_of(t: Option<Texel>) -> Option<f64> {
    match t {
        Some(Texel::Surface { inv_depth, .. }) => Some(inv_depth),
        _ => None,
    }
}

/// The edge between pixel `a` and `a + e`.
fn edge(s: &Surface, a: (i64, i64), e: (i64, i64), crease_cos: f64, depth_jump: f64) -> Decision {
    let (Some(ta), Some(tb)) = (at(s, a.0, a.1), at(s, a.0 + e.0, a.1 + e.1)) else {
        return Decision::NoEdge;
    };
    let (
        Texel::Surface {
            normal: na,
            inv_depth: wa,
        },
        Texel::Surface {
            normal: nb,
            inv_depth: wb,
        },
    ) = (ta, tb)
    else {
        return if ta == tb {
            Decision::NoEdge
        } else {
            Decision::Edge
        };
    };
    let crease = na.dot(nb) - crease_cos;
    if crease < -CREASE_MARGIN {
        return Decision::Edge;
    }
    let crease_undecided = crease < CREASE_MARGIN;
    let w0 = depth_of(at(s, a.0 - e.0, a.1 - e.1));
    let w3 = depth_of(at(s, a.0 + 2 * e.0, a.1 + 2 * e.1));
    let step = match (w0, w3) {
        (Some(w0), Some(w3)) => (wa - w0).abs().min((w3 - wb).abs()),
        (Some(w0), None) => (wa - w0).abs(),
        (None, Some(w3)) => (w3 - wb).abs(),
        (None, None) => 0.0,
    };
    let scale = wa.max(wb);
    let depth = (wa - wb).abs() - (2.0 * step + depth_jump * scale);
    if depth > DEPTH_MARGIN * scale {
        Decision::Edge
    } else if crease_undecided || depth > -DEPTH_MARGIN * scale {
        Decision::Undecided
    } else {
        Decision::NoEdge
    }
}

/// The outline of `surface`, with the rule and parameters of the GPU pass.
pub fn ink(surface: &Surface, outline: &Outline) -> OutlineInk {
    let crease_cos = outline.crease_deg.to_radians().cos();
    let depth_jump = crate::method::style::DEPTH_JUMP;
    let half = 0.5 * outline.width_px;
    let r = i64::from(outline.reach());
    let (w, h) = (surface.width, surface.height);
    let mut ink = Vec::with_capacity((w * h) as usize);
    let mut decidable = Vec::with_capacity((w * h) as usize);
    for y in 0..i64::from(h) {
        for x in 0..i64::from(w) {
            let (mut best, mut undecided) = (0.0f64, 0.0f64);
            for dy in -r - 1..=r {
                for dx in -r - 1..=r {
                    let a = (x + dx, y + dy);
                    let (fx, fy) = (dx as f64, dy as f64);
                    let sides = [
                        (
                            dy >= -r,
                            (1, 0),
                            (fx + 0.5).abs(),
                            (fy.abs() - 0.5).max(0.0),
                        ),
                        (
                            dx >= -r,
                            (0, 1),
                            (fy + 0.5).abs(),
                            (fx.abs() - 0.5).max(0.0),
                        ),
                    ];
                    for (inside, e, across, along) in sides {
                        if !inside {
                            continue;
                        }
                        let cover = (half + 0.5 - across.hypot(along)).clamp(0.0, 1.0);
                        if cover <= 0.0 {
                            continue;
                        }
                        match edge(surface, a, e, crease_cos, depth_jump) {
                            Decision::Edge => best = best.max(cover),
                            Decision::Undecided => undecided = undecided.max(cover),
                            Decision::NoEdge => {}
                        }
                    }
                }
            }
            ink.push(best);
            decidable.push(undecided <= best);
        }
    }
    OutlineInk {
        width: w,
        height: h,
        ink,
        decidable,
    }
}

/// Draws `ink` onto the hatching's f64 reference: each value times 1 - ink, and
/// pixels whose outline is undecided are left out of the comparison.
pub fn apply(image: &mut crate::reference::ReferenceImage, ink: &OutlineInk) {
    for (i, v) in image.value.iter_mut().enumerate() {
        *v *= 1.0 - ink.ink[i];
        image.decidable[i] &= ink.decidable[i];
    }
}

/// The surface of the plane of [`crate::scene::plane::PlaneView`] seen by `camera`: its
/// normal is +z.
pub fn plane_surface(
    view: &crate::scene::plane::PlaneView,
    camera: &crate::scene::camera::Camera,
) -> Surface {
    let rays = camera.rays();
    let mut texels = Vec::with_capacity((camera.width * camera.height) as usize);
    for y in 0..camera.height {
        for x in 0..camera.width {
            texels.push(match view.hit(&rays, f64::from(x), f64::from(y)) {
                None => Texel::Background,
                Some(p) => Texel::Surface {
                    normal: DVec3::Z,
                    inv_depth: 1.0 / -camera.view.transform_point3(p).z,
                },
            });
        }
    }
    Surface {
        width: camera.width,
        height: camera.height,
        texels,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn plane(width: u32, height: u32, inv_depth: impl Fn(u32, u32) -> f64) -> Surface {
        let texels = (0..height)
            .flat_map(|y| (0..width).map(move |x| (x, y)))
            .map(|(x, y)| Texel::Surface {
                normal: DVec3::Z,
                inv_depth: inv_depth(x, y),
            })
            .collect();
        Surface {
            width,
            height,
            texels,
        }
    }

    #[test]
    fn a_steep_plane_has_no_outline_and_a_depth_step_has_one() {
        let outline = Outline::default();
        // Inverse depth affine in screen space, steeply: no edges anywhere.
        let steep = ink(
            &plane(16, 8, |x, y| {
                0.5 - 0.03 * f64::from(x) + 0.01 * f64::from(y)
            }),
            &outline,
        );
        assert!(steep.ink.iter().all(|&i| i == 0.0));
        // A step of 10% between columns 7 and 8: a 1.5-pixel line on their side.
        let step = ink(
            &plane(16, 8, |x, _| if x < 8 { 0.5 } else { 0.45 }),
            &outline,
        );
        for y in 0..8 {
            let row = &step.ink[(y * 16) as usize..((y + 1) * 16) as usize];
            assert_eq!(row[7], 0.75);
            assert_eq!(row[8], 0.75);
            assert_eq!(row[6], 0.0);
            assert_eq!(row[9], 0.0);
        }
        // Background beside the surface: a silhouette on the border pixels.
        let mut s = plane(8, 4, |_, _| 0.5);
        s.texels[3] = Texel::Background;
        let sil = ink(&s, &outline);
        assert_eq!(sil.ink[3], 0.75);
        assert!(sil.ink[2] > 0.0 && sil.ink[4] > 0.0 && sil.ink[11] > 0.0);
    }

    #[test]
    fn creases_follow_the_angle() {
        let mut s = plane(8, 2, |_, _| 0.5);
        for y in 0..2 {
            for x in 4..8 {
                let n = DVec3::new(0.0, (50f64).to_radians().sin(), (50f64).to_radians().cos());
                s.texels[y * 8 + x] = Texel::Surface {
                    normal: n,
                    inv_depth: 0.5,
                };
            }
        }
        let at40 = ink(&s, &Outline::default());
        assert_eq!(at40.ink[3], 0.75);
        let at60 = ink(
            &s,
            &Outline {
                crease_deg: 60.0,
                ..Outline::default()
            },
        );
        assert!(at60.ink.iter().all(|&i| i == 0.0));
    }
}
