//! The cost model's fit: non-negative least squares of the configurations' times
//! on their counts, relative to the time.

use serde::Serialize;

/// A fitted model: ns per unit of each term.
#[derive(Clone, Debug, Serialize)]
pub(super) struct Model {
    pub(super) name: &'static str,
    /// Which time it fits ([`super::GPU_TIMER`] or [`super::RASTER_CPU`]), a median per
    /// configuration.
    pub(super) time: &'static str,
    /// ns per frame, covered pixel (or lane), reached layer, candidate seed and
    /// textured hit ([`super::TERMS`]).
    pub(super) ns: [f64; 5],
    /// Root mean square of the relative residuals.
    pub(super) rms_relative: f64,
    /// Largest relative residual.
    pub(super) max_relative: f64,
    /// The time fitted per configuration, in order.
    pub(super) measured_ms: Vec<f64>,
    /// Predicted ms per configuration, in order.
    pub(super) predicted_ms: Vec<f64>,
}

pub(super) fn fit_model(
    name: &'static str,
    time: &'static str,
    rows: &[[f64; 5]],
    ms: &[f64],
) -> Model {
    // Relative least squares: the timing noise grows with the time.
    let coef = nnls_relative(rows, ms);
    let predicted_ms: Vec<f64> = rows.iter().map(|r| dot(r, &coef)).collect();
    let rel: Vec<f64> = predicted_ms
        .iter()
        .zip(ms)
        .map(|(p, t)| (p - t) / t)
        .collect();
    Model {
        name,
        time,
        ns: coef.map(|c| c * 1e6),
        rms_relative: (rel.iter().map(|r| r * r).sum::<f64>() / rel.len().max(1) as f64).sqrt(),
        max_relative: rel.iter().fold(0.0, |a, r| a.max(r.abs())),
        measured_ms: ms.to_vec(),
        predicted_ms,
    }
}

fn dot<const N: usize>(a: &[f64; N], b: &[f64; N]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// Non-negative least squares of `t ≈ rows · x` in relative terms (each row
/// weighted by 1 / t): the best of the unconstrained solutions on every subset of
/// the terms whose coefficients are all >= 0 (with a handful of terms, trying
/// every active set is exact and cheap). Rows with t <= 0 are left out.
fn nnls_relative<const N: usize>(rows: &[[f64; N]], ms: &[f64]) -> [f64; N] {
    let (a, b): (Vec<[f64; N]>, Vec<f64>) = rows
        .iter()
        .zip(ms)
        .filter(|(_, &t)| t > 0.0 && t.is_finite())
        .map(|(r, &t)| (r.map(|v| v / t), 1.0))
        .unzip();
    let residual =
        |x: &[f64; N]| -> f64 { a.iter().zip(&b).map(|(r, t)| (dot(r, x) - t).powi(2)).sum() };
    let mut best = ([0.0; N], residual(&[0.0; N]));
    for subset in 1u32..(1 << N) {
        let cols: Vec<usize> = (0..N).filter(|&k| subset >> k & 1 == 1).collect();
        let Some(sol) = least_squares(&a, &b, &cols) else {
            continue;
        };
        if sol.iter().any(|&v| v < 0.0) {
            continue;
        }
        let mut x = [0.0; N];
        for (&k, v) in cols.iter().zip(sol) {
            x[k] = v;
        }
        let r = residual(&x);
        if r < best.1 {
            best = (x, r);
        }
    }
    best.0
}

/// Unconstrained least squares on the columns `cols` of `a` (normal equations on
/// unit-scaled columns, Gaussian elimination with partial pivoting); `None` where
/// the columns are (nearly) dependent.
fn least_squares<const N: usize>(a: &[[f64; N]], b: &[f64], cols: &[usize]) -> Option<Vec<f64>> {
    let n = cols.len();
    let scale: Vec<f64> = cols
        .iter()
        .map(|&k| a.iter().map(|r| r[k] * r[k]).sum::<f64>().sqrt())
        .collect();
    if scale.iter().any(|&s| s <= 0.0 || !s.is_finite()) {
        return None;
    }
    // [A^T A | A^T b] on the scaled columns.
    let mut m = vec![vec![0.0; n + 1]; n];
    for (r, &t) in a.iter().zip(b) {
        for i in 0..n {
            let ai = r[cols[i]] / scale[i];
            for j in 0..n {
                m[i][j] += ai * r[cols[j]] / scale[j];
            }
            m[i][n] += ai * t;
        }
    }
    for col in 0..n {
        let pivot = (col..n).max_by(|&i, &j| m[i][col].abs().total_cmp(&m[j][col].abs()))?;
        if m[pivot][col].abs() < 1e-12 {
            return None;
        }
        m.swap(col, pivot);
        let pivot_row = m[col].clone();
        for (row, r) in m.iter_mut().enumerate() {
            if row != col {
                let f = r[col] / pivot_row[col];
                for (v, p) in r[col..].iter_mut().zip(&pivot_row[col..]) {
                    *v -= f * p;
                }
            }
        }
    }
    Some((0..n).map(|i| m[i][n] / m[i][i] / scale[i]).collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Deterministic rows: a frame constant, then counts in [0, 1e6).
    fn rows(n: usize) -> Vec<[f64; 5]> {
        let mut state = 0x2545_f491_4f6c_dd1du64;
        let mut next = || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as f64 / (1u64 << 53) as f64 * 1e6
        };
        (0..n)
            .map(|_| [1.0, next(), next(), next(), next()])
            .collect()
    }

    #[test]
    fn the_fit_recovers_known_coefficients() {
        let truth = [0.4, 30e-6, 5e-6, 12e-6, 40e-6]; // ms per count
        let a = rows(24);
        let t: Vec<f64> = a.iter().map(|r| dot(r, &truth)).collect();
        let x = nnls_relative(&a, &t);
        for (got, want) in x.iter().zip(truth) {
            assert!((got - want).abs() <= 1e-9 * want, "{x:?} vs {truth:?}");
        }
    }

    #[test]
    fn the_fit_keeps_coefficients_non_negative() {
        // The time does not depend on the fourth term, and noise of 0.1% pushes
        // its unconstrained coefficient around zero: the fit never makes it
        // negative and still finds the others.
        let a = rows(24);
        let truth = [0.4, 30e-6, 5e-6, 0.0, 40e-6];
        let t: Vec<f64> = a
            .iter()
            .enumerate()
            .map(|(i, r)| dot(r, &truth) * (1.0 + if i % 2 == 0 { 1e-3 } else { -1e-3 }))
            .collect();
        let x = nnls_relative(&a, &t);
        assert!(x.iter().all(|&v| v >= 0.0), "{x:?}");
        for k in [1, 2, 4] {
            assert!((x[k] - truth[k]).abs() <= 0.02 * truth[k], "{x:?}");
        }
        assert!(x[3] <= 1e-7, "{x:?}");
        // A term that would need a negative coefficient is dropped.
        let t: Vec<f64> = a.iter().map(|r| 1.0 + r[1] * 1e-6 - r[3] * 1e-7).collect();
        let x = nnls_relative(&a, &t);
        assert_eq!(x[3], 0.0, "{x:?}");
        assert!(x.iter().all(|&v| v >= 0.0), "{x:?}");
    }

    #[test]
    fn dependent_columns_have_no_solution() {
        let a = vec![[1.0, 2.0], [2.0, 4.0]];
        assert!(least_squares(&a, &[1.0, 2.0], &[0, 1]).is_none());
        let x = least_squares(&a, &[1.0, 2.0], &[0]).unwrap();
        assert!((x[0] - 1.0).abs() < 1e-12);
    }
}
