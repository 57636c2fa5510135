//! Parametric baselines fitted by Levenberg–Marquardt on radiance residuals: homogeneous (one
//! parameter set) and per point (one set per surface point).
//!
//! A [`Family`] is an analytic BRDF whose RGB coefficients enter linearly — `f = Σ_b c_b · B_b(l,
//! v; θ)` with `c_b ∈ ℝ³₊` (diffuse `kd`, specular `ks`, lobe `ρ` ...) and a few non-linear shape
//! parameters `θ` (roughness, lobe exponent ...). That structure gives the starting points: for
//! each of a grid of `θ` (plus seeded random ones) the coefficients are solved exactly by
//! non-negative linear least squares; the best few starts by cost are then refined by LM over all
//! parameters. LM works in an unconstrained parametrization: `c = exp(x)` for coefficients, and
//! each family maps its shape parameters through a logistic (bounded) or stays periodic.
//!
//! The residual is `(f_model − f_sample)·cos θi` per channel, the same weighting as the RBF fits.
//! Homogeneous fits use at most `max_fit_samples` samples (a seeded random subset, see
//! [`subsample`]); the reported cost is always over all samples.
//!
//! Per-point fits see ~10 samples each on real captures, which leaves a lobe far narrower and
//! brighter than the data shows unconstrained (the samples only see its tail; it explodes at
//! unseen directions). So they are regularized toward the homogeneous parameters by a
//! [`Prior`] (a dead-zone penalty in the unconstrained parameters, worth `prior_samples` samples)
//! and checked: a point whose fit is not finite, fits its own samples worse than the homogeneous
//! parameters, or peaks far above both its samples and the homogeneous fit keeps the homogeneous
//! parameters.

use super::data::{radiance_cost, subsample, LocalSamples, SplitMix64};
use super::lm::{cholesky_solve, minimize, LmOptions, LmResult, Problem, Stop};
use super::point_map::PointMap;
use crate::samples::SampleSet;
use refshare_core::{Error, Frame, Reflectance, Result, ShadingPoint, Vec3};

/// An analytic BRDF family with linear RGB coefficients and non-linear shape parameters.
pub trait Family: Clone + Send + Sync + std::fmt::Debug + 'static {
    /// The model it builds.
    type Model: Clone + Send + Sync + std::fmt::Debug;

    /// Short name, e.g. `ward`.
    fn name(&self) -> String;
    /// Number of RGB coefficient vectors (`kd`, `ks`, lobes ...).
    fn bases(&self) -> usize;
    /// Number of unconstrained shape parameters.
    fn shape_params(&self) -> usize;
    /// The model with coefficients `coeffs` (`bases()` RGB vectors, ≥ 0) and unconstrained shape
    /// parameters `shape`.
    fn build(&self, coeffs: &[[f64; 3]], shape: &[f64]) -> Self::Model;
    /// The inverse of [`Family::build`] (for starting from a known model).
    fn split(&self, model: &Self::Model) -> (Vec<[f64; 3]>, Vec<f64>);
    /// BRDF value in the local frame (`n = +z`), 0 below the horizon, never NaN.
    fn eval(&self, model: &Self::Model, l: Vec3, v: Vec3) -> [f64; 3];
    /// The basis values `B_b(l, v; shape)` of every sample, row-major `samples × bases()` (the
    /// BRDF is `Σ_b c_b B_b`). The default evaluates one unit-coefficient model per basis;
    /// families with cheaper access override it.
    fn basis_table(&self, shape: &[f64], data: &LocalSamples) -> Vec<f64> {
        let nb = self.bases();
        let units: Vec<Self::Model> = (0..nb)
            .map(|b| {
                let coeffs: Vec<[f64; 3]> =
                    (0..nb).map(|j| if j == b { [1.0; 3] } else { [0.0; 3] }).collect();
                self.build(&coeffs, shape)
            })
            .collect();
        let mut table = Vec::with_capacity(data.len() * nb);
        for i in 0..data.len() {
            table.extend(units.iter().map(|m| self.eval(m, data.l[i], data.v[i])[0]));
        }
        table
    }
    /// Shape-parameter starts: a fixed grid, then `random` seeded random ones.
    fn shape_starts(&self, rng: &mut SplitMix64, random: usize) -> Vec<Vec<f64>>;
    /// Natural parameters of `model` as one flat vector (the model file stores these).
    fn natural(&self, model: &Self::Model) -> Vec<f64>;
    /// Length of [`Family::natural`].
    fn natural_len(&self) -> usize;
    /// The model from its natural parameters; errors name the bad parameter.
    fn model_from_natural(&self, p: &[f64]) -> Result<Self::Model>;
}

/// Settings of the parametric fits.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ParametricOptions {
    /// Seed of the subset and of the random starts.
    pub seed: u64,
    /// Random shape starts drawn in addition to the family's fixed grid.
    pub random_starts: usize,
    /// LM runs: the best this many starts (by cost after the linear solve) are refined.
    pub restarts: usize,
    /// Homogeneous fits use at most this many samples (seeded random subset).
    pub max_fit_samples: usize,
    /// Per-point fits need at least this many samples at a point; fewer → the homogeneous fit.
    pub min_point_samples: usize,
    /// Strength of the per-point fits' pull toward the homogeneous parameters, in samples: one
    /// unconstrained unit beyond the prior's dead zone costs as much as this many samples
    /// entirely wrong (mean squared radiance of the point's samples). Being a fixed number of
    /// samples, its weight relative to the data falls as `1/n` with the point's sample count.
    pub prior_samples: f64,
    /// The solver's settings.
    pub lm: LmOptions,
}

impl Default for ParametricOptions {
    fn default() -> Self {
        ParametricOptions {
            seed: 0,
            random_starts: 4,
            restarts: 4,
            max_fit_samples: 50_000,
            min_point_samples: 6,
            prior_samples: 1.0,
            lm: LmOptions::default(),
        }
    }
}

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
fn encode(coeffs: &[[f64; 3]], shape: &[f64], floor: f64) -> Vec<f64> {
    let mut x: Vec<f64> = coeffs.iter().flat_map(|c| c.map(|v| v.max(floor).ln())).collect();
    x.extend_from_slice(shape);
    x
}

/// Non-negative weighted least squares for the coefficients at a fixed shape: per channel,
/// `min Σ w² (Σ_b c_b B_b − f)²`, by an active set (drop the most negative, re-solve).
fn linear_coefficients<F: Family>(family: &F, shape: &[f64], data: &LocalSamples) -> Vec<[f64; 3]> {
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
fn coefficient_floor(data: &LocalSamples) -> f64 {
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
    let mut rng = SplitMix64::new(seed);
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
            let c = super::lm::sum_squares(&scratch);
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
fn eval_world<F: Family>(family: &F, model: &F::Model, q: &ShadingPoint) -> [f32; 3] {
    if q.n.dot(q.l) <= 0.0 || q.n.dot(q.v) <= 0.0 {
        return [0.0; 3];
    }
    let frame = Frame::from_normal(q.n);
    let f = family.eval(model, frame.to_local(q.l), frame.to_local(q.v));
    f.map(|c| if c.is_finite() { c.max(0.0) as f32 } else { 0.0 })
}

/// One parameter set for the whole surface.
#[derive(Clone, Debug)]
pub struct Homogeneous<F: Family> {
    /// The family.
    pub family: F,
    /// The fitted parameters.
    pub model: F::Model,
}

/// What a fit reports.
#[derive(Clone, Debug, PartialEq)]
pub struct CostReport {
    /// Sum over all samples and channels of the squared radiance residual.
    pub cost: f64,
    /// `sqrt(cost / (3 · samples))`: weighted RMS radiance residual.
    pub weighted_rms: f64,
    /// Samples the cost is over.
    pub samples: usize,
    /// Human-readable notes (subset sizes, fallbacks, LM stops).
    pub notes: Vec<String>,
}

impl CostReport {
    /// A report from a cost over `samples` samples.
    pub fn from_cost(cost: f64, samples: usize, notes: Vec<String>) -> CostReport {
        CostReport { cost, weighted_rms: (cost / (3 * samples).max(1) as f64).sqrt(), samples, notes }
    }
}

impl<F: Family> Homogeneous<F> {
    /// Fits one parameter set to all of `samples` (a seeded subset when there are more than
    /// `max_fit_samples`; the cost is reported on all).
    pub fn fit(family: F, samples: &SampleSet, opts: &ParametricOptions) -> Result<(Self, CostReport)> {
        let all = LocalSamples::all(samples);
        if all.is_empty() {
            return Err(Error::numerical(format!("{} fit", family.name()), "no usable samples"));
        }
        let subset = subsample(all.len(), opts.max_fit_samples, opts.seed);
        let fit_data = if subset.len() == all.len() { all.clone() } else { select(&all, &subset) };
        let outcome =
            fit_family(&family, &fit_data, &[], opts.random_starts, opts.restarts, opts.seed, &opts.lm)
                .expect("fit data is not empty");
        let cost = radiance_cost(&all, |l, v| family.eval(&outcome.model, l, v));
        let notes = vec![
            format!("fitted on {} of {} samples (seed {})", fit_data.len(), all.len(), opts.seed),
            format!("LM: {} iterations, stop {:?}", outcome.iterations, outcome.stop),
        ];
        Ok((Homogeneous { family, model: outcome.model }, CostReport::from_cost(cost, all.len(), notes)))
    }
}

/// The samples of `data` at `indices`.
fn select(data: &LocalSamples, indices: &[usize]) -> LocalSamples {
    LocalSamples {
        l: indices.iter().map(|&i| data.l[i]).collect(),
        v: indices.iter().map(|&i| data.v[i]).collect(),
        value: indices.iter().map(|&i| data.value[i]).collect(),
        weight: indices.iter().map(|&i| data.weight[i]).collect(),
    }
}

impl<F: Family> Reflectance for Homogeneous<F> {
    fn name(&self) -> String {
        format!("{}(homogeneous)", self.family.name())
    }
    fn eval_batch(&self, queries: &[ShadingPoint], out: &mut [[f32; 3]]) {
        for (q, o) in queries.iter().zip(out.iter_mut()) {
            *o = eval_world(&self.family, &self.model, q);
        }
    }
}

/// One parameter set per surface point; points with too few samples use the homogeneous fit.
#[derive(Clone, Debug)]
pub struct PerPoint<F: Family> {
    /// The family.
    pub family: F,
    points: PointMap,
    models: Vec<F::Model>,
    /// True where the point carries the homogeneous parameters (too few samples, or its own fit
    /// was rejected).
    fallback: Vec<bool>,
}

impl<F: Family> PerPoint<F> {
    /// From stored parts (same lengths).
    pub fn from_parts(
        family: F,
        xy: Vec<[f32; 2]>,
        models: Vec<F::Model>,
        fallback: Vec<bool>,
    ) -> Result<Self> {
        if xy.len() != models.len() || xy.len() != fallback.len() {
            return Err(Error::invalid(
                format!("{} per-point model", family.name()),
                format!(
                    "{} points, {} parameter sets, {} fallback flags",
                    xy.len(),
                    models.len(),
                    fallback.len()
                ),
            ));
        }
        Ok(PerPoint { family, points: PointMap::new(xy), models, fallback })
    }

    /// Fits the homogeneous model first, then each surface point (source pixel) from its own
    /// samples, in parallel, starting from the homogeneous parameters and from the family's
    /// grid, pulled toward the homogeneous parameters by a [`Prior`] of
    /// `prior_samples` samples. Points with fewer than `min_point_samples` samples keep the
    /// homogeneous fit, and so do points whose fit is rejected by [`point_fit_verdict`].
    pub fn fit(family: F, samples: &SampleSet, opts: &ParametricOptions) -> Result<(Self, CostReport)> {
        use rayon::prelude::*;
        let (homogeneous, _) = Homogeneous::fit(family.clone(), samples, opts)?;
        let (coeffs, shape) = family.split(&homogeneous.model);
        let groups = super::data::group_by_pixel(samples);
        let fitted: Vec<(F::Model, Verdict, f64, usize)> = groups
            .par_iter()
            .map(|(pixel, members)| {
                let data = LocalSamples::from_indices(samples, members.iter().copied());
                let hom_cost = radiance_cost(&data, |l, v| family.eval(&homogeneous.model, l, v));
                let homogeneous_point = |verdict| (homogeneous.model.clone(), verdict, hom_cost, data.len());
                if data.len() < opts.min_point_samples {
                    return homogeneous_point(Verdict::TooFewSamples);
                }
                let start = encode(&coeffs, &shape, coefficient_floor(&data));
                let prior = Prior::new(start.clone(), 3 * coeffs.len(), opts.prior_samples, &data);
                let seed = opts.seed ^ (*pixel as u64).wrapping_mul(0x9e37_79b9_7f4a_7c15);
                let outcome =
                    fit_family_with_prior(&family, &data, &[start], 0, 2, seed, &opts.lm, Some(&prior));
                let Some(o) = outcome else { return homogeneous_point(Verdict::NotFinite) };
                let cost = radiance_cost(&data, |l, v| family.eval(&o.model, l, v));
                match point_fit_verdict(&family, &o.model, cost, &homogeneous.model, hom_cost, &data) {
                    Verdict::Fitted => (o.model, Verdict::Fitted, cost, data.len()),
                    rejected => homogeneous_point(rejected),
                }
            })
            .collect();
        let xy = groups.iter().map(|(_, m)| samples.xy[m[0]]).collect();
        let cost: f64 = fitted.iter().map(|f| f.2).sum();
        let n: usize = fitted.iter().map(|f| f.3).sum();
        let count = |v: Verdict| fitted.iter().filter(|f| f.1 == v).count();
        let notes = vec![format!(
            "{} points: {} fitted (prior {} samples); homogeneous fit kept at {} with fewer than {} samples, \
             {} not finite, {} worse than homogeneous at their samples, {} peaking above {}× their samples",
            fitted.len(),
            count(Verdict::Fitted),
            opts.prior_samples,
            count(Verdict::TooFewSamples),
            opts.min_point_samples,
            count(Verdict::NotFinite),
            count(Verdict::WorseThanHomogeneous),
            count(Verdict::PeakTooHigh),
            PEAK_FACTOR,
        )];
        let (models, fallback): (Vec<_>, Vec<_>) =
            fitted.into_iter().map(|f| (f.0, f.1 != Verdict::Fitted)).unzip();
        Ok((PerPoint::from_parts(family, xy, models, fallback)?, CostReport::from_cost(cost, n, notes)))
    }

    /// The fitted points' surface coordinates.
    pub fn points(&self) -> &[[f32; 2]] {
        self.points.points()
    }
    /// The parameters per point.
    pub fn models(&self) -> &[F::Model] {
        &self.models
    }
    /// Which points carry the homogeneous fit (too few samples, or their fit was rejected).
    pub fn fallback(&self) -> &[bool] {
        &self.fallback
    }
}

impl<F: Family> Reflectance for PerPoint<F> {
    fn name(&self) -> String {
        format!("{}(per point, {} points)", self.family.name(), self.models.len())
    }
    fn eval_batch(&self, queries: &[ShadingPoint], out: &mut [[f32; 3]]) {
        for (q, o) in queries.iter().zip(out.iter_mut()) {
            *o = match self.points.nearest(q.xy) {
                Some(i) => eval_world(&self.family, &self.models[i], q),
                None => [0.0; 3],
            };
        }
    }
}

/// A per-point fit may exceed the larger of its samples' largest value and the homogeneous
/// fit's value at most this many times at the lobe peaks (mirror and retro directions) of its
/// own views and of a fixed fan of views.
pub const PEAK_FACTOR: f64 = 8.0;

/// What became of one point's fit.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Verdict {
    /// Its own parameters are kept.
    Fitted,
    /// Fewer than `min_point_samples` samples: not fitted.
    TooFewSamples,
    /// The fit or its cost is not finite.
    NotFinite,
    /// Its radiance cost at its own samples exceeds the homogeneous fit's.
    WorseThanHomogeneous,
    /// At a lobe peak (see [`PEAK_FACTOR`]) it exceeds [`PEAK_FACTOR`] times the larger of its
    /// largest sample and the homogeneous fit's value there: a lobe the samples do not show.
    PeakTooHigh,
}

/// Judges a per-point fit (`model`, radiance cost `cost` at `data`) against the homogeneous one.
pub fn point_fit_verdict<F: Family>(
    family: &F,
    model: &F::Model,
    cost: f64,
    homogeneous: &F::Model,
    homogeneous_cost: f64,
    data: &LocalSamples,
) -> Verdict {
    if !cost.is_finite() || !family.natural(model).iter().all(|p| p.is_finite()) {
        return Verdict::NotFinite;
    }
    // A small tolerance: the homogeneous start is among the LM starts, so only rounding can
    // make a kept fit worse.
    if cost > homogeneous_cost * (1.0 + 1e-9) + 1e-300 {
        return Verdict::WorseThanHomogeneous;
    }
    let brightest = |f: [f64; 3]| f.iter().copied().fold(0.0f64, f64::max);
    let largest_sample = data.value.iter().map(|v| brightest(*v)).fold(0.0f64, f64::max);
    // The point's own views and a fixed fan of views up to 60° from the normal (unseen views are
    // where a lobe the samples do not constrain shows); at each, the mirror direction and the view
    // itself as the light: where the lobes of these families peak.
    let fan = (0..3).flat_map(|t| {
        (0..4).map(move |a| {
            let (theta, phi) = (t as f64 * 30f64.to_radians(), a as f64 * std::f64::consts::FRAC_PI_2);
            Vec3::new(theta.sin() * phi.cos(), theta.sin() * phi.sin(), theta.cos())
        })
    });
    let mut peak_ratio = 0.0f64;
    for v in data.v.iter().copied().chain(fan) {
        for l in [Vec3::new(-v.x, -v.y, v.z), v] {
            let f = brightest(family.eval(model, l, v));
            if !f.is_finite() {
                return Verdict::NotFinite;
            }
            let allowed = brightest(family.eval(homogeneous, l, v)).max(largest_sample);
            peak_ratio = peak_ratio.max(f / allowed.max(f64::MIN_POSITIVE));
        }
    }
    if peak_ratio > PEAK_FACTOR {
        Verdict::PeakTooHigh
    } else {
        Verdict::Fitted
    }
}
