//! Input checks and the affine geometry of a centre set: metric scaling, duplicate detection, the
//! choice of `d + 1` well-spread "anchor" points and barycentric (Lagrange) coordinates about them.
//!
//! The anchors carry the degree-1 polynomial: every other centre is expressed relative to them, which
//! is what lets the saddle-point system be reduced to a definite one (see `saddle.rs`).

use crate::RbfError;

/// Checks that `data` is `rows × cols` of finite numbers; returns `rows`.
pub(crate) fn check_matrix(data: &[f64], cols: usize, what: &'static str) -> Result<usize, RbfError> {
    if cols == 0 {
        return Err(RbfError::Shape(format!("{what}: zero columns")));
    }
    if !data.len().is_multiple_of(cols) {
        return Err(RbfError::Shape(format!(
            "{what}: length {} is not a multiple of the row width {cols}",
            data.len()
        )));
    }
    if let Some(i) = data.iter().position(|x| !x.is_finite()) {
        return Err(RbfError::NonFinite { what, row: i / cols, column: i % cols });
    }
    Ok(data.len() / cols)
}

/// Checks that `points` (`n × dim`), `values` (`n × channels`) and `weights` (`n`) agree and
/// are finite; returns `n`.
pub(crate) fn check_samples(
    points: &[f64],
    dim: usize,
    values: &[f64],
    channels: usize,
    weights: &[f64],
) -> Result<usize, RbfError> {
    let n = check_matrix(points, dim, "points")?;
    let nv = check_matrix(values, channels, "values")?;
    if nv != n {
        return Err(RbfError::Shape(format!("{n} points but {nv} rows of values")));
    }
    if weights.len() != n {
        return Err(RbfError::Shape(format!("{n} points but {} weights", weights.len())));
    }
    check_matrix(weights, 1, "weights")?;
    Ok(n)
}

/// Checks that the metric has `dim` finite, strictly positive entries.
pub(crate) fn check_metric(metric: &[f64], dim: usize) -> Result<(), RbfError> {
    if metric.len() != dim {
        return Err(RbfError::Shape(format!("metric has {} entries, dimension is {dim}", metric.len())));
    }
    if let Some((index, &value)) = metric.iter().enumerate().find(|(_, m)| !(m.is_finite() && **m > 0.0)) {
        return Err(RbfError::Metric { index, value });
    }
    Ok(())
}

/// Multiplies every coordinate by its metric entry (row-major `n × dim`).
pub(crate) fn scale(points: &[f64], metric: &[f64]) -> Vec<f64> {
    let dim = metric.len();
    // `+ 0.0` turns -0.0 into +0.0 so that duplicate detection by sorting sees them as equal.
    points.iter().enumerate().map(|(i, x)| x * metric[i % dim] + 0.0).collect()
}

/// Lexicographic total order on rows, used to find exact duplicates by sorting.
fn cmp_rows(a: &[f64], b: &[f64]) -> std::cmp::Ordering {
    for (x, y) in a.iter().zip(b) {
        match x.total_cmp(y) {
            std::cmp::Ordering::Equal => {}
            other => return other,
        }
    }
    std::cmp::Ordering::Equal
}

/// The first pair (by sorted order, reported smaller index first) of rows of `scaled` that are equal.
pub(crate) fn find_duplicate(scaled: &[f64], dim: usize) -> Option<(usize, usize)> {
    let n = scaled.len() / dim;
    let row = |i: usize| &scaled[i * dim..(i + 1) * dim];
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_unstable_by(|&a, &b| cmp_rows(row(a), row(b)).then(a.cmp(&b)));
    // `+0.0` and `-0.0` differ under total_cmp but are the same point: compare by value too.
    order.windows(2).find(|w| row(w[0]) == row(w[1])).map(|w| (w[0].min(w[1]), w[0].max(w[1])))
}

/// Picks `dim + 1` rows of `scaled` (among `candidates`) that span a simplex of large volume:
/// the point farthest from the centroid, then repeatedly the point farthest from the affine hull of
/// those already chosen. Returns `None` if all candidates lie in a hyperplane (relative tolerance
/// 1e-9 of the spread). Deterministic: ties go to the earlier candidate.
pub(crate) fn choose_anchors(scaled: &[f64], dim: usize, candidates: &[usize]) -> Option<Vec<usize>> {
    let row = |i: usize| &scaled[i * dim..(i + 1) * dim];
    let mut centroid = vec![0.0; dim];
    for &i in candidates {
        for (c, x) in centroid.iter_mut().zip(row(i)) {
            *c += x;
        }
    }
    centroid.iter_mut().for_each(|c| *c /= candidates.len() as f64);
    let dist2 = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum::<f64>();
    let argmax = |score: &dyn Fn(usize) -> f64| {
        let mut best = (f64::NEG_INFINITY, usize::MAX);
        for &i in candidates {
            let s = score(i);
            if s > best.0 {
                best = (s, i);
            }
        }
        best
    };
    let (_, first) = argmax(&|i| dist2(row(i), &centroid));
    let mut anchors = vec![first];
    // Orthonormal basis of the span of (anchor_k - anchor_0), by Gram-Schmidt.
    let mut basis: Vec<Vec<f64>> = Vec::new();
    let origin = row(first).to_vec();
    let mut spread = 0.0;
    let residual = |x: &[f64], basis: &[Vec<f64>]| {
        let mut r: Vec<f64> = x.iter().zip(&origin).map(|(a, b)| a - b).collect();
        for b in basis {
            let p: f64 = r.iter().zip(b).map(|(x, y)| x * y).sum();
            r.iter_mut().zip(b).for_each(|(x, y)| *x -= p * y);
        }
        r
    };
    for _ in 0..dim {
        let (d2, next) = argmax(&|i| residual(row(i), &basis).iter().map(|x| x * x).sum());
        if anchors.len() == 1 {
            spread = d2.sqrt();
        }
        if d2.is_nan() || d2.sqrt() <= 1e-9 * spread || spread == 0.0 {
            return None;
        }
        let r = residual(row(next), &basis);
        let norm = r.iter().map(|x| x * x).sum::<f64>().sqrt();
        basis.push(r.iter().map(|x| x / norm).collect());
        anchors.push(next);
    }
    Some(anchors)
}

/// Barycentric coordinates with respect to `dim + 1` affinely independent anchors:
/// `L(x)` with `Σ Lₖ = 1` and `Σ Lₖ aₖ = x`. `L` reproduces every degree-1 polynomial exactly.
#[derive(Debug, Clone)]
pub(crate) struct Affine {
    dim: usize,
    origin: Vec<f64>,
    /// Inverse of `T = [a₁ − a₀, …, a_d − a₀]`, row-major `dim × dim`.
    t_inv: Vec<f64>,
}

impl Affine {
    /// From anchor coordinates (row-major `(dim + 1) × dim`); `None` if they are affinely dependent.
    pub(crate) fn new(anchors: &[f64], dim: usize) -> Option<Self> {
        let origin = anchors[..dim].to_vec();
        // T[r][c] = anchors[c + 1][r] - origin[r]
        let mut t = vec![0.0; dim * dim];
        for r in 0..dim {
            for c in 0..dim {
                t[r * dim + c] = anchors[(c + 1) * dim + r] - origin[r];
            }
        }
        let t_inv = invert(&t, dim)?;
        Some(Self { dim, origin, t_inv })
    }

    /// Writes the `dim + 1` barycentric coordinates of `x` into `out`.
    pub(crate) fn lagrange(&self, x: &[f64], out: &mut [f64]) {
        let d = self.dim;
        let mut sum = 0.0;
        for k in 0..d {
            let beta: f64 = (0..d).map(|c| self.t_inv[k * d + c] * (x[c] - self.origin[c])).sum();
            out[k + 1] = beta;
            sum += beta;
        }
        out[0] = 1.0 - sum;
    }

    /// Turns polynomial values at the anchors (`(dim + 1) × channels`) into coefficients
    /// `(dim + 1) × channels`: row 0 the constant, row `1 + j` the coefficient of coordinate `j`.
    pub(crate) fn coefficients(&self, at_anchors: &[f64], channels: usize) -> Vec<f64> {
        let d = self.dim;
        let mut out = vec![0.0; (d + 1) * channels];
        for ch in 0..channels {
            let p0 = at_anchors[ch];
            // gradient g = T^{-T} δ, δ_k = p(a_{k+1}) - p(a_0)
            for j in 0..d {
                let g: f64 =
                    (0..d).map(|k| self.t_inv[k * d + j] * (at_anchors[(k + 1) * channels + ch] - p0)).sum();
                out[(1 + j) * channels + ch] = g;
            }
            let dot: f64 = (0..d).map(|j| out[(1 + j) * channels + ch] * self.origin[j]).sum();
            out[ch] = p0 - dot;
        }
        out
    }
}

/// Inverse of a small row-major matrix by Gauss-Jordan elimination with partial pivoting;
/// `None` if it is singular to working precision.
pub(crate) fn invert(a: &[f64], n: usize) -> Option<Vec<f64>> {
    let mut m = a.to_vec();
    let mut inv = vec![0.0; n * n];
    (0..n).for_each(|i| inv[i * n + i] = 1.0);
    let scale = a.iter().fold(0.0f64, |s, x| s.max(x.abs()));
    for col in 0..n {
        let pivot = (col..n).max_by(|&i, &j| m[i * n + col].abs().total_cmp(&m[j * n + col].abs()))?;
        if m[pivot * n + col].is_nan() || m[pivot * n + col].abs() <= 1e-13 * scale {
            return None;
        }
        for c in 0..n {
            m.swap(col * n + c, pivot * n + c);
            inv.swap(col * n + c, pivot * n + c);
        }
        let p = m[col * n + col];
        for c in 0..n {
            m[col * n + c] /= p;
            inv[col * n + c] /= p;
        }
        for r in 0..n {
            if r != col {
                let f = m[r * n + col];
                if f != 0.0 {
                    for c in 0..n {
                        m[r * n + c] -= f * m[col * n + c];
                        inv[r * n + c] -= f * inv[col * n + c];
                    }
                }
            }
        }
    }
    Some(inv)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lagrange_reproduces_affine_maps_and_coefficients_invert_it() {
        let anchors = [0.1, 0.2, 1.3, -0.1, 0.4, 0.9, 0.0, 0.0];
        // 2-D but only 3 anchors needed: use first three rows
        let aff = Affine::new(&anchors[..6], 2).unwrap();
        let x = [0.37, -0.58];
        let mut l = [0.0; 3];
        aff.lagrange(&x, &mut l);
        assert!((l.iter().sum::<f64>() - 1.0).abs() < 1e-14);
        for c in 0..2 {
            let rec: f64 = (0..3).map(|k| l[k] * anchors[k * 2 + c]).sum();
            assert!((rec - x[c]).abs() < 1e-14);
        }
        // p(x) = 2 - x0 + 3 x1 sampled at anchors → coefficients
        let p = |y: &[f64]| 2.0 - y[0] + 3.0 * y[1];
        let vals: Vec<f64> = (0..3).map(|k| p(&anchors[k * 2..k * 2 + 2])).collect();
        let c = aff.coefficients(&vals, 1);
        assert!((c[0] - 2.0).abs() < 1e-12 && (c[1] + 1.0).abs() < 1e-12 && (c[2] - 3.0).abs() < 1e-12);
    }

    #[test]
    fn duplicates_and_hyperplanes_are_found() {
        let pts = [0.0, 0.0, 1.0, 0.0, 0.5, 0.5, 1.0, 0.0];
        assert_eq!(find_duplicate(&pts, 2), Some((1, 3)));
        let line = [0.0, 0.0, 1.0, 1.0, 2.0, 2.0, 3.0, 3.0];
        assert!(choose_anchors(&line, 2, &[0, 1, 2, 3]).is_none());
        let anchors = choose_anchors(&pts[..6], 2, &[0, 1, 2]).unwrap();
        let mut sorted = anchors.clone();
        sorted.sort();
        assert_eq!(sorted, vec![0, 1, 2]);
    }
}
