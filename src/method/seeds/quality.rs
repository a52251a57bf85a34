//! Scoring of seed sets and best-of-M selection (docs/method.md 2, "Quality"), plus the
//! comparison point sets (Halton, uniform random) and the comparison table.

use serde::Serialize;

use super::rng::{derive_seed, Rng};
use super::{check_candidates, check_order, SeedError, SeedSet};

/// Quality of a point set on the toroidal unit square. Higher `score` is better.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Quality {
    /// Minimum toroidal distance between the points, divided by the hexagonal-packing
    /// distance `sqrt(2 / (sqrt(3) n))` for n points (1 for a perfect hexagonal
    /// lattice).
    pub min_dist: f64,
    /// The same over the level-transition set: the points together with their 2x2
    /// dense copy (`(p + q) / 2` for the four quadrants q), coincident points merged,
    /// normalised for the merged count. For a nested set (every seed set here) the
    /// points are a subset of the dense copy, so this is the dense set of 4n points
    /// alone; for a set that is not nested (random, Halton) both levels are visible
    /// while zooming and near-coincident pairs pull it down.
    pub min_dist_dense: f64,
    /// Anisotropy of the nearest-neighbour vectors `d` of the points: the magnitude of
    /// the mean of `exp(2 i theta(d))` (a point with several equidistant nearest
    /// neighbours contributes their average). 0 = isotropic, 1 = all aligned.
    pub direction_bias: f64,
    /// `min(min_dist, min_dist_dense) - 0.5 * direction_bias`.
    pub score: f64,
}

/// Points closer than this (toroidally) are one point in the transition set.
const MERGE_EPS: f64 = 1e-9;

/// The hexagonal-packing distance for `n` points in the unit square.
fn hex_dist(n: usize) -> f64 {
    (2.0 / (3f64.sqrt() * n as f64)).sqrt()
}

/// Shortest toroidal difference vector `b - a`.
fn torus_delta(a: [f64; 2], b: [f64; 2]) -> [f64; 2] {
    let mut dx = b[0] - a[0];
    let mut dy = b[1] - a[1];
    dx -= dx.round();
    dy -= dy.round();
    [dx, dy]
}

/// Minimum squared toroidal distance and, per point, its nearest-neighbour vector.
/// O(n^2).
fn nearest(points: &[[f64; 2]]) -> (f64, Vec<[f64; 2]>) {
    let n = points.len();
    let mut best = vec![(f64::INFINITY, [0.0, 0.0]); n];
    let mut min_d2 = f64::INFINITY;
    for i in 0..n {
        for j in i + 1..n {
            let d = torus_delta(points[i], points[j]);
            let d2 = d[0] * d[0] + d[1] * d[1];
            if d2 < best[i].0 {
                best[i] = (d2, d);
            }
            if d2 < best[j].0 {
                best[j] = (d2, [-d[0], -d[1]]);
            }
            min_d2 = min_d2.min(d2);
        }
    }
    (min_d2, best.into_iter().map(|(_, d)| d).collect())
}

/// Scores a point set on the toroidal unit square (see [`Quality`]). Coordinates are
/// taken mod 1. Fewer than two points give `min_dist = 1`, no bias.
pub fn quality(points: &[[f64; 2]]) -> Quality {
    let pts: Vec<[f64; 2]> = points
        .iter()
        .map(|p| [p[0].rem_euclid(1.0), p[1].rem_euclid(1.0)])
        .collect();
    let n = pts.len();
    if n < 2 {
        return Quality {
            min_dist: 1.0,
            min_dist_dense: 1.0,
            direction_bias: 0.0,
            score: 1.0,
        };
    }
    let (min_d2, nn) = nearest(&pts);
    let min_dist = min_d2.sqrt() / hex_dist(n);

    // Orientation of nearest-neighbour vectors; equidistant nearest neighbours (ties,
    // as in lattices) all count, each point weighing 1 in total.
    let (mut c, mut s) = (0.0, 0.0);
    for (i, p) in pts.iter().enumerate() {
        let r2 = nn[i][0] * nn[i][0] + nn[i][1] * nn[i][1];
        if r2 <= 0.0 {
            continue;
        }
        let limit = r2 * (1.0 + 1e-9);
        let (mut pc, mut ps, mut k) = (0.0, 0.0, 0u32);
        for (j, o) in pts.iter().enumerate() {
            let d = torus_delta(*p, *o);
            let d2 = d[0] * d[0] + d[1] * d[1];
            if j != i && d2 <= limit {
                pc += (d[0] * d[0] - d[1] * d[1]) / d2;
                ps += 2.0 * d[0] * d[1] / d2;
                k += 1;
            }
        }
        if k > 0 {
            c += pc / f64::from(k);
            s += ps / f64::from(k);
        }
    }
    let direction_bias = (c * c + s * s).sqrt() / n as f64;

    // Transition set: the dense copy plus those points not already in it.
    let mut trans: Vec<[f64; 2]> = Vec::with_capacity(5 * n);
    for q in [[0.0, 0.0], [1.0, 0.0], [0.0, 1.0], [1.0, 1.0]] {
        for p in &pts {
            trans.push([(p[0] + q[0]) * 0.5, (p[1] + q[1]) * 0.5]);
        }
    }
    let dense_len = trans.len();
    for p in &pts {
        let dup = trans[..dense_len].iter().any(|&d| {
            let t = torus_delta(*p, d);
            t[0].abs() < MERGE_EPS && t[1].abs() < MERGE_EPS
        });
        if !dup {
            trans.push(*p);
        }
    }
    let (min_t2, _) = nearest(&trans);
    let min_dist_dense = min_t2.sqrt() / hex_dist(trans.len());

    Quality {
        min_dist,
        min_dist_dense,
        direction_bias,
        score: min_dist.min(min_dist_dense) - 0.5 * direction_bias,
    }
}

/// The best (highest [`Quality::score`], first on ties) of `candidates` random de
/// Bruijn seed sets of order `order`, candidate `c` built from a seed derived from
/// `rng_seed` and `c`. Deterministic.
pub fn select_best(
    order: u32,
    candidates: u32,
    rng_seed: u64,
) -> Result<(SeedSet, Quality), SeedError> {
    check_order(order)?;
    check_candidates(candidates)?;
    let mut best: Option<(SeedSet, Quality)> = None;
    for c in 0..candidates {
        let set = SeedSet::random_de_bruijn(order, derive_seed(rng_seed, u64::from(c)))?;
        let q = quality(&set.points_f64());
        let better = match &best {
            None => true,
            Some((_, b)) => q.score > b.score,
        };
        if better {
            best = Some((set, q));
        }
    }
    best.ok_or(SeedError::ZeroCandidates)
}

/// One selected (best-of-`candidates`) set per layer, layer `l` from its own seed
/// derived from `rng_seed` and `l`.
pub fn layer_sets(
    layers: u32,
    order: u32,
    candidates: u32,
    rng_seed: u64,
) -> Result<Vec<SeedSet>, SeedError> {
    if layers == 0 {
        return Err(SeedError::ZeroLayers);
    }
    check_order(order)?;
    check_candidates(candidates)?;
    (0..layers)
        .map(|l| {
            let seed = derive_seed(rng_seed ^ 0xA5A5_0000_0000_0000, u64::from(l));
            select_best(order, candidates, seed).map(|(s, _)| s)
        })
        .collect()
}

fn radical_inverse(mut i: usize, base: usize) -> f64 {
    let inv = 1.0 / base as f64;
    let mut f = inv;
    let mut r = 0.0;
    while i > 0 {
        r += (i % base) as f64 * f;
        i /= base;
        f *= inv;
    }
    r
}

/// The first `n` points (indices 0..n, so starting at the origin) of the Halton
/// sequence with bases 2 and 3.
pub fn halton(n: usize) -> Vec<[f64; 2]> {
    (0..n)
        .map(|i| [radical_inverse(i, 2), radical_inverse(i, 3)])
        .collect()
}

/// `n` independent uniform points in `[0, 1)^2`, deterministic for `rng_seed`.
pub fn uniform_random(n: usize, rng_seed: u64) -> Vec<[f64; 2]> {
    let mut rng = Rng::new(rng_seed);
    (0..n).map(|_| [rng.next_f64(), rng.next_f64()]).collect()
}

/// How many sets the "mean over" rows of [`comparison_table`] average.
const MEAN_OVER: u32 = 16;

fn mean(qs: &[Quality]) -> Quality {
    let k = qs.len() as f64;
    let f = |g: fn(&Quality) -> f64| qs.iter().map(g).sum::<f64>() / k;
    Quality {
        min_dist: f(|q| q.min_dist),
        min_dist_dense: f(|q| q.min_dist_dense),
        direction_bias: f(|q| q.direction_bias),
        score: f(|q| q.score),
    }
}

/// A markdown table comparing, for each order in `orders` (N = 4^K): the selected
/// (best-of-`candidates`) de Bruijn set, unselected random de Bruijn sets (mean of
/// 16), uniform random sets (mean of 16) and the Halton (2, 3) points.
pub fn comparison_table(
    orders: &[u32],
    candidates: u32,
    rng_seed: u64,
) -> Result<String, SeedError> {
    check_candidates(candidates)?;
    let mut out = String::new();
    out.push_str("| N | point set | min_dist | min_dist_dense | direction_bias | score |\n");
    out.push_str("|---:|---|---:|---:|---:|---:|\n");
    let mut row = |n: usize, name: &str, q: &Quality| {
        out.push_str(&format!(
            "| {n} | {name} | {:.3} | {:.3} | {:.3} | {:.3} |\n",
            q.min_dist, q.min_dist_dense, q.direction_bias, q.score
        ));
    };
    for (oi, &order) in orders.iter().enumerate() {
        check_order(order)?;
        let n = 1usize << (2 * order);
        let base = derive_seed(rng_seed, 1000 + oi as u64);
        let (_, best) = select_best(order, candidates, base)?;
        let mut unsel = Vec::new();
        let mut unif = Vec::new();
        for t in 0..MEAN_OVER {
            let s = SeedSet::random_de_bruijn(order, derive_seed(base ^ 1, u64::from(t)))?;
            unsel.push(quality(&s.points_f64()));
            unif.push(quality(&uniform_random(
                n,
                derive_seed(base ^ 2, u64::from(t)),
            )));
        }
        row(n, &format!("de Bruijn, best of {candidates}"), &best);
        row(
            n,
            &format!("de Bruijn, unselected (mean of {MEAN_OVER})"),
            &mean(&unsel),
        );
        row(
            n,
            &format!("uniform random (mean of {MEAN_OVER})"),
            &mean(&unif),
        );
        row(n, "Halton (2, 3)", &quality(&halton(n)));
    }
    Ok(out)
}
