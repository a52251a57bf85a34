//! The Utah teapot, tessellated from Newell's bicubic Bezier patches.
//!
//! The patch file (`.bpt`) has this layout, one record per line (blank lines are
//! skipped, fields are comma separated, whitespace around fields is ignored):
//!
//! ```text
//! 32                                   patch count
//! 1,2,3,4,5,6,7,8,9,10,11,12,13,14,15,16   16 one-based control point indices per patch
//! ...                                  (row-major: index 4*i + j is row i, column j)
//! 306                                  control point count
//! 1.4,0.0,2.4                          x,y,z per control point (z is up)
//! ...
//! ```
//!
//! A patch's parameter `u` runs along its rows (`i`), `v` along its columns (`j`):
//! `P(u, v) = sum_ij B_i(u) B_j(v) P[4 i + j]`.

use std::collections::HashMap;

use glam::DVec3;

use super::ModelError;
use crate::scene::mesh::{Mesh, Vertex};

/// The standard 32-patch teapot (Newell's data, z up, about 6.5 x 4 x 3.15 units).
pub const TEAPOT_BPT: &str = include_str!("../../../assets/teapot.bpt");

/// Default tessellation level: 16 x 16 quads per patch.
pub const DEFAULT_LEVEL: u32 = 16;

/// Largest accepted tessellation level.
pub const MAX_LEVEL: u32 = 256;

/// Sixteen control points of one bicubic patch, row-major.
pub type Patch = [[f64; 3]; 16];

/// Parses a `.bpt` Bezier patch file (see the module documentation for the layout).
///
/// Every error names the 1-based line and what was expected there.
pub fn parse_bpt(text: &str) -> Result<Vec<Patch>, ModelError> {
    let mut lines = text
        .lines()
        .enumerate()
        .map(|(i, l)| (i + 1, l.trim()))
        .filter(|(_, l)| !l.is_empty());
    let end_line = text.lines().count() + 1;
    let mut next = |what: &str| {
        lines.next().ok_or_else(|| ModelError::Bpt {
            line: end_line,
            detail: format!("unexpected end of file, expected {what}"),
        })
    };

    let (line, l) = next("the patch count")?;
    let patch_count = parse_count(line, l, "the patch count")?;
    let mut index_rows: Vec<(usize, [usize; 16])> = Vec::with_capacity(patch_count.min(4096));
    for p in 0..patch_count {
        let what = format!(
            "16 comma-separated control point indices for patch {}",
            p + 1
        );
        let (line, l) = next(&what)?;
        let fields: Vec<&str> = l.split(',').map(str::trim).collect();
        if fields.len() != 16 {
            return Err(ModelError::Bpt {
                line,
                detail: format!("expected {what}, found {} fields", fields.len()),
            });
        }
        let mut row = [0usize; 16];
        for (slot, f) in row.iter_mut().zip(&fields) {
            *slot = f.parse::<usize>().map_err(|_| ModelError::Bpt {
                line,
                detail: format!("expected a positive control point index, found {f:?}"),
            })?;
        }
        index_rows.push((line, row));
    }

    let (line, l) = next("the control point count")?;
    let point_count = parse_count(line, l, "the control point count")?;
    let mut points: Vec<[f64; 3]> = Vec::with_capacity(point_count.min(1 << 16));
    for k in 0..point_count {
        let what = format!("control point {} as x,y,z", k + 1);
        let (line, l) = next(&what)?;
        let fields: Vec<&str> = l.split(',').map(str::trim).collect();
        if fields.len() != 3 {
            return Err(ModelError::Bpt {
                line,
                detail: format!("expected {what}, found {} fields", fields.len()),
            });
        }
        let mut p = [0.0f64; 3];
        for (slot, f) in p.iter_mut().zip(&fields) {
            *slot = f
                .parse::<f64>()
                .ok()
                .filter(|x| x.is_finite())
                .ok_or_else(|| ModelError::Bpt {
                    line,
                    detail: format!("expected a finite number in {what}, found {f:?}"),
                })?;
        }
        points.push(p);
    }
    if let Some((line, l)) = lines.next() {
        return Err(ModelError::Bpt {
            line,
            detail: format!(
                "expected the end of the file after {point_count} control points, found {l:?}"
            ),
        });
    }

    index_rows
        .into_iter()
        .map(|(line, row)| {
            let mut patch = [[0.0; 3]; 16];
            for (slot, &index) in patch.iter_mut().zip(&row) {
                if index == 0 || index > points.len() {
                    return Err(ModelError::Bpt {
                        line,
                        detail: format!(
                            "expected control point indices from 1 to {}, found {index}",
                            points.len()
                        ),
                    });
                }
                *slot = points[index - 1];
            }
            Ok(patch)
        })
        .collect()
}

fn parse_count(line: usize, text: &str, what: &str) -> Result<usize, ModelError> {
    text.parse::<usize>().map_err(|_| ModelError::Bpt {
        line,
        detail: format!("expected {what} (a non-negative integer), found {text:?}"),
    })
}

/// The standard teapot with `level` x `level` quads per patch (see [`tessellate`]).
pub fn teapot(level: u32) -> Result<Mesh, ModelError> {
    tessellate(&parse_bpt(TEAPOT_BPT)?, level)
}

/// Tessellates each patch into `level` x `level` quads (`1 <= level <= 256`).
///
/// Vertex layout: patch `k` owns the `(level + 1)^2` vertices starting at
/// `k * (level + 1)^2`, row `i` (u = i / level) then column `j` (v = j / level).
/// UV is the patch's own (u, v); `tangent_u` = dP/du and `tangent_v` = dP/dv exactly
/// (zero where the patch collapses to a point); the normal is the unit
/// `cross(dP/du, dP/dv)`, flipped where needed so that it points out of the teapot.
/// At collapsed points the normal is taken from a nearby parameter inside the patch.
/// Orientation: patches sharing an edge are made consistent, and each connected set of
/// patches is flipped as a whole if its outward flux relative to the centroid of all
/// patches is negative. Triangles are wound counter-clockwise around the normal;
/// triangles with two coincident corners (at collapsed edges) are left out.
pub fn tessellate(patches: &[Patch], level: u32) -> Result<Mesh, ModelError> {
    if !(1..=MAX_LEVEL).contains(&level) {
        return Err(ModelError::TessellationLevel { level });
    }
    let patches: Vec<[DVec3; 16]> = patches.iter().map(|p| p.map(DVec3::from_array)).collect();
    let flips = orientation(&patches);
    let n = level as usize + 1;
    let mut vertices = Vec::with_capacity(patches.len() * n * n);
    let mut indices = Vec::with_capacity(patches.len() * (n - 1) * (n - 1) * 6);
    for (cp, &flip) in patches.iter().zip(&flips) {
        let base = vertices.len();
        let sign = if flip { -1.0 } else { 1.0 };
        for i in 0..n {
            let u = i as f64 / level as f64;
            for j in 0..n {
                let v = j as f64 / level as f64;
                let (p, du, dv) = eval(cp, u, v);
                let normal = stable_normal(cp, u, v).map_or(DVec3::Z, |nrm| nrm * sign);
                vertices.push(Vertex {
                    position: p.as_vec3().to_array(),
                    normal: normal.as_vec3().to_array(),
                    uv: [u as f32, v as f32],
                    tangent_u: du.as_vec3().to_array(),
                    tangent_v: dv.as_vec3().to_array(),
                    ..Vertex::default()
                });
            }
        }
        for i in 0..n - 1 {
            for j in 0..n - 1 {
                let a = base + i * n + j;
                let (b, c, d) = (a + n, a + 1, a + n + 1);
                for tri in [[a, b, c], [c, b, d]] {
                    let [t0, t1, t2] = if flip { [tri[0], tri[2], tri[1]] } else { tri };
                    let pos = |k: usize| vertices[k].position;
                    if pos(t0) == pos(t1) || pos(t1) == pos(t2) || pos(t0) == pos(t2) {
                        continue;
                    }
                    // Fits: at most 32 * 257^2 vertices per 1000 patches is far below u32::MAX
                    // for any sane input; checked anyway.
                    for t in [t0, t1, t2] {
                        indices.push(
                            u32::try_from(t)
                                .map_err(|_| ModelError::TessellationLevel { level })?,
                        );
                    }
                }
            }
        }
    }
    Ok(Mesh { vertices, indices })
}

fn bernstein(t: f64) -> ([f64; 4], [f64; 4]) {
    let s = 1.0 - t;
    (
        [s * s * s, 3.0 * t * s * s, 3.0 * t * t * s, t * t * t],
        [
            -3.0 * s * s,
            3.0 * s * s - 6.0 * t * s,
            6.0 * t * s - 3.0 * t * t,
            3.0 * t * t,
        ],
    )
}

/// Position, dP/du and dP/dv.
fn eval(cp: &[DVec3; 16], u: f64, v: f64) -> (DVec3, DVec3, DVec3) {
    let (bu, dbu) = bernstein(u);
    let (bv, dbv) = bernstein(v);
    let (mut p, mut du, mut dv) = (DVec3::ZERO, DVec3::ZERO, DVec3::ZERO);
    for i in 0..4 {
        for j in 0..4 {
            let c = cp[4 * i + j];
            p += c * (bu[i] * bv[j]);
            du += c * (dbu[i] * bv[j]);
            dv += c * (bu[i] * dbv[j]);
        }
    }
    (p, du, dv)
}

/// The unit `cross(dP/du, dP/dv)`, or that of a nearby parameter moved towards the
/// patch centre where the patch is degenerate; `None` for a patch collapsed entirely.
fn stable_normal(cp: &[DVec3; 16], u: f64, v: f64) -> Option<DVec3> {
    let toward_centre = |t: f64, eps: f64| if t < 0.5 { t + eps } else { t - eps };
    [0.0, 1e-5, 1e-4, 1e-3, 1e-2, 5e-2].iter().find_map(|&eps| {
        let (_, du, dv) = eval(
            cp,
            toward_centre(u, eps).clamp(0.0, 1.0),
            toward_centre(v, eps).clamp(0.0, 1.0),
        );
        let c = du.cross(dv);
        let len = c.length();
        (len.is_finite() && len > 1e-9 * du.length() * dv.length() && len > 1e-300).then(|| c / len)
    })
}

/// Whether each patch's `cross(dP/du, dP/dv)` must be flipped to point outward.
fn orientation(patches: &[[DVec3; 16]]) -> Vec<bool> {
    // Directed boundaries, counter-clockwise in (u, v) for the normal cross(du, dv).
    const EDGES: [[usize; 4]; 4] = [
        [0, 4, 8, 12],
        [12, 13, 14, 15],
        [15, 11, 7, 3],
        [3, 2, 1, 0],
    ];
    let key = |p: DVec3| (p * 1e6).round().to_array().map(|x| x as i64);
    let mut edges: HashMap<Vec<[i64; 3]>, Vec<(usize, bool)>> = HashMap::new();
    for (k, cp) in patches.iter().enumerate() {
        for e in EDGES {
            let seq: Vec<[i64; 3]> = e.iter().map(|&i| key(cp[i])).collect();
            if seq.iter().all(|s| *s == seq[0]) {
                continue; // collapsed edge: no neighbour across it
            }
            let rev: Vec<[i64; 3]> = seq.iter().rev().copied().collect();
            let reversed = rev < seq;
            edges
                .entry(if reversed { rev } else { seq })
                .or_default()
                .push((k, reversed));
        }
    }
    let mut neighbours: Vec<Vec<(usize, bool)>> = vec![Vec::new(); patches.len()];
    for users in edges.values() {
        for (a, &(pa, ra)) in users.iter().enumerate() {
            for &(pb, rb) in &users[a + 1..] {
                // Consistent neighbours traverse the shared edge in opposite directions.
                neighbours[pa].push((pb, ra == rb));
                neighbours[pb].push((pa, ra == rb));
            }
        }
    }

    // Coarse triangles per patch: (centroid, area vector) for cross(du, dv) orientation.
    const N: usize = 8;
    let tris: Vec<Vec<(DVec3, DVec3)>> = patches
        .iter()
        .map(|cp| {
            let grid: Vec<DVec3> = (0..=N)
                .flat_map(|i| (0..=N).map(move |j| (i as f64 / N as f64, j as f64 / N as f64)))
                .map(|(u, v)| eval(cp, u, v).0)
                .collect();
            let at = |i: usize, j: usize| grid[i * (N + 1) + j];
            let mut out = Vec::with_capacity(2 * N * N);
            for i in 0..N {
                for j in 0..N {
                    for [a, b, c] in [
                        [at(i, j), at(i + 1, j), at(i, j + 1)],
                        [at(i, j + 1), at(i + 1, j), at(i + 1, j + 1)],
                    ] {
                        out.push(((a + b + c) / 3.0, (b - a).cross(c - a) * 0.5));
                    }
                }
            }
            out
        })
        .collect();
    let (weighted, area) = tris
        .iter()
        .flatten()
        .fold((DVec3::ZERO, 0.0), |(s, a), (c, n)| {
            let w = n.length();
            (s + *c * w, a + w)
        });
    let centre = if area > 0.0 {
        weighted / area
    } else {
        DVec3::ZERO
    };

    let mut flip = vec![false; patches.len()];
    let mut seen = vec![false; patches.len()];
    for start in 0..patches.len() {
        if seen[start] {
            continue;
        }
        seen[start] = true;
        let mut component = vec![start];
        let mut stack = vec![start];
        while let Some(k) = stack.pop() {
            for &(m, relative) in &neighbours[k] {
                if !seen[m] {
                    seen[m] = true;
                    flip[m] = flip[k] ^ relative;
                    component.push(m);
                    stack.push(m);
                }
            }
        }
        let flux: f64 = component
            .iter()
            .map(|&k| {
                let s = if flip[k] { -1.0 } else { 1.0 };
                s * tris[k]
                    .iter()
                    .map(|(c, n)| (*c - centre).dot(*n))
                    .sum::<f64>()
            })
            .sum();
        if flux < 0.0 {
            for &k in &component {
                flip[k] = !flip[k];
            }
        }
    }
    flip
}

#[cfg(test)]
mod tests {
    use super::*;

    fn v3(a: [f32; 3]) -> DVec3 {
        glam::Vec3::from_array(a).as_dvec3()
    }

    #[test]
    fn parses_the_standard_file() {
        let patches = parse_bpt(TEAPOT_BPT).unwrap();
        assert_eq!(patches.len(), 32);
        assert_eq!(patches[0][0], [1.4, 0.0, 2.4]);
    }

    #[test]
    fn parse_errors_name_the_line() {
        let e = parse_bpt("1\n1,2,3\n").unwrap_err().to_string();
        assert!(
            e.contains("line 2") && e.contains("16 comma-separated"),
            "{e}"
        );
        let e = parse_bpt("x").unwrap_err().to_string();
        assert!(e.contains("line 1") && e.contains("patch count"), "{e}");
        let body = "1\n1,1,1,1,1,1,1,1,1,1,1,1,1,1,1,17\n1\n0,0,0\n";
        let e = parse_bpt(body).unwrap_err().to_string();
        assert!(
            e.contains("line 2") && e.contains("from 1 to 1, found 17"),
            "{e}"
        );
        let e = parse_bpt("1\n1,1,1,1,1,1,1,1,1,1,1,1,1,1,1,1\n2\n0,0,0\n")
            .unwrap_err()
            .to_string();
        assert!(e.contains("line 5") && e.contains("end of file"), "{e}");
        let e = parse_bpt("0\n1\n0,nan,0\n").unwrap_err().to_string();
        assert!(e.contains("line 3") && e.contains("finite"), "{e}");
        assert!(parse_bpt("0\n0\n").unwrap().is_empty());
        assert!(parse_bpt("").is_err());
    }

    #[test]
    fn level_is_checked() {
        assert!(matches!(
            teapot(0),
            Err(ModelError::TessellationLevel { level: 0 })
        ));
        assert!(matches!(
            teapot(257),
            Err(ModelError::TessellationLevel { level: 257 })
        ));
        assert!(teapot(1).is_ok());
    }

    #[test]
    fn standard_teapot() {
        let level = 16;
        let mesh = teapot(level).unwrap();
        let per_patch = (level as usize + 1).pow(2);
        assert_eq!(mesh.vertices.len(), 32 * per_patch);
        assert_eq!(mesh.indices.len() % 3, 0);
        assert!(mesh.indices.len() > 32 * 16 * 16 * 6 * 9 / 10);
        assert!(mesh
            .indices
            .iter()
            .all(|&i| (i as usize) < mesh.vertices.len()));

        let (mut lo, mut hi) = (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY));
        for v in &mesh.vertices {
            let all = v
                .position
                .iter()
                .chain(&v.normal)
                .chain(&v.uv)
                .chain(&v.tangent_u)
                .chain(&v.tangent_v);
            assert!(all.copied().all(f32::is_finite), "{v:?}");
            assert!((v3(v.normal).length() - 1.0).abs() < 1e-5, "{v:?}");
            lo = lo.min(v3(v.position));
            hi = hi.max(v3(v.position));
        }
        assert!(
            (lo.x - -3.0).abs() < 0.1 && (hi.x - 3.43).abs() < 0.1,
            "{lo} {hi}"
        );
        assert!(
            (lo.y - -2.0).abs() < 0.01 && (hi.y - 2.0).abs() < 0.01,
            "{lo} {hi}"
        );
        assert!(lo.z.abs() < 0.01 && (hi.z - 3.15).abs() < 0.01, "{lo} {hi}");

        // Body patches: 5 to 12 of the file (0-based 4..12), below the rim, around the axis.
        let patches = parse_bpt(TEAPOT_BPT).unwrap();
        let body: Vec<usize> = (4..12).collect();
        for &k in &body {
            for c in [0, 3, 12, 15] {
                let p = patches[k][c];
                assert!(
                    (1.3..2.1).contains(&p[0].hypot(p[1])) && p[2] <= 2.4,
                    "{k} {p:?}"
                );
            }
        }
        let (mut out, mut total) = (0, 0);
        for &k in &body {
            for v in &mesh.vertices[k * per_patch..(k + 1) * per_patch] {
                let radial = DVec3::new(v.position[0] as f64, v.position[1] as f64, 0.0);
                total += 1;
                out += usize::from(v3(v.normal).dot(radial) > 0.0);
            }
        }
        assert!(out as f64 >= 0.95 * total as f64, "{out} of {total}");

        // The lid top and the bottom centre.
        let top = mesh
            .vertices
            .iter()
            .max_by(|a, b| a.position[2].total_cmp(&b.position[2]))
            .unwrap();
        assert!(top.normal[2] > 0.99, "{top:?}");
        let bottom: Vec<_> = mesh
            .vertices
            .iter()
            .filter(|v| v.position[2] < 1e-3 && v.position[0].hypot(v.position[1]) < 0.5)
            .collect();
        assert!(!bottom.is_empty());
        assert!(
            bottom.iter().all(|v| v.normal[2] < -0.99),
            "{:?}",
            bottom[0]
        );

        // Closed-ish surface: signed volume of the consistently wound mesh is positive.
        let volume: f64 = mesh
            .indices
            .chunks_exact(3)
            .map(|t| {
                let [a, b, c] = [0, 1, 2].map(|k| v3(mesh.vertices[t[k] as usize].position));
                a.dot(b.cross(c)) / 6.0
            })
            .sum();
        assert!(volume > 5.0, "{volume}");
        // Winding agrees with the normals.
        let agree = mesh
            .indices
            .chunks_exact(3)
            .filter(|t| {
                let [a, b, c] = [0, 1, 2].map(|k| v3(mesh.vertices[t[k] as usize].position));
                let n = v3(mesh.vertices[t[0] as usize].normal);
                (b - a).cross(c - a).dot(n) > 0.0
            })
            .count();
        assert!(agree as f64 > 0.99 * (mesh.indices.len() / 3) as f64);
    }

    #[test]
    fn tangents_are_the_derivatives() {
        let patches = parse_bpt(TEAPOT_BPT).unwrap();
        let level = 32;
        let mesh = tessellate(&patches[..1], level).unwrap();
        let n = level as usize + 1;
        let h = 1.0 / level as f64;
        // Central differences along rows and columns of the grid.
        for i in 1..n - 1 {
            for j in 1..n - 1 {
                let p = |i: usize, j: usize| v3(mesh.vertices[i * n + j].position);
                let v = &mesh.vertices[i * n + j];
                let du = (p(i + 1, j) - p(i - 1, j)) / (2.0 * h);
                let dv = (p(i, j + 1) - p(i, j - 1)) / (2.0 * h);
                assert!(
                    (du - v3(v.tangent_u)).length() < 2e-2 * (1.0 + du.length()),
                    "{du} {v:?}"
                );
                assert!(
                    (dv - v3(v.tangent_v)).length() < 2e-2 * (1.0 + dv.length()),
                    "{dv} {v:?}"
                );
            }
        }
    }
}
