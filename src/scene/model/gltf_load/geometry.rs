//! Triangulation and the per-vertex tangent frame.

use ::gltf::mesh::Mode;
use glam::{DVec2, DVec3};

/// Triangle list from TRIANGLES / TRIANGLE_STRIP / TRIANGLE_FAN indices; triangles
/// with a repeated index (degenerate, e.g. strip restarts) are dropped.
pub(super) fn triangulate(mode: Mode, indices: &[usize]) -> Vec<[usize; 3]> {
    let n = indices.len();
    let tris: Vec<[usize; 3]> = match mode {
        Mode::Triangles => indices
            .chunks_exact(3)
            .map(|t| [t[0], t[1], t[2]])
            .collect(),
        Mode::TriangleStrip => (0..n.saturating_sub(2))
            .map(|i| {
                if i % 2 == 0 {
                    [indices[i], indices[i + 1], indices[i + 2]]
                } else {
                    [indices[i + 1], indices[i], indices[i + 2]]
                }
            })
            .collect(),
        Mode::TriangleFan => (1..n.saturating_sub(1))
            .map(|i| [indices[i], indices[i + 1], indices[0]])
            .collect(),
        _ => Vec::new(),
    };
    tris.into_iter()
        .filter(|[a, b, c]| a != b && b != c && a != c)
        .collect()
}

/// Per-vertex normals: `normals` where given, finite and non-zero, elsewhere the
/// sum of the adjacent faces' normals (area-weighted, unnormalized); all of them
/// from the faces where `normals` is `None`. `orientation` (1 or -1) flips the
/// faces' winding, for transforms that mirror.
pub(in crate::scene::model) fn normals_or_faces(
    normals: Option<Vec<DVec3>>,
    positions: &[DVec3],
    triangles: &[[usize; 3]],
    orientation: f64,
) -> Vec<DVec3> {
    let face_normals = || {
        let mut acc = vec![DVec3::ZERO; positions.len()];
        for t in triangles {
            let [a, b, c] = t.map(|k| positions[k]);
            let n = (b - a).cross(c - a) * orientation;
            for &k in t {
                acc[k] += n;
            }
        }
        acc
    };
    let unusable = |x: &DVec3| x.length_squared() == 0.0 || !x.is_finite();
    match normals {
        Some(mut out) => {
            if out.iter().any(unusable) {
                for (o, f) in out.iter_mut().zip(face_normals()) {
                    if unusable(o) {
                        *o = f;
                    }
                }
            }
            out
        }
        None => face_normals(),
    }
}

/// Per-vertex dP/du and dP/dv: each triangle's solution of
/// `[e1 e2] = [dP/du dP/dv] [[du1 du2] [dv1 dv2]]`, averaged with the triangle's UV
/// area as weight. Triangles with a (near) singular UV mapping are left out.
pub(in crate::scene::model) fn tangent_frame(
    positions: &[DVec3],
    uvs: &[DVec2],
    triangles: &[[usize; 3]],
) -> (Vec<DVec3>, Vec<DVec3>) {
    let n = positions.len();
    let (mut su, mut sv, mut sw) = (vec![DVec3::ZERO; n], vec![DVec3::ZERO; n], vec![0.0f64; n]);
    for t in triangles {
        let [p0, p1, p2] = t.map(|k| positions[k]);
        let [t0, t1, t2] = t.map(|k| uvs[k]);
        let (e1, e2, d1, d2) = (p1 - p0, p2 - p0, t1 - t0, t2 - t0);
        let det = d1.x * d2.y - d2.x * d1.y;
        let scale = (d1.x.abs() + d2.x.abs()) * (d1.y.abs() + d2.y.abs());
        if !(det.abs() > 1e-9 * scale && det.abs() > 1e-300) {
            continue;
        }
        // Weighted by |det|: w * dP/du = sign(det) (e1 dv2 - e2 dv1).
        let s = det.signum();
        let du = (e1 * d2.y - e2 * d1.y) * s;
        let dv = (e2 * d1.x - e1 * d2.x) * s;
        if !(du.is_finite() && dv.is_finite()) {
            continue;
        }
        for &k in t {
            su[k] += du;
            sv[k] += dv;
            sw[k] += det.abs();
        }
    }
    let finish = |s: Vec<DVec3>| -> Vec<DVec3> {
        s.into_iter()
            .zip(&sw)
            .map(|(v, &w)| if w > 0.0 { v / w } else { DVec3::ZERO })
            .map(|v| if v.is_finite() { v } else { DVec3::ZERO })
            .collect()
    };
    (finish(su), finish(sv))
}
