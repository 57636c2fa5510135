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

//!
//! - `mod.rs`: the [`Family`] trait and the fit options;
//! - [`fitting`]: one parameter set by LM from linear-least-squares starts, and the [`Prior`];
//! - [`homogeneous`]: one set for the whole surface;
//! - [`per_point`]: one set per surface point, regularized and checked against the homogeneous fit.

mod fitting;
mod homogeneous;
mod per_point;

pub use fitting::{fit_family, fit_family_with_prior, FitOutcome, Prior};
pub use homogeneous::{CostReport, Homogeneous};
pub use per_point::{point_fit_verdict, PerPoint, Verdict, PEAK_FACTOR};

use super::data::{LocalSamples, SplitMix64};
use super::lm::LmOptions;
use refshare_core::{Result, Vec3};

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
