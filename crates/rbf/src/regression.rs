//! Least-squares RBF regression on a fixed set of centres: `f(q) = p(q) + Σⱼ βⱼ ‖M(q − cⱼ)‖` with
//! the coefficients minimizing
//!
//! ```text
//! Σᵢ wᵢ ‖f(qᵢ) − vᵢ‖² + ρ · (tr A / n_b) · Σⱼ ‖βⱼ‖²,     A = Fᵀ W F,  n_b = centres + dim + 1,
//! ```
//!
//! where row `i` of `F` is `(‖M(qᵢ − c₁)‖ … ‖M(qᵢ − c_m)‖, 1, qᵢ)`. Unlike interpolation through
//! every centre, the fit averages over all samples, which is what inconsistent data (noise,
//! unmodelled shadows, normal errors) needs; the relative ridge `ρ` (on the RBF weights only,
//! not the polynomial) keeps the normal equations positive definite. Solved by a Cholesky factor
//! of the normal equations in f64 (faer), with `F` built in blocks of rows so that memory stays
//! `O(n_b²)`. [`farthest_points`] picks well-spread centres.

use crate::geometry::{check_matrix, check_metric, check_samples};
use crate::{Interpolant, RbfError, SplitMix64};
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::cholesky::llt::factor as llt;
use faer::linalg::matmul::matmul;
use faer::linalg::triangular_solve as tri;
use faer::reborrow::ReborrowMut;
use faer::{Accum, Mat, MatMut, Par};
use rayon::prelude::*;

/// Rows of the design matrix built at a time.
const BLOCK_ROWS: usize = 4096;

/// Fit the regression of the module documentation. `points` is `n × dim`, `values` `n × channels`,
/// `weights` `n` (each ≥ 0), `centres` `m × dim`, all in raw coordinates; `ridge` is `ρ ≥ 0`.
///
/// Errors: shapes that disagree, non-finite numbers, a bad metric or ridge, fewer weighted
/// samples than coefficients, or normal equations that are not positive definite (then raise
/// `ridge`).
#[allow(clippy::too_many_arguments)]
pub fn fit_least_squares(
    points: &[f64],
    dim: usize,
    values: &[f64],
    channels: usize,
    weights: &[f64],
    metric: &[f64],
    centres: &[f64],
    ridge: f64,
) -> Result<Interpolant, RbfError> {
    check_samples(points, dim, values, channels, weights)?;
    check_metric(metric, dim)?;
    let m = if centres.is_empty() { 0 } else { check_matrix(centres, dim, "centres")? };
    if let Some(i) = weights.iter().position(|w| !(w.is_finite() && *w >= 0.0)) {
        return Err(RbfError::NonFinite { what: "weights", row: i, column: 0 });
    }
    if !(ridge.is_finite() && ridge >= 0.0) {
        return Err(RbfError::Shape(format!("ridge {ridge} must be finite and ≥ 0")));
    }
    let nb = m + dim + 1;
    let used = weights.iter().filter(|&&w| w > 0.0).count();
    if used < nb {
        return Err(RbfError::TooFewPoints { points: used, dim: nb - 1 });
    }
    let (mut a, b) = normal_equations(points, dim, values, channels, weights, metric, centres, m);
    let trace: f64 = (0..nb).map(|j| a[(j, j)]).sum();
    for j in 0..m {
        a[(j, j)] += ridge * trace / nb as f64;
    }
    let coef = solve_spd(a, b)?;
    let lambda: Vec<f64> =
        (0..m).flat_map(|j| (0..channels).map(move |c| (j, c))).map(|(j, c)| coef[(j, c)]).collect();
    let poly: Vec<f64> = (0..dim + 1)
        .flat_map(|j| (0..channels).map(move |c| (j, c)))
        .map(|(j, c)| coef[(m + j, c)])
        .collect();
    Interpolant::from_parts(dim, channels, metric.to_vec(), centres.to_vec(), lambda, poly)
}

/// `A = Fᵀ W F` (`n_b × n_b`) and `B = Fᵀ W V` (`n_b × channels`), summed over blocks of rows.
#[allow(clippy::too_many_arguments)]
fn normal_equations(
    points: &[f64],
    dim: usize,
    values: &[f64],
    channels: usize,
    weights: &[f64],
    metric: &[f64],
    centres: &[f64],
    m: usize,
) -> (Mat<f64>, Mat<f64>) {
    let nb = m + dim + 1;
    let n = weights.len();
    let scaled_centres: Vec<f64> =
        centres.chunks_exact(dim.max(1)).flat_map(|c| c.iter().zip(metric).map(|(x, s)| x * s)).collect();
    let blocks: Vec<(Mat<f64>, Mat<f64>)> = (0..n.div_ceil(BLOCK_ROWS))
        .into_par_iter()
        .map(|blk| {
            let rows = blk * BLOCK_ROWS..((blk + 1) * BLOCK_ROWS).min(n);
            let mut f = Mat::<f64>::zeros(rows.len(), nb);
            let mut v = Mat::<f64>::zeros(rows.len(), channels);
            let mut q = vec![0.0; dim];
            for (r, i) in rows.enumerate() {
                let sw = weights[i].sqrt();
                for k in 0..dim {
                    q[k] = points[i * dim + k] * metric[k];
                }
                for j in 0..m {
                    let c = &scaled_centres[j * dim..(j + 1) * dim];
                    let d2: f64 = q.iter().zip(c).map(|(a, b)| (a - b) * (a - b)).sum();
                    f[(r, j)] = sw * d2.sqrt();
                }
                f[(r, m)] = sw;
                for k in 0..dim {
                    f[(r, m + 1 + k)] = sw * points[i * dim + k];
                }
                for c in 0..channels {
                    v[(r, c)] = sw * values[i * channels + c];
                }
            }
            let mut a = Mat::<f64>::zeros(nb, nb);
            let mut b = Mat::<f64>::zeros(nb, channels);
            matmul(a.as_mut(), Accum::Replace, f.transpose(), f.as_ref(), 1.0, Par::Seq);
            matmul(b.as_mut(), Accum::Replace, f.transpose(), v.as_ref(), 1.0, Par::Seq);
            (a, b)
        })
        .collect();
    let mut a = Mat::<f64>::zeros(nb, nb);
    let mut b = Mat::<f64>::zeros(nb, channels);
    // Summed in block order, so the result does not depend on the thread count.
    for (ba, bb) in &blocks {
        a += ba;
        b += bb;
    }
    (a, b)
}

/// Solve `A X = B` for symmetric positive definite `A` by Cholesky.
fn solve_spd(mut a: Mat<f64>, mut b: Mat<f64>) -> Result<Mat<f64>, RbfError> {
    let nb = a.nrows();
    let par = Par::Seq;
    let req = llt::cholesky_in_place_scratch::<f64>(nb, par, Default::default());
    let mut mem = MemBuffer::new(req);
    llt::cholesky_in_place(a.as_mut(), Default::default(), par, MemStack::new(&mut mem), Default::default())
        .map_err(|_| {
            RbfError::Numerical(
                "least-squares normal equations are not positive definite: centres nearly coincide or the \
                 samples do not span the polynomial; raise the ridge"
                    .into(),
            )
        })?;
    let l = a.as_ref();
    let mut x: MatMut<'_, f64> = b.as_mut();
    tri::solve_lower_triangular_in_place(l, x.rb_mut(), par);
    tri::solve_upper_triangular_in_place(l.transpose(), x.rb_mut(), par);
    Ok(b)
}

/// Indices of `count` well-spread points among `points` (`n × dim`) in the metric: a seeded first
/// pick, then each next point the farthest from those chosen (exact duplicates are never chosen
/// twice; fewer are returned when fewer distinct points exist).
pub fn farthest_points(points: &[f64], dim: usize, metric: &[f64], count: usize, seed: u64) -> Vec<usize> {
    let n = points.len().checked_div(dim).unwrap_or(0);
    if n == 0 || count == 0 {
        return Vec::new();
    }
    let scaled: Vec<f64> =
        points.chunks_exact(dim).flat_map(|p| p.iter().zip(metric).map(|(x, s)| x * s)).collect();
    let dist2 = |a: usize, b: usize| -> f64 {
        (0..dim).map(|k| (scaled[a * dim + k] - scaled[b * dim + k]).powi(2)).sum()
    };
    let first = SplitMix64::new(seed).below(n);
    let mut chosen = vec![first];
    let mut nearest: Vec<f64> = (0..n).map(|i| dist2(i, first)).collect();
    while chosen.len() < count.min(n) {
        let (far, d) = nearest
            .iter()
            .enumerate()
            .fold((0, -1.0), |best, (i, &d)| if d > best.1 { (i, d) } else { best });
        if d <= 0.0 {
            break;
        }
        chosen.push(far);
        nearest.par_iter_mut().enumerate().for_each(|(i, best)| *best = best.min(dist2(i, far)));
    }
    chosen
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grid(n: usize) -> Vec<f64> {
        (0..n * n).flat_map(|i| [(i % n) as f64 / n as f64, (i / n) as f64 / n as f64]).collect()
    }

    #[test]
    fn reproduces_an_affine_function_exactly_and_a_smooth_one_closely() {
        let pts = grid(30);
        let centres_idx = farthest_points(&pts, 2, &[1.0, 1.0], 40, 3);
        assert_eq!(centres_idx.len(), 40);
        let centres: Vec<f64> = centres_idx.iter().flat_map(|&i| pts[2 * i..2 * i + 2].to_vec()).collect();
        let w = vec![1.0; pts.len() / 2];
        let affine: Vec<f64> = pts.chunks(2).map(|p| 0.5 + 2.0 * p[0] - p[1]).collect();
        let f = fit_least_squares(&pts, 2, &affine, 1, &w, &[1.0, 1.0], &centres, 1e-6).unwrap();
        for (p, v) in pts.chunks(2).zip(&affine) {
            let mut out = [0.0];
            f.eval_f64(p, &mut out);
            assert!((out[0] - v).abs() < 1e-6, "{} vs {v}", out[0]);
        }
        // Least squares over the same function space cannot do worse at the samples than the
        // interpolant through the centres alone.
        let smooth: Vec<f64> = pts.chunks(2).map(|p| (3.0 * p[0]).sin() * (2.0 * p[1]).cos()).collect();
        let ls = fit_least_squares(&pts, 2, &smooth, 1, &w, &[1.0, 1.0], &centres, 1e-12).unwrap();
        let at_centres: Vec<f64> = centres_idx.iter().map(|&i| smooth[i]).collect();
        let exact = Interpolant::fit(&centres, 2, &at_centres, 1, &[1.0, 1.0], 0.0).unwrap();
        let rms = |f: &Interpolant| {
            let s: f64 = pts
                .chunks(2)
                .zip(&smooth)
                .map(|(p, v)| {
                    let mut out = [0.0];
                    f.eval_f64(p, &mut out);
                    (out[0] - v).powi(2)
                })
                .sum();
            (s / smooth.len() as f64).sqrt()
        };
        let (rms_ls, rms_exact) = (rms(&ls), rms(&exact));
        assert!(rms_ls <= rms_exact * (1.0 + 1e-9), "least squares {rms_ls} vs interpolation {rms_exact}");
        assert!(rms_ls < 0.02, "{rms_ls}");
    }

    #[test]
    fn zero_weights_ignore_their_samples_and_bad_inputs_are_errors() {
        let pts = grid(12);
        let n = pts.len() / 2;
        let centres: Vec<f64> = farthest_points(&pts, 2, &[1.0, 1.0], 10, 0)
            .iter()
            .flat_map(|&i| pts[2 * i..2 * i + 2].to_vec())
            .collect();
        let mut v: Vec<f64> = pts.chunks(2).map(|p| p[0] + p[1]).collect();
        let mut w = vec![1.0; n];
        v[7] = 1e6;
        w[7] = 0.0;
        let f = fit_least_squares(&pts, 2, &v, 1, &w, &[1.0, 1.0], &centres, 1e-6).unwrap();
        let mut out = [0.0];
        f.eval_f64(&pts[14..16], &mut out);
        assert!((out[0] - (pts[14] + pts[15])).abs() < 1e-6);
        assert!(fit_least_squares(&pts, 2, &v, 1, &w[1..], &[1.0, 1.0], &centres, 1e-6).is_err());
        assert!(fit_least_squares(&pts, 2, &v, 1, &w, &[1.0, 1.0], &centres, -1.0).is_err());
        assert!(fit_least_squares(&pts[..8], 2, &v[..4], 1, &w[..4], &[1.0, 1.0], &centres, 1e-6).is_err());
    }

    #[test]
    fn farthest_points_are_distinct_and_spread() {
        let pts = grid(10);
        let idx = farthest_points(&pts, 2, &[1.0, 1.0], 4, 0);
        let mut sorted = idx.clone();
        sorted.sort_unstable();
        sorted.dedup();
        assert_eq!(sorted.len(), 4);
        // Duplicates only: one point.
        assert_eq!(farthest_points(&[0.5, 0.5, 0.5, 0.5], 2, &[1.0, 1.0], 3, 0).len(), 1);
    }
}
