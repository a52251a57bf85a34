//! A generated dense mesh: a torus of any triangle count, for measuring how the
//! tool scales (`rptam bench --scaling`) on a mesh unlike the teapot (one smooth
//! closed surface, no patch seams, every vertex shared by six triangles).
//!
//! `P(s, t) = ((R + r cos t) cos s, (R + r cos t) sin s, r sin t)`, z up, with
//! `R = 2`, `r = 0.7`, `s` around the z axis and `t` around the tube. The UVs are
//! arc lengths, `u = R s` and `v = r t` (a UV unit is about a world unit, as on the
//! teapot), so `tangent_u = dP/ds / R` and `tangent_v = dP/dt / r` exactly; the
//! normal is the unit outward `cross(dP/du, dP/dv)`.

use std::f64::consts::TAU;

use glam::DVec3;

use crate::scene::mesh::{Mesh, Vertex};
use crate::util::error::{Error, Result};

/// The torus's major radius (centre of the tube to the z axis).
pub const MAJOR_RADIUS: f64 = 2.0;
/// The tube's radius.
pub const MINOR_RADIUS: f64 = 0.7;
/// Largest accepted `level` of [`torus`] (64 * 256^2 = 4M triangles).
pub const MAX_LEVEL: u32 = 256;

/// The torus with `64 level^2` triangles (`1 <= level <= 256`), the teapot's
/// count at the same tessellation level before its degenerate triangles are
/// dropped: `8 level` quads around the z axis, `4 level` around the tube. The
/// seams at `s = 0` and `t = 0` have their own vertices (the UVs jump there).
/// Triangles are wound counter-clockwise around the normal.
pub fn torus(level: u32) -> Result<Mesh> {
    if !(1..=MAX_LEVEL).contains(&level) {
        return Err(Error::invalid(
            "torus level",
            format!("{level} is out of range (1 to {MAX_LEVEL})"),
        ));
    }
    let (major, minor) = (8 * level as usize, 4 * level as usize);
    let mut vertices = Vec::with_capacity((major + 1) * (minor + 1));
    for i in 0..=major {
        let s = TAU * i as f64 / major as f64;
        let (ss, cs) = s.sin_cos();
        for j in 0..=minor {
            let t = TAU * j as f64 / minor as f64;
            let (st, ct) = t.sin_cos();
            let ring = MAJOR_RADIUS + MINOR_RADIUS * ct;
            let p = DVec3::new(ring * cs, ring * ss, MINOR_RADIUS * st);
            let dps = DVec3::new(-ring * ss, ring * cs, 0.0);
            let dpt = DVec3::new(
                -MINOR_RADIUS * st * cs,
                -MINOR_RADIUS * st * ss,
                MINOR_RADIUS * ct,
            );
            vertices.push(Vertex {
                position: p.as_vec3().to_array(),
                normal: DVec3::new(ct * cs, ct * ss, st).as_vec3().to_array(),
                uv: [(MAJOR_RADIUS * s) as f32, (MINOR_RADIUS * t) as f32],
                tangent_u: (dps / MAJOR_RADIUS).as_vec3().to_array(),
                tangent_v: (dpt / MINOR_RADIUS).as_vec3().to_array(),
                ..Vertex::default()
            });
        }
    }
    let n = minor + 1;
    let mut indices = Vec::with_capacity(major * minor * 6);
    for i in 0..major {
        for j in 0..minor {
            let a = (i * n + j) as u32;
            let (b, c, d) = (a + n as u32, a + 1, a + n as u32 + 1);
            indices.extend_from_slice(&[a, b, c, c, b, d]);
        }
    }
    Ok(Mesh { vertices, indices })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counts_and_orientation() {
        let m = torus(2).unwrap();
        assert_eq!(m.indices.len() / 3, 64 * 4);
        assert_eq!(m.vertices.len(), 17 * 9);
        // Every triangle winds counter-clockwise around its corners' normals, and
        // the normal points away from the tube's centre line.
        let p = |i: u32| DVec3::from_array(m.vertices[i as usize].position.map(f64::from));
        for t in m.indices.chunks_exact(3) {
            let face = (p(t[1]) - p(t[0])).cross(p(t[2]) - p(t[0]));
            let n = DVec3::from_array(m.vertices[t[0] as usize].normal.map(f64::from));
            assert!(face.dot(n) > 0.0, "{t:?}");
        }
        for v in &m.vertices {
            let p = DVec3::from_array(v.position.map(f64::from));
            let centre = DVec3::new(p.x, p.y, 0.0).normalize() * MAJOR_RADIUS;
            let n = DVec3::from_array(v.normal.map(f64::from));
            assert!((p - centre).dot(n) > 0.69, "{p}");
            // The tangents are the UV derivatives: unit speed in arc length.
            let tu = DVec3::from_array(v.tangent_u.map(f64::from));
            assert!(tu.length() > 0.6 && tu.length() < 1.4);
        }
        assert!(torus(0).is_err() && torus(257).is_err());
    }
}
