//! One parameter set of a [`Family`] by Levenberg–Marquardt in an unconstrained parametrization,
//! started from exact non-negative linear solves of the coefficients on a grid of shapes, with an
//! optional [`Prior`] toward a reference fit.

use super::Family;
use crate::baselines::data::{baseline_rng, LocalSamples};
use crate::baselines::lm::{cholesky_solve, minimize, LmOptions, LmResult, Problem, Stop};
use refshare_core::{Frame, ShadingPoint};

/// The radiance least-squares problem of a family over some samples.
struct FitProblem<'a, F: Family> {
    family: &'a F,
    data: &'a LocalSamples,
    prior: Option<&'a Prior>,
}

/// A pull toward reference parameters (the homogeneous fit) in the unconstrained
/// parametrization, as extra residuals `√λ·excess(x − x_ref)`. Coefficients (log scale) are
/// only penalized for growing more than `COEFFICIENT_MARGIN` above the reference (shrinking a
/// lobe cannot explode); shape parameters on either side beyond `SHAPE_MARGIN`. Inside those
/// margins the per-point fit is free, so informative samples are fitted without bias.
#[derive(Clone, Debug)]
pub struct Prior {
    /// Reference unconstrained parameters.
    pub centre: Vec<f64>,
    /// `√λ`.
    pub sqrt_weight: f64,
    /// Number of leading coefficient parameters (`3·bases`).
    pub coefficients: usize,
}

/// Growth of a log coefficient above the reference left unpenalized: a factor of 2.
const COEFFICIENT_MARGIN: f64 = std::f64::consts::LN_2;
/// Change of an unconstrained shape parameter left unpenalized (for the roughness logistic,
/// about a factor 3 in roughness around mid-range).
const SHAPE_MARGIN: f64 = 1.0;

impl Prior {
    /// The pull toward `centre` worth `samples` samples of `data` entirely wrong.
    pub fn new(centre: Vec<f64>, coefficients: usize, samples: f64, data: &LocalSamples) -> Prior {
        let mean_square = data
            .value
            .iter()
            .zip(&data.weight)
            .map(|(v, w)| v.iter().map(|c| (c * w) * (c * w)).sum::<f64>())
            .sum::<f64>()
            / data.len().max(1) as f64;
        Prior { centre, sqrt_weight: (samples.max(0.0) * mean_square).sqrt(), coefficients }
    }

    /// The excess of parameter `j` beyond the dead zone, and its derivative (0 or 1).
    fn excess(&self, j: usize, x: f64) -> (f64, f64) {
        let d = x - self.centre[j];
        if j < self.coefficients {
            if d > COEFFICIENT_MARGIN {
                (d - COEFFICIENT_MARGIN, 1.0)
            } else {
                (0.0, 0.0)
            }
        } else if d > SHAPE_MARGIN {
            (d - SHAPE_MARGIN, 1.0)
        } else if d < -SHAPE_MARGIN {
            (d + SHAPE_MARGIN, 1.0)
        } else {
            (0.0, 0.0)
        }
    }
}

/// Largest `|x|` passed to `exp`: keeps coefficients finite whatever LM tries.
const MAX_LOG: f64 = 40.0;

impl<F: Family> FitProblem<'_, F> {
    fn decode(&self, x: &[f64]) -> F::Model {
        let b = self.family.bases();
        let coeffs: Vec<[f64; 3]> =
            (0..b).map(|j| std::array::from_fn(|k| x[3 * j + k].clamp(-MAX_LOG, MAX_LOG).exp())).collect();
        self.family.build(&coeffs, &x[3 * b..])
    }
}

impl<F: Family> Problem for FitProblem<'_, F> {
    fn params(&self) -> usize {
        3 * self.family.bases() + self.family.shape_params()
    }
    fn residual_count(&self) -> usize {
        3 * self.data.len() + self.prior.map_or(0, |p| p.centre.len())
    }
    fn jacobian(&self, x: &[f64], r: &[f64], jac: &mut [f64]) -> bool {
        self.jacobian_columns(x, r, jac);
        true
    }
    fn residuals(&self, x: &[f64], out: &mut [f64]) {
        use rayon::prelude::*;
        let model = self.decode(x);
        let d = self.data;
        let (out, prior_rows) = out.split_at_mut(3 * d.len());
        if let Some(prior) = self.prior {
            for (j, o) in prior_rows.iter_mut().enumerate() {
                *o = prior.sqrt_weight * prior.excess(j, x[j]).0;
            }
        }
        let one = |i: usize, o: &mut [f64]| {
            let f = self.family.eval(&model, d.l[i], d.v[i]);
            for k in 0..3 {
                o[k] = (f[k] - d.value[i][k]) * d.weight[i];
            }
        };
        const CHUNK: usize = 2048;
        if d.len() <= CHUNK {
            for (i, o) in out.chunks_exact_mut(3).enumerate() {
                one(i, o);
            }
        } else {
            out.par_chunks_mut(3 * CHUNK).enumerate().for_each(|(c, block)| {
                for (j, o) in block.chunks_exact_mut(3).enumerate() {
                    one(c * CHUNK + j, o);
                }
            });
        }
    }
}

impl<F: Family> FitProblem<'_, F> {
    /// Analytic columns for the coefficients (`∂r/∂xⱼ = c · B_b · w` on its channel's rows, from
    /// one basis table), forward differences for the few shape parameters.
    fn jacobian_columns(&self, x: &[f64], r: &[f64], jac: &mut [f64]) {
        let nb = self.family.bases();
        let m = r.len();
        let table = self.family.basis_table(&x[3 * nb..], self.data);
        for b in 0..nb {
            for k in 0..3 {
                let j = 3 * b + k;
                let column = &mut jac[j * m..(j + 1) * m];
                column.fill(0.0);
                if let Some(prior) = self.prior {
                    column[3 * self.data.len() + j] = prior.sqrt_weight * prior.excess(j, x[j]).1;
                }
                // Beyond the clamp the parameter has no effect.
                if x[j].abs() >= MAX_LOG {
                    continue;
                }
                let c = x[j].exp();
                for (i, basis) in table.chunks_exact(nb).enumerate() {
                    column[3 * i + k] = c * basis[b] * self.data.weight[i];
                }
            }
        }
        let mut xh = x.to_vec();
        for j in 3 * nb..x.len() {
            let h = 1.5e-8 * x[j].abs().max(1.0);
            xh[j] = x[j] + h;
            let column = &mut jac[j * m..(j + 1) * m];
            self.residuals(&xh, column);
            let inv_h = 1.0 / (xh[j] - x[j]);
            for (c, &r0) in column.iter_mut().zip(r) {
                *c = (*c - r0) * inv_h;
            }
            xh[j] = x[j];
        }
    }
}

/// Unconstrained parameters `x` for coefficients `coeffs` and shape `shape`.
pub(super) fn encode(coeffs: &[[f64; 3]], shape: &[f64], floor: f64) -> Vec<f64> {
    let mut x: Vec<f64> = coeffs.iter().flat_map(|c| c.map(|v| v.max(floor).ln())).collect();
    x.extend_from_slice(shape);
    x
}

/// Non-negative weighted least squares for the coefficients at a fixed shape: per channel,
/// `min Σ w² (Σ_b c_b B_b − f)²`, by an active set (drop the most negative, re-solve).
pub(super) fn linear_coefficients<F: Family>(
    family: &F,
    shape: &[f64],
    data: &LocalSamples,
) -> Vec<[f64; 3]> {
    let nb = family.bases();
    let table = family.basis_table(shape, data);
    let mut gram = vec![0.0; nb * nb];
    let mut rhs = vec![[0.0f64; 3]; nb];
    for (i, basis) in table.chunks_exact(nb).enumerate() {
        let w2 = data.weight[i] * data.weight[i];
        for a in 0..nb {
            for b in 0..nb {
                gram[a * nb + b] += w2 * basis[a] * basis[b];
            }
            for (r, v) in rhs[a].iter_mut().zip(&data.value[i]) {
                *r += w2 * basis[a] * v;
            }
        }
    }
    let trace: f64 = (0..nb).map(|a| gram[a * nb + a]).sum();
    let ridge = 1e-12 * trace.max(1e-300);
    let mut coeffs = vec![[0.0; 3]; nb];
    for k in 0..3 {
        let mut free: Vec<usize> = (0..nb).collect();
        while !free.is_empty() {
            let p = free.len();
            let mut a: Vec<f64> = (0..p * p).map(|ij| gram[free[ij / p] * nb + free[ij % p]]).collect();
            for d in 0..p {
                a[d * p + d] += ridge;
            }
            let b: Vec<f64> = free.iter().map(|&j| rhs[j][k]).collect();
            let Some(sol) = cholesky_solve(&mut a, p, &b) else { break };
            let (worst, &min) =
                sol.iter().enumerate().min_by(|x, y| x.1.total_cmp(y.1)).expect("free is not empty");
            if min >= 0.0 {
                for (j, &s) in free.iter().zip(&sol) {
                    coeffs[*j][k] = s;
                }
                break;
            }
            free.remove(worst);
        }
    }
    coeffs
}

/// A coefficient floor for the log parametrization: far below the data's scale, above 0.
pub(super) fn coefficient_floor(data: &LocalSamples) -> f64 {
    let mean = data.value.iter().flatten().map(|v| v.abs()).sum::<f64>() / (3 * data.len()).max(1) as f64;
    (mean * 1e-6).max(1e-12)
}

/// Result of one parametric fit.
#[derive(Clone, Debug)]
pub struct FitOutcome<M> {
    /// The fitted model.
    pub model: M,
    /// Unconstrained parameters of the best run.
    pub x: Vec<f64>,
    /// Final LM cost on the samples it was fitted to.
    pub fit_cost: f64,
    /// Iterations of the best run.
    pub iterations: usize,
    /// Why the best run stopped.
    pub stop: Stop,
}

/// Fits `family` to `data` from the given extra starts (unconstrained `x`) plus the family's
/// grid/random starts with linearly solved coefficients; the best `restarts` starts by cost are
/// refined by LM. `None` when `data` is empty.
pub fn fit_family<F: Family>(
    family: &F,
    data: &LocalSamples,
    extra_starts: &[Vec<f64>],
    random_starts: usize,
    restarts: usize,
    seed: u64,
    lm: &LmOptions,
) -> Option<FitOutcome<F::Model>> {
    fit_family_with_prior(family, data, extra_starts, random_starts, restarts, seed, lm, None)
}

/// [`fit_family`] with an optional [`Prior`] (its residuals are part of the minimized and the
/// reported `fit_cost`).
#[allow(clippy::too_many_arguments)]
pub fn fit_family_with_prior<F: Family>(
    family: &F,
    data: &LocalSamples,
    extra_starts: &[Vec<f64>],
    random_starts: usize,
    restarts: usize,
    seed: u64,
    lm: &LmOptions,
    prior: Option<&Prior>,
) -> Option<FitOutcome<F::Model>> {
    if data.is_empty() {
        return None;
    }
    let problem = FitProblem { family, data, prior };
    let floor = coefficient_floor(data);
    let mut rng = baseline_rng(seed);
    let mut candidates: Vec<Vec<f64>> = extra_starts.to_vec();
    for shape in family.shape_starts(&mut rng, random_starts) {
        let coeffs = linear_coefficients(family, &shape, data);
        candidates.push(encode(&coeffs, &shape, floor));
    }
    let mut scratch = vec![0.0; problem.residual_count()];
    let mut scored: Vec<(f64, usize)> = candidates
        .iter()
        .enumerate()
        .map(|(i, x)| {
            problem.residuals(x, &mut scratch);
            let c = crate::baselines::lm::sum_squares(&scratch);
            (if c.is_finite() { c } else { f64::INFINITY }, i)
        })
        .collect();
    scored.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
    let mut best: Option<LmResult> = None;
    for &(_, i) in scored.iter().take(restarts.max(1)) {
        let run = minimize(&problem, &candidates[i], lm);
        if best.as_ref().is_none_or(|b| run.cost < b.cost || !b.cost.is_finite()) {
            best = Some(run);
        }
    }
    let best = best?;
    Some(FitOutcome {
        model: problem.decode(&best.x),
        x: best.x,
        fit_cost: best.cost,
        iterations: best.iterations,
        stop: best.stop,
    })
}

/// Evaluates a local-frame model at a world-space shading point: 0 below the horizon, no NaN.
pub(super) fn eval_world<F: Family>(family: &F, model: &F::Model, q: &ShadingPoint) -> [f32; 3] {
    if q.n.dot(q.l) <= 0.0 || q.n.dot(q.v) <= 0.0 {
        return [0.0; 3];
    }
    let frame = Frame::from_normal(q.n);
    let f = family.eval(model, frame.to_local(q.l), frame.to_local(q.v));
    f.map(|c| if c.is_finite() { c.max(0.0) as f32 } else { 0.0 })
}
