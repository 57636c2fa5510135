//! The fitted interpolant `f(q) = p(q) + Σᵢ λᵢ ‖M(q − qᵢ)‖` and its direct fit.

use crate::geometry::{check_matrix, check_metric, choose_anchors, find_duplicate, scale};
use crate::saddle::Saddle;
use crate::RbfError;

/// `f(q) = p(q) + Σᵢ λᵢ ‖M(q − qᵢ)‖` with `p` of degree 1 and `M` diagonal; all channels share the
/// centres. Everything is stored in raw (unscaled) coordinates, so the parts can be written to a
/// model file and read back with [`Interpolant::from_parts`].
#[derive(Debug, Clone, PartialEq)]
pub struct Interpolant {
    dim: usize,
    channels: usize,
    metric: Vec<f64>,
    centres: Vec<f64>,
    lambda: Vec<f64>,
    poly: Vec<f64>,
}

impl Interpolant {
    /// Direct fit through all `points` (row-major `n × dim`) with `values` (`n × channels`),
    /// diagonal `metric` (`dim` entries, each > 0) and smoothing `ρ ≥ 0` (0 interpolates exactly;
    /// `ρ > 0` solves with `Ψ − ρI`, the sign that smooths for this conditionally negative definite
    /// kernel).
    ///
    /// Errors: shapes that disagree, non-finite numbers, a bad metric, fewer than `dim + 1` points,
    /// duplicate points (after metric scaling), all points in a hyperplane, numerical breakdown.
    pub fn fit(
        points: &[f64],
        dim: usize,
        values: &[f64],
        channels: usize,
        metric: &[f64],
        smoothing: f64,
    ) -> Result<Self, RbfError> {
        let n = check_matrix(points, dim, "points")?;
        let nv = check_matrix(values, channels, "values")?;
        if nv != n {
            return Err(RbfError::Shape(format!("{n} points but {nv} rows of values")));
        }
        check_metric(metric, dim)?;
        check_smoothing(smoothing)?;
        if n < dim + 1 {
            return Err(RbfError::TooFewPoints { points: n, dim });
        }
        let scaled = scale(points, metric);
        if let Some((first, second)) = find_duplicate(&scaled, dim) {
            return Err(RbfError::Duplicate { first, second });
        }
        let all: Vec<usize> = (0..n).collect();
        let anchors = choose_anchors(&scaled, dim, &all).ok_or(RbfError::Hyperplane { points: n, dim })?;
        let mut is_anchor = vec![false; n];
        anchors.iter().for_each(|&a| is_anchor[a] = true);
        let rest: Vec<usize> = all.iter().copied().filter(|&i| !is_anchor[i]).collect();
        let order: Vec<usize> = anchors.iter().chain(&rest).copied().collect();
        let (sc, vals) = gather(&scaled, dim, values, channels, &order);
        let m = dim + 1;
        let mut saddle = Saddle::new(
            dim,
            channels,
            smoothing,
            sc[..m * dim].to_vec(),
            vals[..m * channels].to_vec(),
            faer::get_global_parallelism(),
        )
        .ok_or(RbfError::Hyperplane { points: n, dim })?;
        saddle.add(&sc[m * dim..], &vals[m * channels..])?;
        let (lambda_ordered, poly_scaled) = saddle.solve();
        let mut lambda = vec![0.0; n * channels];
        for (pos, &i) in order.iter().enumerate() {
            lambda[i * channels..(i + 1) * channels]
                .copy_from_slice(&lambda_ordered[pos * channels..(pos + 1) * channels]);
        }
        Ok(Self::assemble(dim, channels, metric.to_vec(), points.to_vec(), lambda, &poly_scaled))
    }

    /// Builds an interpolant from parts solved in scaled coordinates: converts the polynomial
    /// coefficients back to raw coordinates (`c_raw[j] = c_scaled[j] · m[j]`).
    pub(crate) fn assemble(
        dim: usize,
        channels: usize,
        metric: Vec<f64>,
        centres: Vec<f64>,
        lambda: Vec<f64>,
        poly_scaled: &[f64],
    ) -> Self {
        let mut poly = poly_scaled.to_vec();
        for j in 0..dim {
            for c in 0..channels {
                poly[(1 + j) * channels + c] *= metric[j];
            }
        }
        Self { dim, channels, metric, centres, lambda, poly }
    }

    /// Rebuilds an interpolant from stored parts (model files): `centres` `n × dim` in raw
    /// coordinates, `lambda` `n × channels`, `poly` `(dim + 1) × channels` with row 0 the constant
    /// term and row `1 + j` the coefficient of raw coordinate `j`.
    pub fn from_parts(
        dim: usize,
        channels: usize,
        metric: Vec<f64>,
        centres: Vec<f64>,
        lambda: Vec<f64>,
        poly: Vec<f64>,
    ) -> Result<Self, RbfError> {
        check_metric(&metric, dim)?;
        if channels == 0 {
            return Err(RbfError::Shape("zero channels".into()));
        }
        let n = if centres.is_empty() { 0 } else { check_matrix(&centres, dim, "centres")? };
        let nl = if lambda.is_empty() { 0 } else { check_matrix(&lambda, channels, "lambda")? };
        if nl != n {
            return Err(RbfError::Shape(format!("{n} centres but {nl} rows of lambda")));
        }
        if poly.len() != (dim + 1) * channels {
            return Err(RbfError::Shape(format!(
                "poly has {} entries, expected (dim + 1) × channels = {}",
                poly.len(),
                (dim + 1) * channels
            )));
        }
        check_matrix(&poly, channels, "poly")?;
        Ok(Self { dim, channels, metric, centres, lambda, poly })
    }

    /// Dimension of the domain.
    pub fn dim(&self) -> usize {
        self.dim
    }
    /// Number of value channels.
    pub fn channels(&self) -> usize {
        self.channels
    }
    /// Number of centres.
    pub fn len(&self) -> usize {
        self.centres.len() / self.dim
    }
    /// True when there are no centres (a pure polynomial, possible only through `from_parts`).
    pub fn is_empty(&self) -> bool {
        self.centres.is_empty()
    }
    /// Diagonal of the metric `M`.
    pub fn metric(&self) -> &[f64] {
        &self.metric
    }
    /// Centres, `len × dim`, raw coordinates.
    pub fn centres(&self) -> &[f64] {
        &self.centres
    }
    /// Kernel weights, `len × channels`.
    pub fn lambda(&self) -> &[f64] {
        &self.lambda
    }
    /// Polynomial, `(dim + 1) × channels`: row 0 constant, row `1 + j` coefficient of raw coordinate `j`.
    pub fn poly(&self) -> &[f64] {
        &self.poly
    }

    /// Plain f64 reference evaluation at one raw point `q` (`dim` entries) into `out` (`channels`).
    ///
    /// # Panics
    /// If `q` or `out` has the wrong length (a programming error, not user input).
    pub fn eval_f64(&self, q: &[f64], out: &mut [f64]) {
        let (d, ch) = (self.dim, self.channels);
        assert_eq!(q.len(), d, "query has the wrong dimension");
        assert_eq!(out.len(), ch, "output has the wrong number of channels");
        out.copy_from_slice(&self.poly[..ch]);
        for j in 0..d {
            for c in 0..ch {
                out[c] += self.poly[(1 + j) * ch + c] * q[j];
            }
        }
        for (x, lam) in self.centres.chunks_exact(d).zip(self.lambda.chunks_exact(ch)) {
            let r2: f64 = (0..d).map(|j| (self.metric[j] * (q[j] - x[j])).powi(2)).sum();
            let r = r2.sqrt();
            for c in 0..ch {
                out[c] += lam[c] * r;
            }
        }
    }

    /// The fast f32 evaluator (coordinates pre-scaled, SIMD, threaded). Build it once and reuse it.
    pub fn evaluator(&self) -> crate::Evaluator {
        crate::Evaluator::new(self)
    }
}

/// Checks the smoothing parameter.
pub(crate) fn check_smoothing(smoothing: f64) -> Result<(), RbfError> {
    if !(smoothing.is_finite() && smoothing >= 0.0) {
        return Err(RbfError::Option {
            name: "smoothing",
            reason: format!("{smoothing} is not finite and ≥ 0"),
        });
    }
    Ok(())
}

/// Rows `order` of `coords` (`· × dim`) and `values` (`· × channels`), concatenated.
pub(crate) fn gather(
    coords: &[f64],
    dim: usize,
    values: &[f64],
    channels: usize,
    order: &[usize],
) -> (Vec<f64>, Vec<f64>) {
    let mut c = Vec::with_capacity(order.len() * dim);
    let mut v = Vec::with_capacity(order.len() * channels);
    for &i in order {
        c.extend_from_slice(&coords[i * dim..(i + 1) * dim]);
        v.extend_from_slice(&values[i * channels..(i + 1) * channels]);
    }
    (c, v)
}
